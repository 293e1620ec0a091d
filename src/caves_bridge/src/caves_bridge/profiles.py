"""Autopilot profiles: how cmd_vel reaches each firmware as it ships, without a position estimate
(docs/robots.md gives the firmware's file and function for every rule used here).

| profile      | robot | we speak as           | control message                     | mode     |
|--------------|-------|-----------------------|-------------------------------------|----------|
| px4_velocity | both  | onboard computer      | SET_POSITION_TARGET_LOCAL_NED v     | OFFBOARD |
| px4_uuv      | U     | onboard computer      | SET_ATTITUDE_TARGET q + thrust_body | OFFBOARD |
| ardusub      | U     | the GCS (SYSID_MYGCS) | MANUAL_CONTROL sticks               | ALT_HOLD |
| ardurover    | S     | the GCS (SYSID_MYGCS) | RC_CHANNELS_OVERRIDE 1, 3, 4        | MANUAL   |

Where the firmware takes thrust rather than velocity (px4_uuv, ardusub's forward and lateral,
ardurover) the bridge applies the paper's own low level, tau = Lambda_K u (eq:sys_inputs), as
a mixer fraction per unit of command: thrust_per_velocity (config/bridge.yaml) = Lambda_K over the
vehicle's full thrust on that axis. What the firmware closes itself (ArduSub's yaw rate and
depth, PX4's attitude) is commanded in its own terms, through the firmware parameters the
profile's `firmware` block assumes (checked on the vehicle by `caves fcu-check`).
"""
import math
from typing import Dict, Mapping, Tuple, Type

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ardupilot, ned, px4
from caves_bridge.ardupilot import ROVER_MODES, SUB_MODES, RoverPilot, SubPilot
from caves_common.angles import wrap_angle

Setpoint = Tuple[float, float, float, float]     # vx, vy, vz (FLU, m/s), yaw rate (up, rad/s)
AXES = ("x", "y", "z", "yaw")


class Profile:
    """One firmware's rules, on the bridge's side. Subclasses fill the class attributes;
    stream_before_mode_s: how long control messages must stream before the mode is granted."""
    name = ""
    autopilot = mavlink.MAV_AUTOPILOT_GENERIC    # what its HEARTBEAT says
    robots: Tuple[str, ...] = ()                 # the robots it may fly
    external_mode = ""                           # the mode it is flown in
    as_gcs = False                               # we send as its GCS (pilot input is GCS-only)
    firmware_keys: Tuple[str, ...] = ()          # the parameters its mapping uses
    streams_first = False                        # the mode needs control messages streaming

    def __init__(self, firmware: Mapping[str, float], thrust_per_velocity: Mapping[str, float],
                 stream_before_mode_s: float = 0.0) -> None:
        self.firmware = dict(firmware)
        self.stream_before_mode_s = stream_before_mode_s
        self.gain = {a: float(thrust_per_velocity.get(a, 0.0)) for a in AXES}

    def mode_name(self, custom_mode: int) -> str:
        raise NotImplementedError

    def mode_command(self) -> Tuple[float, float, float]:
        """MAV_CMD_DO_SET_MODE params 1-3 for the external-control mode."""
        raise NotImplementedError

    def send(self, mav, target: Tuple[int, int], setpoint: Setpoint, yaw_ned: float,
             now: float, boot_ms: int) -> None:
        raise NotImplementedError

    def thrust(self, setpoint: Setpoint) -> Setpoint:
        """tau = Lambda_K u as mixer fractions (FLU), each within -1..1."""
        x, y, z, yaw = (max(-1.0, min(1.0, self.gain[a] * v)) for a, v in zip(AXES, setpoint))
        return x, y, z, yaw


class Px4Velocity(Profile):
    """A PX4 that flies velocity setpoints (needs a local velocity estimate: offboardCheck.cpp)."""
    name, autopilot = "px4_velocity", mavlink.MAV_AUTOPILOT_PX4
    robots: Tuple[str, ...] = ("auv", "asv")
    external_mode, streams_first = "OFFBOARD", True

    def mode_name(self, custom_mode: int) -> str:
        return px4.mode_name(custom_mode)

    def mode_command(self) -> Tuple[float, float, float]:
        return (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, px4.MAIN_MODE_OFFBOARD, 0.0)

    def send(self, mav, target, setpoint, yaw_ned, now, boot_ms) -> None:
        """cmd_vel (FLU) -> SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_BODY_NED (FRD)."""
        fx, fy, fz = ned.flu_frd(*setpoint[:3])
        _, _, f_yaw_rate = ned.body_rates_flu_frd(0.0, 0.0, setpoint[3])
        mav.set_position_target_local_ned_send(
            boot_ms, target[0], target[1], px4.SETPOINT_FRAME, px4.VELOCITY_YAW_RATE_MASK,
            0.0, 0.0, 0.0, fx, fy, fz, 0.0, 0.0, 0.0, 0.0, f_yaw_rate)


class Px4Uuv(Px4Velocity):
    """Stock PX4 UUV modules: OFFBOARD attitude with thrust_body (uuv_att_control holds the
    attitude; no position or velocity estimate needed: mode_requirements.cpp). The heading
    target integrates the commanded yaw rate from the heading at the first setpoint."""
    name = "px4_uuv"
    robots: Tuple[str, ...] = ("auv",)
    firmware_keys = ("UUV_THRUST_SAT",)

    def __init__(self, firmware, thrust_per_velocity, stream_before_mode_s: float = 1.0) -> None:
        super().__init__(firmware, thrust_per_velocity, stream_before_mode_s)
        self.yaw_target = math.nan
        self.last = math.nan

    def send(self, mav, target, setpoint, yaw_ned, now, boot_ms) -> None:
        dt = 0.0 if math.isnan(self.last) else min(max(now - self.last, 0.0), 0.5)
        self.last = now
        _, _, yaw_rate_frd = ned.body_rates_flu_frd(0.0, 0.0, setpoint[3])
        # a target far from the heading is stale (the vehicle turned while not flown): restart
        if math.isfinite(yaw_ned) and (math.isnan(self.yaw_target)
                                       or abs(wrap_angle(self.yaw_target - yaw_ned)) > 0.5):
            self.yaw_target = yaw_ned
        if math.isnan(self.yaw_target):
            self.yaw_target = 0.0
        self.yaw_target = wrap_angle(self.yaw_target + yaw_rate_frd * dt)
        sat = self.firmware.get("UUV_THRUST_SAT", 1.0)
        x, y, z, _ = self.thrust(setpoint)
        thrust = [max(-sat, min(sat, v)) for v in ned.flu_frd(x, y, z)]
        mav.send(px4.SetAttitudeTargetThrust(
            boot_ms, target[0], target[1], px4.ATTITUDE_THRUST_MASK,
            px4.quaternion_from_euler(0.0, 0.0, self.yaw_target), 0.0, 0.0, 0.0, 0.0, thrust))


class ArduPilotProfile(Profile):
    """ArduPilot's shared rules: pilot input only from its GCS id, custom mode = mode number."""
    autopilot, as_gcs = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, True
    modes: Dict[int, str] = {}

    def mode_name(self, custom_mode: int) -> str:
        return ardupilot.mode_text(self.modes, custom_mode)

    def mode_command(self) -> Tuple[float, float, float]:
        return (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                ardupilot.mode_number(self.modes, self.external_mode), 0.0)


class ArduSub(ArduPilotProfile):
    """Stock ArduSub without positioning: MANUAL_CONTROL as the GCS, in ALT_HOLD."""
    name, robots, modes, external_mode = "ardusub", ("auv",), SUB_MODES, "ALT_HOLD"
    firmware_keys = ("JS_GAIN_DEFAULT", "JS_THR_GAIN", "ACRO_YAW_P", "PILOT_SPEED_UP",
                     "PILOT_SPEED_DN", "THR_DZ")

    def pilot(self) -> SubPilot:
        f = self.firmware
        return SubPilot(js_gain=f["JS_GAIN_DEFAULT"], js_thr_gain=f["JS_THR_GAIN"],
                        acro_yaw_p=f["ACRO_YAW_P"], pilot_speed_up=f["PILOT_SPEED_UP"],
                        pilot_speed_dn=f["PILOT_SPEED_DN"], throttle_deadzone=f["THR_DZ"])

    def send(self, mav, target, setpoint, yaw_ned, now, boot_ms) -> None:
        """Forward and lateral thrust open loop (Lambda_K u), climb rate and yaw rate as ArduSub
        reads its sticks; FLU -> FRD for lateral and yaw, climb rate is up."""
        pilot = self.pilot()
        x, y, _, _ = self.thrust(setpoint)
        _, right, _ = ned.flu_frd(x, y, 0.0)
        _, _, yaw_rate_frd = ned.body_rates_flu_frd(0.0, 0.0, setpoint[3])
        mav.manual_control_send(target[0], pilot.stick_for_thrust(x),
                                pilot.stick_for_thrust(right),
                                pilot.stick_for_climb_rate(setpoint[2]),
                                pilot.stick_for_yaw_rate(yaw_rate_frd), 0)


class ArduRover(ArduPilotProfile):
    """Stock ArduPilot Rover on the omni boat: RC overrides as the GCS, in MANUAL."""
    name, robots, modes, external_mode = "ardurover", ("asv",), ROVER_MODES, "MANUAL"
    firmware_keys = ("PILOT_STEER_TYPE",)
    IGNORE = 65535

    def send(self, mav, target, setpoint, yaw_ned, now, boot_ms) -> None:
        """Throttle, steering (yaw right) and lateral (right) fractions, Lambda_K u each; with
        PILOT_STEER_TYPE 0 the firmware reverses steering astern, so it is sent reversed."""
        x, y, _, yaw = self.thrust(setpoint)
        _, right, _ = ned.flu_frd(x, y, 0.0)
        _, _, steer = ned.body_rates_flu_frd(0.0, 0.0, yaw)
        steer_type = int(self.firmware.get("PILOT_STEER_TYPE", 0))
        if steer_type == 0 and x < 0.0:
            steer = -steer
        total = abs(x) + abs(steer)
        if total > 1.0:                  # the firmware would scale both down: keep the ratio
            x, steer = x / total, steer / total
        pwm = RoverPilot(steer_type=steer_type).pwm(x, steer, right)
        channels = [pwm.get(ch, self.IGNORE) for ch in range(1, 9)]
        mav.rc_channels_override_send(target[0], target[1], *channels)


PROFILES: Dict[str, Type[Profile]] = {
    p.name: p for p in (Px4Velocity, Px4Uuv, ArduSub, ArduRover)}
