"""A fake ArduSub (caves_bridge.fake_fcu), as its source behaves (docs/robots.md, ArduSub 4.5):

- MANUAL_CONTROL only from the GCS system id (SYSID_MYGCS, 255) and aimed at this vehicle
  (GCS_MAVLink_Sub.cpp handle_message); anything else silently ignored (counted here).
- SET_POSITION_TARGET_LOCAL_NED only in GUIDED, and GUIDED (like AUTO, POSHOLD, CIRCLE) refused
  without a position estimate: "Mode change failed: GUIDED requires position" (Sub::set_mode).
- ALT_HOLD needs the depth sensor ("Depth sensor is not connected."); in it forward and lateral
  are open-loop thrust, yaw a rate target, throttle a climb rate with depth hold at mid stick
  (mode_althold.cpp), closed by caves_bridge.low_level with ArduSub's default gains.
- Failsafes (failsafe.cpp): no pilot input for FS_PILOT_TIMEOUT (3 s) -> "Lost manual control",
  neutral sticks, disarm (FS_PILOT_INPUT 2), checked also while disarmed; no GCS heartbeat for
  FS_GCS_TIMEOUT (5 s) once one was seen, while armed -> FS_GCS_ENABLE's action (2: disarm).
Refusals answer MAV_RESULT_FAILED and a STATUSTEXT.
"""
from typing import Optional, Tuple

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ardupilot, ned
from caves_bridge.ardupilot import SUB_MODES, SubPilot
from caves_bridge.fake_fcu import NEUTRAL, ArduPilotFcu, Command, MixerInput, Telemetry, from_gcs
from caves_bridge.low_level import SubDepthHold, sub_attitude

ALT_HOLD = ardupilot.mode_number(SUB_MODES, "ALT_HOLD")
MANUAL = ardupilot.mode_number(SUB_MODES, "MANUAL")
STICK_NEUTRAL = (0, 0, 500, 0)      # x, y, z, r


class FakeArduSub(ArduPilotFcu):
    MODES, EXTERNAL_MODE = SUB_MODES, "ALT_HOLD"
    VERSION = (4, 5, 4)
    PARAMS = {"SYSID_THISMAV": 1, "SYSID_MYGCS": 255, "JS_GAIN_DEFAULT": 0.5, "JS_THR_GAIN": 1.0,
              "ACRO_YAW_P": 3.375, "PILOT_SPEED_UP": 100.0, "PILOT_SPEED_DN": 0.0,
              "THR_DZ": 100, "FS_PILOT_INPUT": 2, "FS_PILOT_TIMEOUT": 3.0, "FS_GCS_ENABLE": 2,
              "FS_GCS_TIMEOUT": 5.0}
    INT_PARAMS = frozenset({"SYSID_THISMAV", "SYSID_MYGCS", "THR_DZ", "FS_PILOT_INPUT",
                            "FS_GCS_ENABLE"})

    def __init__(self, url: str, vehicle: str = "auv", depth_sensor: bool = True,
                 **kwargs) -> None:
        super().__init__(url, vehicle, **kwargs)
        self.depth_sensor = depth_sensor     # a Bar30 found at boot (BARO_TYPE_WATER)
        self.mode = MANUAL
        self.sticks = STICK_NEUTRAL
        self.last_pilot_input = self.start
        self.gcs_seen: Optional[float] = None
        self.pilot_failsafe = self.gcs_failsafe = False
        self.depth = SubDepthHold()
        self.attitude = sub_attitude()

    @property
    def pilot(self) -> SubPilot:
        p = self.params
        return SubPilot(js_gain=min(max(p["JS_GAIN_DEFAULT"], 0.1), 1.0),
                        js_thr_gain=p["JS_THR_GAIN"], acro_yaw_p=p["ACRO_YAW_P"],
                        pilot_speed_up=p["PILOT_SPEED_UP"], pilot_speed_dn=p["PILOT_SPEED_DN"],
                        throttle_deadzone=p["THR_DZ"])

    def set_mode(self, mode: int, now: float) -> Tuple[int, str]:
        name = SUB_MODES.get(mode)
        if name is None:
            return mavlink.MAV_RESULT_FAILED, "No such mode %d" % mode
        if name in ardupilot.SUB_REQUIRES_POSITION:      # no positioning under water: never ok
            return mavlink.MAV_RESULT_FAILED, "Mode change failed: %s requires position" % name
        if name in ardupilot.SUB_REQUIRES_DEPTH and not self.depth_sensor:
            return mavlink.MAV_RESULT_FAILED, "Depth sensor is not connected."
        if mode != self.mode:
            self.depth.reset()
            for axis in self.attitude:
                axis.reset()
        self.change_mode(mode, "DO_SET_MODE")
        return mavlink.MAV_RESULT_ACCEPTED, ""

    def handle_control(self, msg, now: float) -> bool:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if from_gcs(msg, self.params["SYSID_MYGCS"]):      # handle_heartbeat
                self.gcs_seen = now
            return True
        if kind == "MANUAL_CONTROL":
            if not from_gcs(msg, self.params["SYSID_MYGCS"]) \
                    or msg.target != int(self.params["SYSID_THISMAV"]):
                self.ignored += 1
                self.log("ignored", message=kind, sender=msg.get_srcSystem(), target=msg.target)
                return True
            self.sticks = (msg.x, msg.y, msg.z, msg.r)
            self.log("setpoint", x=msg.x, y=msg.y, z=msg.z, r=msg.r)
            self.last_pilot_input = self.gcs_seen = now   # pilot input, and a GCS "heartbeat"
            self.pilot_failsafe = False
            return True
        if kind in ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET"):
            # only GUIDED flies position targets, and GUIDED needs a position: dropped
            self.ignored += 1
            self.log("ignored", message=kind)
            return True
        return False

    def rules(self, now: float, dt: float) -> None:
        p = self.params
        if p["FS_PILOT_INPUT"] and not self.pilot_failsafe \
                and now - self.last_pilot_input > p["FS_PILOT_TIMEOUT"]:
            self.pilot_failsafe = True
            self.text(mavlink.MAV_SEVERITY_CRITICAL, "Lost manual control")
            self.sticks = STICK_NEUTRAL
            if p["FS_PILOT_INPUT"] == 2:
                self.disarm("pilot input failsafe")
        if p["FS_GCS_ENABLE"] and self.gcs_seen is not None and self.armed \
                and not self.gcs_failsafe and now - self.gcs_seen > p["FS_GCS_TIMEOUT"]:
            self.gcs_failsafe = True
            self.text(mavlink.MAV_SEVERITY_WARNING, "MYGCS: %d, heartbeat lost"
                      % int(p["SYSID_MYGCS"]))
            if p["FS_GCS_ENABLE"] == 2:
                self.disarm("GCS failsafe")
        elif self.gcs_seen is not None and now - self.gcs_seen <= p["FS_GCS_TIMEOUT"]:
            self.gcs_failsafe = False

    def alt_hold(self, s: Telemetry, dt: float) -> Tuple[float, ...]:
        """ModeAlthold::run, one loop step: the pilot's sticks through ArduSub's loops, in
        FRD/NED, to FLU mixer inputs."""
        pilot = self.pilot
        x, y, z, r = self.sticks
        roll, pitch, yaw = ned.attitude_enu_ned(s.roll, s.pitch, s.yaw)
        p, q, rate = ned.body_rates_flu_frd(s.p, s.q, s.r)
        roll_out = self.attitude[0].update(roll, p, 0.0, dt)        # held level
        pitch_out = self.attitude[1].update(pitch, q, 0.0, dt)
        yaw_out = self.attitude[2].update(yaw, rate, pilot.yaw_rate(r), dt)
        heave_up = self.depth.update(s.z, s.w, pilot.climb_rate(z), dt)
        forward, lateral = pilot.thrust_fraction(x), pilot.thrust_fraction(y)
        fx, fy, fz = ned.flu_frd(forward, lateral, -heave_up)       # FRD (down) -> FLU
        tx, ty, tz = ned.body_rates_flu_frd(roll_out, pitch_out, yaw_out)
        return (fx, fy, fz, tx, ty, tz)

    def command(self) -> Command:
        """ALT_HOLD's loops, run by the vehicle at its own rate; neutral when not engaged."""
        return MixerInput(NEUTRAL.inputs, loop=self.alt_hold) if self.engaged else NEUTRAL
