# Sourced by the Makefile's scripts: Debian's interpreter first on PATH (the machine's default
# python3 may not see Debian's ROS modules), then the venv's tools, then the devel space.
CAVES_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="/usr/bin:/bin:$PATH"
if [ -f "$CAVES_ROOT/devel/setup.bash" ]; then
  # catkin's setup scripts read unset variables: relax `set -u` while sourcing them
  _caves_nounset=$(set +o | grep nounset); set +u
  # shellcheck disable=SC1091
  source "$CAVES_ROOT/devel/setup.bash"
  eval "$_caves_nounset"; unset _caves_nounset
fi
export PATH="$CAVES_ROOT/.venv/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$CAVES_ROOT/build/ros_home}"
export PYTHONDONTWRITEBYTECODE=1
