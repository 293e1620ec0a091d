"""What CAVES uses of ArduPilot (ArduSub on U, Rover on S), from its source (docs/robots.md cites
each file and function): mode numbers, and the pilot-input encodings as the firmware decodes them.

Each encoding has its inverse here: the bridge computes the stick that gives the wanted effect and
the fake autopilots decode it with the firmware's own arithmetic, so a test holds the two together.
"""
import math
from dataclasses import dataclass
from typing import Dict, Tuple

# ArduSub/mode.h, enum class Mode::Number
SUB_MODES: Dict[int, str] = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED",
                             7: "CIRCLE", 9: "SURFACE", 16: "POSHOLD", 19: "MANUAL",
                             20: "MOTOR_DETECT", 21: "SURFTRAK"}
SUB_REQUIRES_POSITION = {"AUTO", "GUIDED", "CIRCLE", "POSHOLD"}     # Mode::requires_GPS()
SUB_REQUIRES_DEPTH = {"ALT_HOLD", "SURFTRAK", "AUTO", "GUIDED", "CIRCLE", "POSHOLD"}
# Rover/mode.h, enum class Mode::Number
ROVER_MODES: Dict[int, str] = {0: "MANUAL", 1: "ACRO", 3: "STEERING", 4: "HOLD", 5: "LOITER",
                               6: "FOLLOW", 7: "SIMPLE", 8: "DOCK", 9: "CIRCLE", 10: "AUTO",
                               11: "RTL", 12: "SMART_RTL", 15: "GUIDED", 16: "INITIALISING"}
# Mode::requires_position() / requires_velocity() (ACRO on an omni frame needs neither)
ROVER_REQUIRES_POSITION = {"LOITER", "FOLLOW", "SIMPLE", "DOCK", "CIRCLE", "AUTO", "RTL",
                           "SMART_RTL", "GUIDED"}


def mode_number(modes: Dict[int, str], name: str) -> int:
    return next(number for number, n in modes.items() if n == name)


def mode_text(modes: Dict[int, str], number: int) -> str:
    return modes.get(number, "UNKNOWN(%d)" % number)


# RC input ranges shared by both vehicles (RCn_MIN / RCn_TRIM / RCn_MAX defaults)
PWM_MIN, PWM_TRIM, PWM_MAX = 1100, 1500, 1900
ANGLE_RANGE = 4500.0      # RC_Channel::set_angle(4500): attitude, forward, lateral, steering


def _clamp(value: float, lo: float, hi: float) -> float:
    return min(max(value, lo), hi)


def pwm_to_angle(pwm: float, dead_zone: float, angle_range: float = ANGLE_RANGE) -> float:
    """RC_Channel::pwm_to_angle_dz_trim: -range..range, 0 within the dead zone around trim."""
    if pwm > PWM_TRIM + dead_zone:
        return angle_range * (pwm - PWM_TRIM - dead_zone) / (PWM_MAX - PWM_TRIM - dead_zone)
    if pwm < PWM_TRIM - dead_zone:
        return angle_range * (pwm - PWM_TRIM + dead_zone) / (PWM_TRIM - dead_zone - PWM_MIN)
    return 0.0


def angle_to_pwm(fraction: float, dead_zone: float) -> float:
    """The PWM that pwm_to_angle reads as fraction (-1..1) of its range: just past the dead zone."""
    f = _clamp(fraction, -1.0, 1.0)
    if f == 0.0:
        return float(PWM_TRIM)
    span = (PWM_MAX - PWM_TRIM - dead_zone) if f > 0 else (PWM_TRIM - dead_zone - PWM_MIN)
    return PWM_TRIM + math.copysign(dead_zone, f) + f * span


def norm_input(pwm: float) -> float:
    """RC_Channel::norm_input: -1..1 about trim, no dead zone (ArduSub's forward and lateral)."""
    if pwm >= PWM_TRIM:
        return _clamp((pwm - PWM_TRIM) / (PWM_MAX - PWM_TRIM), -1.0, 1.0)
    return _clamp((pwm - PWM_TRIM) / (PWM_TRIM - PWM_MIN), -1.0, 1.0)


@dataclass(frozen=True)
class SubPilot:
    """The ArduSub parameters that turn MANUAL_CONTROL into motion in ALT_HOLD (their defaults:
    ArduSub/Parameters.cpp, Parameters.h defaults_table, config.h)."""
    js_gain: float = 0.5          # JS_GAIN
    js_thr_gain: float = 1.0      # JS_THR_GAIN
    acro_yaw_p: float = 3.375     # ACRO_YAW_P: centidegrees/s of yaw rate per centidegree of stick
    pilot_speed_up: float = 100.0    # PILOT_SPEED_UP, cm/s (the Sub defaults_table's value)
    pilot_speed_dn: float = 0.0      # PILOT_SPEED_DN, cm/s; 0 = PILOT_SPEED_UP
    throttle_deadzone: float = 100.0  # THR_DZ, of the throttle's 0..1000 control range

    YAW_DEAD_ZONE = 40.0          # Sub::init_rc_in: dead zone of the yaw channel, us
    THROTTLE_DEAD_ZONE = 30.0     # and of the throttle channel

    @property
    def speed_dn(self) -> float:
        return self.pilot_speed_dn or self.pilot_speed_up

    # -- joystick.cpp Sub::transform_manual_control_to_rc_override -----------------------------
    def stick_pwm(self, value: float) -> float:
        """x, y, r (-1000..1000) -> PWM: 1500 + 0.4 gain value, clamped to 1100..1900."""
        return _clamp(PWM_TRIM + 0.4 * self.js_gain * value, PWM_MIN, PWM_MAX)

    def throttle_pwm(self, z: float) -> float:
        """z (0..1000, 500 neutral) -> PWM: base + z scale, scale = 0.8 gain throttle_gain."""
        scale = 0.8 * self.js_gain * self.js_thr_gain
        return _clamp(z * scale + PWM_TRIM - 500.0 * scale, PWM_MIN, PWM_MAX)

    # -- what ALT_HOLD makes of the channels (mode_althold.cpp, Attitude.cpp) -------------------
    def thrust_fraction(self, value: float) -> float:
        """Forward or lateral: motors.set_forward(channel->norm_input()), open loop."""
        return norm_input(self.stick_pwm(value))

    def yaw_rate(self, r: float) -> float:
        """rad/s (about down, FRD): get_pilot_desired_yaw_rate(pwm_to_angle_dz_trim(dz gain))."""
        angle = pwm_to_angle(self.stick_pwm(r), self.YAW_DEAD_ZONE * self.js_gain)
        return math.radians(angle * self.acro_yaw_p / 100.0)

    def climb_rate(self, z: float) -> float:
        """m/s up: get_pilot_desired_climb_rate(control_in), 0 within THR_DZ of mid stick."""
        low = PWM_MIN + self.THROTTLE_DEAD_ZONE
        control = 1000.0 * max(0.0, self.throttle_pwm(z) - low) / (PWM_MAX - low)
        mid = 1000.0 * ((PWM_MIN + PWM_MAX) / 2.0 - low) / (PWM_MAX - low)
        top, bottom = mid + self.throttle_deadzone, mid - self.throttle_deadzone
        if control > top:
            return self.pilot_speed_up * (control - top) / (1000.0 - top) / 100.0
        if control < bottom:
            return self.speed_dn * (control - bottom) / bottom / 100.0
        return 0.0

    # -- the inverses the bridge sends ----------------------------------------------------------
    def stick_for_thrust(self, fraction: float) -> int:
        pwm = PWM_TRIM + fraction * (PWM_MAX - PWM_TRIM if fraction >= 0 else PWM_TRIM - PWM_MIN)
        return _stick((pwm - PWM_TRIM) / (0.4 * self.js_gain), -1000, 1000)

    def stick_for_yaw_rate(self, rate_frd: float) -> int:
        angle = math.degrees(rate_frd) * 100.0 / self.acro_yaw_p
        pwm = angle_to_pwm(angle / ANGLE_RANGE, self.YAW_DEAD_ZONE * self.js_gain)
        return _stick((pwm - PWM_TRIM) / (0.4 * self.js_gain), -1000, 1000)

    def stick_for_climb_rate(self, up: float) -> int:
        low = PWM_MIN + self.THROTTLE_DEAD_ZONE
        mid = 1000.0 * ((PWM_MIN + PWM_MAX) / 2.0 - low) / (PWM_MAX - low)
        top, bottom = mid + self.throttle_deadzone, mid - self.throttle_deadzone
        cm = up * 100.0
        if cm > 0.0:
            control = top + min(cm / self.pilot_speed_up, 1.0) * (1000.0 - top)
        elif cm < 0.0:
            control = bottom + max(cm / self.speed_dn, -1.0) * bottom
        else:
            control = mid
        pwm = low + control * (PWM_MAX - low) / 1000.0
        scale = 0.8 * self.js_gain * self.js_thr_gain
        return _stick((pwm - PWM_TRIM + 500.0 * scale) / scale, 0, 1000)


def _stick(value: float, lo: int, hi: int) -> int:
    """A MANUAL_CONTROL axis: rounded away from the dead zone's side (a stick just past it)."""
    return int(_clamp(math.copysign(math.ceil(abs(value) - 1e-9), value), lo, hi))


@dataclass(frozen=True)
class RoverPilot:
    """Rover's RC input in MANUAL (Rover/radio.cpp Rover::init_rc_in, mode_manual.cpp)."""
    dead_zone: float = 30.0       # RCn_DZ set by Rover::init_rc_in
    steer_type: int = 0           # PILOT_STEER_TYPE: 0 reverses steering when going astern

    STEER, THROTTLE, LATERAL = 1, 3, 4   # RC channels: RCMAP_ROLL, RCMAP_THROTTLE, RCMAP_YAW

    def inputs(self, pwm: Dict[int, float]) -> Tuple[float, float, float]:
        """(throttle, steering, lateral) -1..1 that ModeManual::update hands AP_MotorsUGV."""
        throttle = pwm_to_angle(pwm.get(self.THROTTLE, PWM_TRIM), self.dead_zone) / ANGLE_RANGE
        steering = pwm_to_angle(pwm.get(self.STEER, PWM_TRIM), self.dead_zone) / ANGLE_RANGE
        lateral = pwm_to_angle(pwm.get(self.LATERAL, PWM_TRIM), self.dead_zone) / ANGLE_RANGE
        if self.steer_type == 0 and throttle < 0.0:
            steering = -steering          # Mode::get_pilot_input: "steering_dir" astern
        total = abs(steering) + abs(throttle)
        if total > 1.0:                    # skid/omni: scaled down together
            steering, throttle = steering / total, throttle / total
        return throttle, steering, lateral

    def pwm(self, throttle: float, steering: float, lateral: float) -> Dict[int, int]:
        """The channels for wanted (throttle, steering, lateral); the caller keeps
        |throttle| + |steering| <= 1 and PILOT_STEER_TYPE != 0 (fcu-check says so)."""
        return {ch: int(round(angle_to_pwm(v, self.dead_zone + 0.5)))
                for ch, v in ((self.STEER, steering), (self.THROTTLE, throttle),
                              (self.LATERAL, lateral))}
