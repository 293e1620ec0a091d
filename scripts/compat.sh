#!/usr/bin/env bash
# make compat: the unit tests of the packages that run on the robots (caves_common, caves_control,
# caves_bridge)
# under Python 3.8 with ROS Noetic's numpy 1.17 and PyYAML 5.3 (requirements-noetic.txt), in
# .venv-noetic. Needs a python3.8 (on PATH or pyenv's); without one it says so and fails, or with
# --if-available (make test) says so and runs nothing (nothing is counted as passed).
set -euo pipefail
cd "$(dirname "$0")/.."
py=""
for candidate in "$(command -v python3.8 || true)" "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.8*/bin/python3.8; do
  if [ -x "$candidate" ] && "$candidate" -c 'import sys; assert sys.version_info[:2] == (3, 8)' 2>/dev/null; then
    py=$candidate
    break
  fi
done
if [ -z "$py" ]; then
  echo "compat: no Python 3.8 on this machine: the Noetic compatibility tests were not run" >&2
  [ "${1:-}" = "--if-available" ] && exit 0
  exit 1
fi
venv=.venv-noetic
mkdir -p build
stamp=$venv/.installed-requirements
if ! cmp -s requirements-noetic.txt "$stamp" 2>/dev/null; then
  rm -rf "$venv"
  "$py" -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r requirements-noetic.txt \
    > build/compat_install.log 2>&1 || { tail -30 build/compat_install.log; exit 1; }
  cp requirements-noetic.txt "$stamp"
fi
results=build/test_results/pytest
mkdir -p "$results"
# the unit tests of the packages the robots run, caves_common, caves_control and caves_bridge
# (the others need rosbags, OpenCV or the build), and the check that they import without ROS
tests=(tests/unit/caves_common tests/unit/caves_control tests/unit/caves_bridge
       tests/unit/workspace/test_pure_imports.py)
echo "== compat: $("$venv/bin/python" -c 'import sys, numpy, yaml; print("Python %d.%d.%d" % sys.version_info[:3], "numpy", numpy.__version__, "PyYAML", yaml.__version__)')"
PYTHONDONTWRITEBYTECODE=1 "$venv/bin/python" -m pytest -q -p no:cacheprovider \
  --junitxml="$results/compat.xml" "${tests[@]}"
