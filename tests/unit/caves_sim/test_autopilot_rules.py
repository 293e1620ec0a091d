"""The firmware encodings (caves_bridge.ardupilot) against the numbers ArduPilot's own arithmetic
gives, the profiles' configuration, and the thrust table the bridge shares with the simulator."""
import math

import pytest
import yaml

from caves_bridge.ardupilot import RoverPilot, SubPilot
from caves_bridge.bridge_config import parse_bridge_config
from caves_bridge.low_level import Pid, SubDepthHold
from caves_common.validation import ConfigError
from caves_sim.sim_config import load_sim_config
from caves_sim.vehicles import ThrustAllocator

from conftest import ROOT


def test_ardusub_sticks_decode_as_the_firmware_does():
    pilot = SubPilot()        # JS_GAIN 0.5: full stick is PWM 1700
    assert pilot.climb_rate(1000) == pytest.approx(0.381, abs=1e-3)     # ~38 cm/s
    assert pilot.climb_rate(500) == 0.0 and pilot.climb_rate(420) == 0.0  # within THR_DZ
    assert math.degrees(pilot.yaw_rate(1000)) == pytest.approx(71.9, abs=0.1)
    assert pilot.thrust_fraction(1000) == pytest.approx(0.5)             # gain x / 1000


@pytest.mark.parametrize("value", [0.0, 0.01, 0.05, 0.1, 0.2, -0.05, -0.2])
def test_ardusub_stick_inverses_round_trip_to_the_firmware_resolution(value):
    pilot = SubPilot()
    assert pilot.climb_rate(pilot.stick_for_climb_rate(value)) == pytest.approx(value, abs=3e-3)
    assert pilot.yaw_rate(pilot.stick_for_yaw_rate(value)) == pytest.approx(value, abs=3e-3)
    assert pilot.thrust_fraction(pilot.stick_for_thrust(value)) == pytest.approx(value, abs=2e-3)


def test_rover_overrides_round_trip_and_steering_reverses_astern_by_default():
    for throttle, steering, lateral in ((0.03, 0.01, -0.02), (0.0, 0.0, 0.0), (0.5, -0.2, 0.3)):
        pwm = RoverPilot(steer_type=3).pwm(throttle, steering, lateral)
        assert RoverPilot(steer_type=3).inputs(pwm) == pytest.approx(
            (throttle, steering, lateral), abs=3e-3)
    pwm = RoverPilot().pwm(-0.3, 0.2, 0.0)
    assert RoverPilot(steer_type=0).inputs(pwm)[1] == pytest.approx(-0.2, abs=3e-3)


def test_the_bridges_thrust_table_is_lambda_k_over_the_thrusters_axis_maximum():
    tree = yaml.safe_load((ROOT / "config" / "bridge.yaml").read_text())
    sim = load_sim_config(str(ROOT / "config" / "sim.yaml"))
    for robot in ("auv", "asv"):
        params = getattr(sim, robot)
        axis_max = ThrustAllocator(params).axis_max
        for axis, index in (("x", 0), ("y", 1), ("z", 2), ("yaw", 5)):
            if axis in tree["thrust_per_velocity"][robot]:
                assert tree["thrust_per_velocity"][robot][axis] == pytest.approx(
                    params.lambda_k[index] / axis_max[index], rel=1e-3), (robot, axis)


@pytest.fixture
def tree():
    return yaml.safe_load((ROOT / "config" / "bridge.yaml").read_text())


def test_each_profile_parses_for_its_robots_and_speaks_as_its_gcs(tree):
    assert parse_bridge_config(tree, "udpin:0.0.0.0:14540", autopilot="ardusub",
                               robot="auv").system_id == 255
    assert parse_bridge_config(tree, "udpin:0.0.0.0:14540", autopilot="ardurover",
                               robot="asv").system_id == 255
    assert parse_bridge_config(tree, "udpin:0.0.0.0:14540", robot="auv").autopilot == \
        "px4_velocity"


@pytest.mark.parametrize("autopilot, robot, message", [
    ("ardupilot", "auv", "autopilot: expected one of"),
    ("ardusub", "asv", "ardusub flies auv, not the asv robot"),
    ("ardurover", "auv", "ardurover flies asv")])
def test_a_wrong_profile_is_refused_naming_the_choices(tree, autopilot, robot, message):
    with pytest.raises(ConfigError, match=message):
        parse_bridge_config(tree, "udpin:0.0.0.0:14540", autopilot=autopilot, robot=robot)


@pytest.mark.parametrize("bad", [[], {"x": 1}, 3, None, True])
def test_an_autopilot_that_is_not_a_name_is_refused(tree, bad):
    """Found by the fuzzer under load: a list as `autopilot` raised TypeError."""
    with pytest.raises(ConfigError, match="autopilot: expected one of"):
        parse_bridge_config(dict(tree, autopilot=bad), "udpin:0.0.0.0:14540")


def test_a_profile_missing_a_firmware_parameter_is_refused(tree):
    del tree["profiles"]["ardusub"]["firmware"]["JS_GAIN_DEFAULT"]
    with pytest.raises(ConfigError, match="missing JS_GAIN_DEFAULT"):
        parse_bridge_config(tree, "udpin:0.0.0.0:14540", autopilot="ardusub", robot="auv")


def test_arduSub_depth_hold_settles_a_step_and_holds_against_a_weight():
    """The depth loop on a 1-D vehicle (U's heave mass with added mass, full thrust 120 N,
    1 N heavy): the target, 0.3 m down at 0.2 m/s, is reached and held within 2 cm."""
    hold, z, w, dt, mass = SubDepthHold(), 0.0, 0.0, 1.0 / 30.0, 13.5 + 18.68
    for k in range(int(40 / dt)):
        rate = -0.2 if k * dt < 1.5 else 0.0
        u = hold.update(z, w, rate, dt)
        w += (120.0 * u - 1.0 - 33.0 * w - 190.0 * w * abs(w)) / mass * dt
        z += w * dt
    assert z == pytest.approx(-0.3, abs=0.02) and abs(w) < 0.01


def test_the_pid_bounds_its_integral():
    pid = Pid(0.0, 1.0, 0.0, imax=0.1)
    for _ in range(100):
        pid.update(1.0, 0.1)
    assert pid.integral == pytest.approx(0.1)
