"""The shared core, the control and the bridge logic must import and run without ROS (no rospy in
caves_common, nor in caves_control or caves_bridge except their .ros shells)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PURE = {"caves_common": ["angles", "validation", "config", "frames", "limits", "files",
                         "actuation", "tether_state"],
        "caves_control": ["connectivity", "controller", "planner", "rate", "recovery", "subtask",
                          "tag_geometry", "tether", "tether_law"],
        "caves_bridge": ["ned", "px4", "depth", "command_gate", "link_monitor", "bridge_config",
                         "bridge", "fake_fcu", "fake_px4", "fake_ardusub", "fake_ardurover",
                         "fakes", "ardupilot", "profiles", "low_level", "udp_pin"]}


@pytest.mark.parametrize("package", sorted(PURE))
def test_pure_modules_import_without_rospy(package):
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('rospy', 'roslib', 'tf2_ros', 'genpy'):\n"
        "            raise ImportError('ROS module imported: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        + "".join("sys.path.insert(0, %r)\n" % str(ROOT / "src" / p / "src")
                  for p in ("caves_common", "caves_control", package))
        + "".join("import %s.%s\n" % (package, m) for m in PURE[package])
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
