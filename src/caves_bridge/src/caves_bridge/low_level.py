"""The low-level loops the autopilots close, with their default gains (docs/robots.md), in the
fakes' own terms: inputs and outputs in the firmware's frames (NED, FRD), outputs as the
normalised -1..1 its mixer takes. Pure; the fakes call update() once per poll with its dt.
"""
import math
from dataclasses import dataclass, field
from typing import Tuple

from caves_common.angles import wrap_angle


def _clamp(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


@dataclass
class Pid:
    """AC_PID as ArduPilot runs it: P e + I integral(e) (bounded by imax) + D de/dt."""
    p: float
    i: float
    d: float
    imax: float
    integral: float = 0.0
    last_error: float = math.nan

    def update(self, error: float, dt: float, integrate: bool = True) -> float:
        if integrate and dt > 0.0:
            self.integral = _clamp(self.integral + self.i * error * dt, self.imax)
        derivative = 0.0 if math.isnan(self.last_error) or dt <= 0.0 else \
            (error - self.last_error) / dt
        self.last_error = error
        return self.p * error + self.integral + self.d * derivative

    def reset(self) -> None:
        self.integral, self.last_error = 0.0, math.nan


@dataclass
class ArduAxis:
    """One axis of AC_AttitudeControl_Sub: an angle target (moved by a rate target), the angle P
    (AC_ATC_SUB_ANGLE_P 6.0) giving a rate, limited, and the rate PID giving the mixer input."""
    rate_pid: Pid
    angle_p: float = 6.0
    rate_max: float = math.radians(180.0)    # ATC_RATE_Y_MAX (Sub defaults_table)
    target: float = math.nan

    def update(self, angle: float, rate: float, rate_target: float, dt: float) -> float:
        if math.isnan(self.target):
            self.target = angle
        self.target = wrap_angle(self.target + rate_target * dt)
        wanted = _clamp(rate_target + self.angle_p * wrap_angle(self.target - angle),
                        self.rate_max)
        return _clamp(self.rate_pid.update(wanted - rate, dt), 1.0)

    def reset(self) -> None:
        self.target = math.nan
        self.rate_pid.reset()


def sub_attitude() -> Tuple[ArduAxis, ArduAxis, ArduAxis]:
    """Roll, pitch, yaw with AC_AttitudeControl_Sub.h's defaults (RATE_RP 0.135/0.090/0.0036,
    IMAX 0.444; RATE_YAW 0.180/0.018/0, IMAX 0.222)."""
    return (ArduAxis(Pid(0.135, 0.090, 0.0036, 0.444)), ArduAxis(Pid(0.135, 0.090, 0.0036, 0.444)),
            ArduAxis(Pid(0.180, 0.018, 0.0, 0.222)))


@dataclass
class SubDepthHold:
    """ArduSub's AC_PosControl U axis in ALT_HOLD (mode_althold.cpp control_depth): the target
    depth moves with the pilot's climb rate and is held at neutral stick; position P 3.0 gives a
    velocity, velocity P 8.0 an acceleration, the acceleration PID (P 0.05, I 0.01 per m/s^2,
    IMAX 0.1: the metre-unit defaults) a throttle about the hover throttle 0.5, which the
    6-DOF mixer reads bidirectionally: vertical input = 2 (throttle - 0.5)."""
    pos_p: float = 3.0
    vel_p: float = 8.0
    accel: Pid = field(default_factory=lambda: Pid(0.05, 0.01, 0.0, 0.1))
    accel_max: float = 1.0            # PILOT_ACCEL_Z 100 cm/s^2 limits the target's acceleration
    target: float = math.nan
    rate: float = 0.0                 # the target's climb rate, slewed
    last_w: float = math.nan

    def update(self, z: float, w: float, climb_rate: float, dt: float) -> float:
        """z, w up (m, m/s); returns the vertical mixer input (up positive)."""
        if math.isnan(self.target):
            self.target = z
        step = self.accel_max * dt
        self.rate += _clamp(climb_rate - self.rate, step)
        self.target += self.rate * dt
        velocity = self.rate + self.pos_p * (self.target - z)
        acceleration = self.vel_p * (velocity - w)
        measured = 0.0 if math.isnan(self.last_w) or dt <= 0.0 else (w - self.last_w) / dt
        self.last_w = w
        throttle = 0.5 + self.accel.update(acceleration - measured, dt)
        return _clamp(2.0 * (throttle - 0.5), 1.0)

    def reset(self) -> None:
        self.target, self.rate, self.last_w = math.nan, 0.0, math.nan
        self.accel.reset()


@dataclass(frozen=True)
class UuvAttitudeGains:
    """uuv_att_control_params.yaml defaults (PX4 main)."""
    roll_p: float = 4.0
    roll_d: float = 1.5
    pitch_p: float = 4.0
    pitch_d: float = 2.0
    yaw_p: float = 4.0
    yaw_d: float = 2.0
    torque_sat: float = 0.3         # UUV_TORQUE_SAT
    thrust_sat: float = 0.1         # UUV_THRUST_SAT


def uuv_attitude(gains: UuvAttitudeGains, attitude: Tuple[float, float, float],
                 rates: Tuple[float, float, float], wanted: Tuple[float, float, float],
                 thrust: Tuple[float, float, float]) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
    """uuv_att_control control_attitude_geo in attitude mode: torque = -P e_R - D omega, per axis
    (e_R taken at small roll and pitch: the angle differences, yaw wrapped), thrust_body passed on;
    every axis clipped to its saturation, a non-finite one zeroed (constrain_actuator_commands).
    Angles and rates NED/FRD; returns (torque, thrust) normalised."""
    p = (gains.roll_p, gains.pitch_p, gains.yaw_p)
    d = (gains.roll_d, gains.pitch_d, gains.yaw_d)
    torque = tuple(-p[i] * wrap_angle(attitude[i] - wanted[i]) - d[i] * rates[i]
                   for i in range(3))

    def constrain(values, limit):
        return tuple(_clamp(v, limit) if math.isfinite(v) else 0.0 for v in values)
    return constrain(torque, gains.torque_sat), constrain(thrust, gains.thrust_sat)
