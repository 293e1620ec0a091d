"""The zones and modes of caves_msgs/TetherState.msg, for the code that works without ROS
messages (the law, the controller, the analysis): one definition, held equal to the message's
constants by tests/unit/caves_common/test_tether_state.py."""
from enum import IntEnum


class Zone(IntEnum):
    """eq:elastic_image, per image axis and for the tag centre; LOST: the tag is not in view."""
    SAFE = 0
    ELASTIC = 1
    DANGER = 2
    LOST = 3


class Mode(IntEnum):
    """What a robot's controller does with the tether (docs/tether_law.md)."""
    TRACKING = 0
    HOLDING = 1
    RELEASED = 2
    STALE = 3
    PREDICTING = 4
    SEARCHING = 5
