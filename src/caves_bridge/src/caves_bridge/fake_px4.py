"""Fake PX4s (caves_bridge.fake_fcu): `px4_velocity`, a PX4 that honours body velocity setpoints
(the paper's modified stack), and `px4_uuv`, stock PX4's UUV modules flown in OFFBOARD attitude.

Both enforce PX4's offboard rules (Commander, offboardCheck.cpp): OFFBOARD is refused unless
setpoints have streamed for over offboard_stream_s, and left for the COM_OBL_RC_ACT fallback when
they stop for COM_OF_LOSS_T. Only while armed in OFFBOARD is a setpoint acted on.
- px4_velocity: SET_POSITION_TARGET_LOCAL_NED velocity and yaw rate in MAV_FRAME_BODY_NED, passed
  on as the body twist (its velocity loop taken as ideal, tau = Lambda_K u).
- px4_uuv: SET_ATTITUDE_TARGET with thrust_body (type mask bit 32; roll and pitch rates ignored):
  uuv_att_control's attitude loop with its default gains gives the torques, thrust_body is passed
  on clipped to UUV_THRUST_SAT. Velocity setpoints are ignored (uuv_pos_control reads positions
  only), and counted.

`fake_fcu --autopilot px4_velocity --url udpout:127.0.0.1:14540` runs one with an ideal vehicle
behind it; the physics node embeds one per robot with the stub physics behind them (caves_sim).
"""
import math
from typing import Optional, Tuple

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ned, px4
from caves_bridge.fake_fcu import NEUTRAL, STILL, Command, FakeFcu, MixerInput, Telemetry, finite
from caves_bridge.low_level import UuvAttitudeGains, uuv_attitude

HOLD = px4.custom_mode(px4.MAIN_MODE_AUTO, px4.SUB_MODE_AUTO_LOITER)
ALTCTL = px4.custom_mode(px4.MAIN_MODE_ALTCTL)
STABILIZED = px4.custom_mode(px4.MAIN_MODE_STABILIZED)


class OffboardRules:
    """PX4's offboard stream rules, on the times setpoints arrive."""

    def __init__(self, stream_s: float = 1.0, loss_s: float = 0.5) -> None:
        self.stream_s, self.loss_s = stream_s, loss_s
        self.last: Optional[float] = None
        self.stream_since: Optional[float] = None

    def setpoint(self, now: float) -> None:
        if self.lost(now):
            self.stream_since = now
        self.last = now

    def lost(self, now: float) -> bool:
        return self.last is None or now - self.last > self.loss_s

    def may_enter(self, now: float) -> bool:
        return not self.lost(now) and self.stream_since is not None and \
            now - self.stream_since > self.stream_s



# COM_OBL_RC_ACT -> the mode PX4 falls back to when the offboard signal is lost
# (failsafe.cpp fromOffboardLossActParam); None: disarm (6 Terminate, 7 Disarm)
LOSS_ACTIONS = {0: px4.custom_mode(px4.MAIN_MODE_POSCTL), 1: ALTCTL, 2: STABILIZED,
                3: px4.custom_mode(px4.MAIN_MODE_AUTO, px4.SUB_MODE_AUTO_RTL),
                4: px4.custom_mode(px4.MAIN_MODE_AUTO, px4.SUB_MODE_AUTO_LAND), 5: HOLD,
                6: None, 7: None}
NEEDS_POSITION = {px4.MAIN_MODE_POSCTL, px4.MAIN_MODE_AUTO}


class FakePx4(FakeFcu):
    """px4_velocity: a PX4 that flies body velocity setpoints (it has the local velocity estimate
    offboardCheck.cpp demands for them, and a position for its loss action)."""
    AUTOPILOT = mavlink.MAV_AUTOPILOT_PX4
    VERSION = (1, 15, 4)
    PARAMS = {"MAV_SYS_ID": 1, "COM_OF_LOSS_T": 1.0, "COM_OBL_RC_ACT": 5, "UUV_STAB_MODE": 1,
              "UUV_THRUST_SAT": 0.1, "UUV_TORQUE_SAT": 0.3}
    INT_PARAMS = frozenset({"MAV_SYS_ID", "COM_OBL_RC_ACT", "UUV_STAB_MODE"})
    HAS_POSITION = True

    def __init__(self, url: str, vehicle: str = "auv", offboard_stream_s: float = 1.0,
                 **kwargs) -> None:
        super().__init__(url, vehicle, **kwargs)
        self.rules_offboard = OffboardRules(offboard_stream_s, self.params["COM_OF_LOSS_T"])
        self.mode = px4.custom_mode(px4.MAIN_MODE_MANUAL)
        self.setpoint: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)   # FRD

    @property
    def in_offboard(self) -> bool:
        return px4.main_mode(self.mode) == px4.MAIN_MODE_OFFBOARD

    @property
    def engaged(self) -> bool:
        return self.armed and self.in_offboard

    def mode_name(self, mode: Optional[int] = None) -> str:
        return px4.mode_name(self.mode if mode is None else mode)

    def set_mode(self, mode: int, now: float) -> Tuple[int, str]:
        if px4.main_mode(mode) == px4.MAIN_MODE_OFFBOARD and not self.rules_offboard.may_enter(now):
            self.log("refused", mode="OFFBOARD", why="no setpoint stream for over %.1f s"
                     % self.rules_offboard.stream_s)
            return mavlink.MAV_RESULT_DENIED, "Switching to Offboard is currently not available"
        if px4.main_mode(mode) in NEEDS_POSITION and not self.HAS_POSITION:
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED, "No valid local position"
        self.change_mode(mode, "DO_SET_MODE")
        return mavlink.MAV_RESULT_ACCEPTED, ""

    def rules(self, now: float, dt: float) -> None:
        self.rules_offboard.loss_s = self.params["COM_OF_LOSS_T"]
        if self.in_offboard and self.rules_offboard.lost(now):
            fallback = LOSS_ACTIONS.get(int(self.params["COM_OBL_RC_ACT"]), HOLD)
            why = "setpoints stopped for over %.1f s" % self.rules_offboard.loss_s
            if fallback is None:
                self.disarm(why)
                fallback = px4.custom_mode(px4.MAIN_MODE_MANUAL)
            elif px4.main_mode(fallback) in NEEDS_POSITION and not self.HAS_POSITION:
                fallback = ALTCTL          # the cascade: POSCTL/Hold cannot run -> ALTCTL
            self.change_mode(fallback, why)

    def targeted(self, msg) -> bool:
        """mavlink_receiver: a setpoint counts only aimed at us (or at everyone)."""
        return msg.target_system in (0, self.system_id)

    def handle_control(self, msg, now: float) -> bool:
        if msg.get_type() != "SET_POSITION_TARGET_LOCAL_NED" or not self.targeted(msg):
            return msg.get_type() == "SET_ATTITUDE_TARGET" and self._ignore(msg)
        self.log("setpoint", frame=msg.coordinate_frame, type_mask=msg.type_mask,
                 v=[msg.vx, msg.vy, msg.vz], yaw_rate=msg.yaw_rate)
        values = (msg.vx, msg.vy, msg.vz, msg.yaw_rate)
        if msg.coordinate_frame != px4.SETPOINT_FRAME \
                or msg.type_mask != px4.VELOCITY_YAW_RATE_MASK or not finite(*values):
            self.ignored += 1
            return True
        self.setpoint = values
        self.rules_offboard.setpoint(now)
        return True

    def _ignore(self, msg) -> bool:
        self.ignored += 1
        self.log("ignored", message=msg.get_type())
        return True

    def command(self) -> Command:
        """The body twist (FLU) the vehicle is to follow: the setpoint while armed in OFFBOARD."""
        if not self.engaged:
            return STILL
        vx, vy, vz = ned.flu_frd(*self.setpoint[:3])
        _, _, yaw_rate = ned.body_rates_flu_frd(0.0, 0.0, self.setpoint[3])
        return (vx, vy, vz, 0.0, 0.0, yaw_rate)


class FakePx4Uuv(FakePx4):
    """px4_uuv: stock PX4 (main) with the UUV modules; no position estimate (U's premise)."""
    HAS_POSITION = False
    VERSION = (1, 16, 0)
    PARAMS = dict(FakePx4.PARAMS, COM_OBL_RC_ACT=0)     # PX4's default: Position (-> ALTCTL)

    def __init__(self, url: str, vehicle: str = "auv", **kwargs) -> None:
        super().__init__(url, vehicle, **kwargs)
        self.q_d: Tuple[float, float, float] = (0.0, 0.0, 0.0)      # roll, pitch, yaw NED
        self.thrust: Tuple[float, float, float] = (0.0, 0.0, 0.0)   # FRD

    def handle_control(self, msg, now: float) -> bool:
        kind = msg.get_type()
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            # uuv_pos_control never reads the velocity fields; NaN positions: thrust zeroed
            return self._ignore(msg)
        if kind != "SET_ATTITUDE_TARGET" or not self.targeted(msg):
            return False
        mask = msg.type_mask
        thrust = tuple(getattr(msg, "thrust_body", (math.nan,) * 3))
        self.log("setpoint", type_mask=mask, q=list(msg.q), thrust_body=list(thrust))
        attitude = not mask & mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
        rates = not mask & (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                            | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE)
        if not attitude or rates or not finite(*msg.q):
            return self._ignore(msg)     # rates only: the attitude is not held, no thrust_body
        self.q_d = px4.euler_from_quaternion(msg.q)
        # without bit 32, fill_thrust gives a submarine the scalar thrust on x only
        self.thrust = thrust if mask & px4.THRUST_BODY_SET else (msg.thrust, 0.0, 0.0)
        self.rules_offboard.setpoint(now)
        return True

    def attitude_loop(self, s: Telemetry, dt: float) -> Tuple[float, ...]:
        """uuv_att_control, one step: torques for the attitude target, thrust passed on."""
        attitude = ned.attitude_enu_ned(s.roll, s.pitch, s.yaw)
        rates = ned.body_rates_flu_frd(s.p, s.q, s.r)
        gains = UuvAttitudeGains(torque_sat=self.params["UUV_TORQUE_SAT"],
                                 thrust_sat=self.params["UUV_THRUST_SAT"])
        torque, thrust = uuv_attitude(gains, attitude, rates, self.q_d, self.thrust)
        fx, fy, fz = ned.flu_frd(*thrust)
        tx, ty, tz = ned.body_rates_flu_frd(*torque)
        return (fx, fy, fz, tx, ty, tz)

    def command(self) -> Command:
        return MixerInput(NEUTRAL.inputs, loop=self.attitude_loop) if self.engaged else NEUTRAL
