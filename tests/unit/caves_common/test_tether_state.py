"""caves_common.tether_state against caves_msgs/TetherState.msg: the zones and the modes, name
and value, both ways (the message is read as text: no ROS needed)."""
import re

from caves_common.tether_state import Mode, Zone

from conftest import ROOT

MSG = ROOT / "src" / "caves_msgs" / "msg" / "TetherState.msg"


def constants():
    """uint8 NAME = value lines, in order."""
    return [(m.group(1), int(m.group(2))) for m in
            re.finditer(r"^uint8\s+([A-Z_]+)\s*=\s*(\d+)", MSG.read_text(), re.MULTILINE)]


def test_the_zones_and_modes_are_the_messages():
    """The message declares the zones first, then the modes."""
    found = constants()
    assert [(z.name, z.value) for z in Zone] + [(m.name, m.value) for m in Mode] == found
