"""The control logic must import and run without ROS (no rospy anywhere below caves_control,
except the caves_control.ros shells)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PURE = ["angles", "validation", "config", "connectivity", "controller", "frames", "rate", "subtask",
        "tag_geometry", "tether", "tether_law"]


def test_pure_modules_import_without_rospy():
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('rospy', 'roslib', 'tf2_ros', 'genpy'):\n"
        "            raise ImportError('ROS module imported: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "sys.path.insert(0, %r)\n" % str(ROOT / "src" / "caves_control" / "src")
        + "".join("import caves_control.%s\n" % m for m in PURE)
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
