"""A fake ArduPilot Rover on a boat (FRAME_CLASS 2, omni FRAME_TYPE 3), as its source behaves
(docs/robots.md, Rover 4.5):

- Pilot input as RC_CHANNELS_OVERRIDE from the GCS system id only (GCS_Common.cpp
  handle_rc_channels_override): channel 1 steering, 3 throttle, 4 lateral. MANUAL_CONTROL carries
  no lateral axis for Rover (handle_manual_control_axes: y steering, z throttle), so the bridge
  does not use it.
- MANUAL (mode_manual.cpp) is open loop: throttle, steering and lateral straight to the omni
  mixer; steering is reversed going astern unless PILOT_STEER_TYPE is 3. ACRO would close the
  turn-rate loop but never sets lateral; GUIDED and the other position modes are refused while
  armed without a position estimate ("Flight mode change failed", MAV_RESULT_FAILED), and
  arming in them fails ("Need Position Estimate").
- Radio failsafe (radio.cpp radio_failsafe_check): no new override for RC_FS_TIMEOUT (1 s) ->
  pilot input zero; FS_TIMEOUT (1.5 s) later -> overrides cleared and FS_ACTION (2: HOLD).
  Arming while the radio failsafe is on fails ("PreArm: Radio failsafe on").
"""
from typing import Dict, Optional, Tuple

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ardupilot, ned
from caves_bridge.ardupilot import ROVER_MODES, RoverPilot
from caves_bridge.fake_fcu import NEUTRAL, ArduPilotFcu, Command, MixerInput, from_gcs

MANUAL = ardupilot.mode_number(ROVER_MODES, "MANUAL")
HOLD = ardupilot.mode_number(ROVER_MODES, "HOLD")
RC_FS_TIMEOUT_S = 1.0            # RC_FS_TIMEOUT default
CHANNELS = (RoverPilot.STEER, RoverPilot.THROTTLE, RoverPilot.LATERAL)
IGNORE = 65535                   # RC_CHANNELS_OVERRIDE: UINT16_MAX leaves a channel alone


class FakeArduRover(ArduPilotFcu):
    MODES, EXTERNAL_MODE = ROVER_MODES, "MANUAL"
    VERSION = (4, 5, 7)
    PARAMS = {"SYSID_THISMAV": 1, "SYSID_MYGCS": 255, "FRAME_CLASS": 2, "FRAME_TYPE": 3,
              "PILOT_STEER_TYPE": 0, "FS_THR_ENABLE": 1, "FS_TIMEOUT": 1.5, "FS_ACTION": 2,
              "FS_GCS_ENABLE": 0, "RC_OVERRIDE_TIME": 3.0, "MANUAL_STR_EXPO": 0.0}
    INT_PARAMS = frozenset({"SYSID_THISMAV", "SYSID_MYGCS", "FRAME_CLASS", "FRAME_TYPE",
                            "PILOT_STEER_TYPE", "FS_THR_ENABLE", "FS_ACTION", "FS_GCS_ENABLE"})

    def __init__(self, url: str, vehicle: str = "asv", **kwargs) -> None:
        super().__init__(url, vehicle, **kwargs)
        self.mode = MANUAL
        self.pwm: Dict[int, float] = {}
        self.last_override: Optional[float] = None
        self.radio_failsafe_since: Optional[float] = self.start   # no receiver, no overrides

    def set_mode(self, mode: int, now: float) -> Tuple[int, str]:
        name = ROVER_MODES.get(mode)
        if name is None:
            return mavlink.MAV_RESULT_FAILED, "Flight mode change failed"
        if self.armed and name in ardupilot.ROVER_REQUIRES_POSITION:   # Mode::enter
            return mavlink.MAV_RESULT_FAILED, "Flight mode change failed"
        self.change_mode(mode, "DO_SET_MODE")
        return mavlink.MAV_RESULT_ACCEPTED, ""

    def may_arm(self, now: float) -> Tuple[bool, str]:
        if self.mode_name() in ardupilot.ROVER_REQUIRES_POSITION:
            return False, "PreArm: Need Position Estimate"
        if self.radio_failsafe_since is not None:
            return False, "PreArm: Radio failsafe on"
        return True, ""

    def handle_control(self, msg, now: float) -> bool:
        kind = msg.get_type()
        if kind == "RC_CHANNELS_OVERRIDE":
            if not from_gcs(msg, self.params["SYSID_MYGCS"]) \
                    or msg.target_system != int(self.params["SYSID_THISMAV"]):
                self.ignored += 1
                self.log("ignored", message=kind, sender=msg.get_srcSystem())
                return True
            for channel in CHANNELS:
                value = getattr(msg, "chan%d_raw" % channel)
                if value == 0:
                    self.pwm.pop(channel, None)        # released
                elif value != IGNORE:
                    self.pwm[channel] = value
            self.last_override = now
            self.log("setpoint", pwm={str(k): v for k, v in self.pwm.items()})
            if self.radio_failsafe_since is not None:
                self.radio_failsafe_since = None
            return True
        if kind in ("MANUAL_CONTROL", "SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET"):
            # no lateral in MANUAL_CONTROL; targets only in GUIDED, which needs a position
            self.ignored += 1
            self.log("ignored", message=kind)
            return True
        return kind == "HEARTBEAT"

    def rules(self, now: float, dt: float) -> None:
        p = self.params
        if p["FS_THR_ENABLE"] and self.radio_failsafe_since is None and \
                (self.last_override is None or now - self.last_override > RC_FS_TIMEOUT_S):
            self.radio_failsafe_since = now
            self.text(mavlink.MAV_SEVERITY_WARNING, "Radio Failsafe")
        if self.radio_failsafe_since is not None and self.mode != HOLD and self.armed and \
                now - self.radio_failsafe_since > p["FS_TIMEOUT"] and p["FS_ACTION"] == 2:
            self.pwm.clear()                                    # RC_Channels::clear_overrides
            self.change_mode(HOLD, "radio failsafe")

    def command(self) -> Command:
        """MANUAL: (throttle, steering, lateral) to the omni mixer; FRD -> FLU (steering is
        yaw to the right, lateral to the right)."""
        if not self.engaged or self.radio_failsafe_since is not None:
            return NEUTRAL
        pilot = RoverPilot(steer_type=int(self.params["PILOT_STEER_TYPE"]))
        throttle, steering, lateral = pilot.inputs(self.pwm)
        fx, fy, _ = ned.flu_frd(throttle, lateral, 0.0)
        _, _, yaw = ned.body_rates_flu_frd(0.0, 0.0, steering)
        return MixerInput((fx, fy, 0.0, 0.0, 0.0, yaw))
