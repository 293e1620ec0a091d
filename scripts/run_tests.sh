#!/usr/bin/env bash
# Runs the test suites and prints one closing line "N passed, N failed, N skipped" read from the
# JUnit files of every suite. Exits non-zero if any test failed or errored, if a suite could not
# run, or if no test ran at all. Usage: run_tests.sh all | lint
set -uo pipefail
cd "$(dirname "$0")/.."
source scripts/ros_env.sh
results=build/test_results
status=0
# pytest-xdist workers (tests sharing a module's fixture are one group: --dist loadgroup). The
# unit tests and the simulated runs are CPU-bound: one worker per core. The robots' stack mostly
# waits on MAVLink over UDP in real time (a third of two cores busy with one worker): two per core.
cores=$(nproc)
xdist() { echo "-n $1 --dist loadgroup"; }

run_lint() {
  echo "== catkin_lint"
  catkin_lint -W2 --strict src tests/caves_tests || status=1
  echo "== ruff (pyflakes, import order, 100 columns: ruff.toml)"
  ruff check --quiet . src/caves_bringup/scripts/launch_value src/*/nodes/* || status=1
  echo "== mypy (the Python packages' type hints: mypy.ini)"
  mypy --no-error-summary -p caves_common -p caves_control -p caves_sim -p caves_analysis -p caves_bridge \
    -p caves_experiments -p caves_vision || status=1
  echo "== cppcheck (the C++)"
  cppcheck --library=googletest --enable=warning,style,performance,portability --std=c++17 \
    --quiet --inline-suppr --error-exitcode=1 -I src/caves_vision/include -I src/caves_sim/include \
    src/caves_vision/src src/caves_vision/test src/caves_vision/bench src/caves_sim/src || status=1
}

run_pytest() {
  echo "== pytest (pure logic)"
  python -m pytest -q tests/unit $(xdist "$cores") --junitxml="$results/pytest/unit.xml" \
    -p no:cacheprovider
  local rc=$?
  [ $rc = 0 ] || status=1
}

run_compat() {
  echo "== compat (caves_control and caves_bridge under Python 3.8, ROS Noetic's numpy and PyYAML)"
  scripts/compat.sh --if-available || status=1
}

run_integration() {
  echo "== closed-loop simulation (./caves run, judged from the bags)"
  python -m pytest -q tests/integration $(xdist "$cores") \
    --junitxml="$results/pytest/integration.xml" -p no:cacheprovider || status=1
}

run_robot() {
  echo "== the robots' stack (bridge against the fake PX4 over UDP, robot launch files)"
  python -m pytest -q tests/robot $(xdist $((2 * cores))) --junitxml="$results/pytest/robot.xml" \
    -p no:cacheprovider || status=1
}

run_gtest() {
  echo "== gtest"
  cmake --build build --target tests -- -j"$(nproc)" > build/gtest_build.log 2>&1 \
    || { tail -30 build/gtest_build.log; status=1; return; }
  local found=0
  for t in devel/lib/*/gtest_*; do
    [ -x "$t" ] || continue
    found=1
    "$t" --gtest_brief=1 --gtest_output="xml:$results/gtest/$(basename "$t").xml" || status=1
  done
  [ $found = 1 ] || echo "(no gtest binaries)"
}

run_rostest() {
  echo "== rostest (one per core at a time: each spawns its own master on a port the kernel picks)"
  local t name
  rm -f build/rostest-*.rc
  for t in tests/caves_tests/*.test; do
    name=$(basename "$t" .test)
    while [ "$(jobs -rp | wc -l)" -ge "$cores" ]; do wait -n; done
    # each its own log directory, so that a failure can show what its test processes printed
    rm -rf "build/ros_log/$name"
    ( ROS_LOG_DIR="$PWD/build/ros_log/$name" rostest --results-filename="rostest-$name.xml" \
        --results-base-dir="$PWD/$results" "$t" > "build/rostest-$name.log" 2>&1
      echo $? > "build/rostest-$name.rc" ) &
  done
  wait
  for t in tests/caves_tests/*.test; do
    name=$(basename "$t" .test)
    local rc
    rc=$(cat "build/rostest-$name.rc" 2>/dev/null || echo "none")
    echo "-- $t: exit $rc"
    if [ "$rc" != 0 ]; then
      status=1
      echo "FAILED (exit $rc): $t, log in build/rostest-$name.log"; tail -40 "build/rostest-$name.log"
      local out
      for out in "build/ros_log/$name"/*/*-std*.log; do
        [ -s "$out" ] && { echo "-- the last lines of $out:"; tail -60 "$out"; }
      done
    fi
  done
}

rm -rf "$results"; mkdir -p "$results"
case "${1:-all}" in
  lint) run_lint; exit $status ;;
  all) run_lint; run_pytest; run_compat; run_gtest; run_rostest; run_robot; run_integration ;;
  *) echo "usage: $0 all | lint" >&2; exit 2 ;;
esac
python scripts/test_summary.py "$results" || status=1
# catkin's own verdict on the same JUnit files, as a second check
catkin_test_results "$results" > build/catkin_test_results.log 2>&1 \
  || { echo "catkin_test_results reports failures (build/catkin_test_results.log)"; status=1; }
exit $status
