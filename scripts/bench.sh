#!/usr/bin/env bash
# make bench: speed measured, printed and saved as JSON under out/bench/ (no pass/fail).
#  1. bench_detector: the detector core alone, ms per frame (full frame vs ROI tracking,
#     decimate 1/2, threads 1/2, rendered sequence and real photographs);
#  2. ../shared/bench/detector_bench.py: the TagDetector nodelet measured from outside, as a user
#     sees it (recall, latency, CPU per frame of the manager), for the configurations below;
#  3. the simulator's real-time factor on exp3 (the lawnmower) in both camera modes, through ROS
#     (the median of three runs) and in process (the campaigns' engine, bench_inprocess.py);
#  4. the PX4 bridge: cmd_vel to setpoint latency, setpoint rate and jitter, CPU (bench_bridge.py);
#  5. murky water: detection rate and CPU against c r, ours beside stock libapriltag, and the
#     render campaigns' speed (bench_water.py).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/ros_env.sh
shared="${CAVES_SHARED_DIR:-$(cd .. && pwd)/shared}"
mkdir -p out/bench

echo "== detector core (out/bench/detector_core.json)"
devel/lib/caves_vision/bench_detector out/bench/detector_core.json tests   # tests/data/...

harness="$shared/bench/detector_bench.py"
if [ ! -f "$harness" ]; then
  echo "bench: $harness not found: the nodelet benchmark needs ../shared (CAVES_SHARED_DIR)" >&2
  exit 1
fi
for config in "roi 2.0 1 true" "full 2.0 1 false" "roi 1.0 1 true" "full 2.0 2 false"; do
  read -r mode decimate threads roi <<< "$config"
  label="caves_nodelet_${mode}_dec${decimate}_thr${threads}"
  echo "== $label (out/bench/$label.json)"
  /usr/bin/python3 "$harness" --label "$label" \
    --cmd "exec roslaunch $PWD/launch/detector.launch image:=/camera/image id_whitelist:=[1] decimate:=$decimate threads:=$threads roi_tracking:=$roi" \
    --image-topic /camera/image --det-topic /tag_detections --det-list detections --id-field id \
    --corners-field corners --out "out/bench/$label.json" > /dev/null
done
echo "== simulation real-time factor: exp3_lawnmower, both camera modes (out/bench/sim_*.json)"
# three runs each (a VM's timing varies run to run by up to a quarter): the median one is kept,
# with every run's factor beside it (real_time_factors)
for mode in geometric render; do
  for run in 1 2 3; do
    ./caves run config/scenarios/exp3_lawnmower.yaml --controller vet --camera-mode "$mode" \
      --out "out/bench/sim_${mode}_$run" > /dev/null
  done
  python - "$mode" <<'PY'
import json
import sys
from pathlib import Path
mode = sys.argv[1]
runs = sorted((json.loads(Path("out/bench/sim_%s_%d/metrics.json" % (mode, i)).read_text())
               for i in (1, 2, 3)), key=lambda m: m["real_time_factor"])
median = dict(runs[1], real_time_factors=[m["real_time_factor"] for m in runs])
Path("out/bench/sim_%s.json" % mode).write_text(json.dumps(median, indent=2) + "\n")
PY
done
echo "== in-process loop, real-time factor per core (out/bench/inprocess.json)"
python scripts/bench_inprocess.py out/bench/inprocess.json > /dev/null
echo "== PX4 bridge against a fake PX4 over UDP (out/bench/bridge.json)"
python scripts/bench_bridge.py out/bench/bridge.json > /dev/null
echo "== murky water: detection against c r, ours and stock libapriltag (out/bench/water.json)"
python scripts/bench_water.py out/bench/water.json > /dev/null
/usr/bin/python3 scripts/bench_table.py out/bench | tee out/bench/summary.md
