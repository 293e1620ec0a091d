#!/usr/bin/env python3
"""Measures the robots' detector's rate against the water's optical depth c r in render mode
(caves_sim.detection_curve) and prints it as config/sim.yaml's cameras.water_detection, the
curve the geometric camera mode follows. Run after a change to the detector or the renderer:
    scripts/measure_water_curve.py > /tmp/curve.yaml   (then paste it into config/sim.yaml)
tests/unit/caves_sim/test_detection_curve.py checks the shipped curve against a fresh
measurement."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from caves_common.config import load_config
    from caves_sim import detection_curve
    from caves_sim.sim_config import load_sim_config
    from caves_vision.detector import load_params
    vet = load_config(str(ROOT / "config" / "vet.yaml"))
    sim = load_sim_config(str(ROOT / "config" / "sim.yaml"))
    curves = detection_curve.curves(vet, sim, load_params(str(ROOT / "config" / "detector.yaml")),
                                    frames=int(sys.argv[1]) if len(sys.argv) > 1
                                    else detection_curve.FRAMES)
    print("  water_detection:            # render mode's measured rate against c r "
          "(scripts/measure_water_curve.py)")
    for robot, points in curves.items():
        print("    %s: %s" % (robot, detection_curve.table(points)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
