#!/usr/bin/env bash
# Configures (once) and builds the catkin workspace in build/ with the devel space in devel/.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="/usr/bin:/bin:$PATH"
mkdir -p build
touch build/CATKIN_IGNORE
# Nodes run with the venv's interpreter (made from /usr/bin/python3 with Debian's site packages):
# catkin writes it into every node's shebang, so roslaunch'd nodes see pymavlink and rosbags.
python="$PWD/.venv/bin/python3"
[ -x "$python" ] || { echo "build: no $python: run make venv first" >&2; exit 1; }
# Configure when there is no cache yet, when it was made for another interpreter or install
# prefix, or when a package manifest, CMake file or message changed (catkin discovers packages
# at configure time). The install space (make install) is install/, as catkin_make's.
stale=""
if [ -f build/CMakeCache.txt ] && ! grep -q "^PYTHON_EXECUTABLE:FILEPATH=$python\$" build/CMakeCache.txt; then
  stale="interpreter"
elif [ -f build/CMakeCache.txt ] && ! grep -q "^CMAKE_INSTALL_PREFIX:PATH=$PWD/install\$" build/CMakeCache.txt; then
  stale="install prefix"
elif [ -f build/CMakeCache.txt ]; then
  stale=$(find CMakeLists.txt src tests \( -name package.xml -o -name CMakeLists.txt -o -name '*.msg' \
    -o -name nodelet_plugins.xml \) -newer build/CMakeCache.txt -print -quit)
fi
if [ ! -f build/CMakeCache.txt ] || [ -n "$stale" ]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCATKIN_DEVEL_PREFIX="$PWD/devel" \
    -DCMAKE_INSTALL_PREFIX="$PWD/install" -DPYTHON_EXECUTABLE="$python" \
    -DCATKIN_ENABLE_TESTING=ON > build/configure.log 2>&1 \
    || { cat build/configure.log; rm -f build/CMakeCache.txt; exit 1; }
fi
cmake --build build -- -j"$(nproc)" > build/build.log 2>&1 || { tail -50 build/build.log; exit 1; }
touch devel/CATKIN_IGNORE
echo "build: ok (devel space in devel/)"
