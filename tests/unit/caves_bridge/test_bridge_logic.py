"""The bridge's pure parts: REP 103 <-> PX4 conversion, the command gate, depth from pressure, the
link monitor, PX4's offboard rules and the configuration."""
import math
import time

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from caves_bridge import ned, px4
from caves_bridge.bridge_config import parse_bridge_config
from caves_bridge.command_gate import CommandGate
from caves_bridge.depth import POND_WATER_DENSITY, STANDARD_ATMOSPHERE_HPA, DepthFromPressure
from caves_bridge.fake_px4 import OffboardRules
from caves_bridge.link_monitor import LinkMonitor
from caves_common.frames import rotation_from_rpy
from caves_common.validation import ConfigError

from conftest import ROOT

ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_FRD = np.diag([1.0, -1.0, -1.0])
angle = st.floats(-1.4, 1.4)


@given(angle, angle, st.floats(-math.pi, math.pi))
def test_attitude_conversion_is_the_frame_change_of_the_rotation(roll, pitch, yaw):
    """R_NED_FRD = P R_ENU_FLU F, and the map is its own inverse."""
    expected = ENU_NED @ rotation_from_rpy(roll, pitch, yaw) @ FLU_FRD
    converted = ned.attitude_enu_ned(roll, pitch, yaw)
    assert np.allclose(rotation_from_rpy(*converted), expected, atol=1e-9)
    back = ned.attitude_enu_ned(*converted)
    assert np.allclose(rotation_from_rpy(*back), rotation_from_rpy(roll, pitch, yaw), atol=1e-9)


def test_named_headings_and_body_vectors():
    assert ned.attitude_enu_ned(0.0, 0.0, 0.0)[2] == pytest.approx(math.pi / 2)   # east
    assert ned.attitude_enu_ned(0.0, 0.0, math.pi / 2)[2] == pytest.approx(0.0)   # north
    assert ned.flu_frd(1.0, 2.0, 3.0) == (1.0, -2.0, -3.0)       # left -> -right, up -> -down
    assert ned.enu_ned(1.0, 2.0, 3.0) == (2.0, 1.0, -3.0)        # east, north, up -> N, E, D
    assert ned.body_rates_flu_frd(0.1, 0.2, 0.3) == (0.1, -0.2, -0.3)


def test_px4_modes_and_the_setpoint_mask():
    assert px4.VELOCITY_YAW_RATE_MASK == 1479 and px4.SETPOINT_FRAME == 8
    offboard = px4.custom_mode(px4.MAIN_MODE_OFFBOARD)
    assert offboard == 6 << 16 and px4.mode_name(offboard) == "OFFBOARD"
    assert px4.mode_name(px4.custom_mode(4, 3)) == "HOLD"
    assert px4.is_armed(128 | 1) and not px4.is_armed(1)


U_MAX = {"x": 0.1, "y": 0.1, "z": 0.2, "roll": 0.2, "pitch": 0.2, "yaw": 0.2}


def test_the_gate_clamps_counts_and_drops_roll_and_pitch_rates():
    gate = CommandGate(U_MAX, 0.5)
    gate.receive((0.05, -0.5, 0.1, 0.3, -0.3, 0.4), now=0.0)
    assert gate.setpoint(0.1) == (0.05, -0.1, 0.1, 0.2)
    assert gate.clamped == 1 and gate.malformed == 0
    gate.receive((0.05, 0.0, 0.0, 0.0, 0.0, 0.0), now=0.2)
    assert gate.clamped == 1


def test_the_surface_robot_gets_no_vertical_velocity():
    gate = CommandGate({"x": 0.1, "y": 0.1, "yaw": 0.2}, 0.5)
    gate.receive((0.05, 0.0, 0.3, 0.0, 0.0, 0.1), now=0.0)
    assert gate.setpoint(0.0) == (0.05, 0.0, 0.0, 0.1) and gate.clamped == 1


@pytest.mark.parametrize("bad", [(math.nan, 0, 0, 0, 0, 0), (0, 0, 0, 0, 0, math.inf), (0.0,) * 5])
def test_a_malformed_command_means_zero_velocity(bad):
    gate = CommandGate(U_MAX, 0.5)
    gate.receive((0.05, 0.0, 0.0, 0.0, 0.0, 0.0), now=0.0)
    gate.receive(bad, now=0.1)
    assert gate.setpoint(0.2) == (0.0, 0.0, 0.0, 0.0) and gate.malformed == 1


def test_no_command_for_the_timeout_means_zero_velocity():
    gate = CommandGate(U_MAX, 0.5)
    assert gate.setpoint(0.0) == (0.0,) * 4 and gate.timed_out(0.0)   # none yet
    gate.receive((0.05, 0.0, 0.0, 0.0, 0.0, 0.1), now=1.0)
    assert gate.setpoint(1.5) == (0.05, 0.0, 0.0, 0.1)
    assert gate.setpoint(1.51) == (0.0,) * 4 and gate.age(1.51) == pytest.approx(0.51)


def test_depth_is_calibrated_at_the_surface_and_rejects_impossible_readings():
    depth = DepthFromPressure(997.0, calibration_samples=3)
    assert [depth.depth(p) for p in (1013.0, 1013.5, 1014.0)][:2] == [None, None]
    assert depth.surface_hpa == pytest.approx(1013.5)
    # 1 m of fresh water: 997 * 9.80665 Pa = 97.77 hPa
    assert depth.depth(1013.5 + 97.7723) == pytest.approx(-1.0, abs=1e-4)
    assert depth.depth(math.nan) is None and depth.depth(-1.0) is None and depth.rejected == 2
    assert depth.depth(depth.pressure(-0.42)) == pytest.approx(-0.42)


@pytest.mark.parametrize("hpa", [1e30, -1e30, 0.0, 299.0, 31301.0, math.inf])
def test_pressures_no_sensor_in_a_pond_reads_are_refused_where_they_enter(hpa):
    """A forged or broken SCALED_PRESSURE2 (1e30 hPa gave a depth of -1e28 m): refused and
    counted by the bridge, calibrated or not; it never becomes a depth."""
    calibrating = DepthFromPressure(997.0, calibration_samples=1)
    assert calibrating.depth(hpa) is None and calibrating.rejected == 1
    assert not calibrating.calibrated
    calibrated = DepthFromPressure(997.0, surface_hpa=1013.25)
    assert calibrated.depth(hpa) is None and calibrated.rejected == 1


def test_depths_beyond_the_physical_range_are_refused_after_calibration():
    depth = DepthFromPressure(997.0, surface_hpa=1013.25)
    assert depth.depth(depth.pressure(-299.0)) == pytest.approx(-299.0)
    assert depth.depth(depth.pressure(-301.0)) is None                 # below 300 m
    assert depth.depth(1013.25 - 0.5 * 97.77) == pytest.approx(0.5, abs=1e-3)
    assert depth.depth(1013.25 - 2.0 * 97.77) is None                  # 2 m above the water
    assert depth.rejected == 2


def test_a_given_surface_pressure_needs_no_calibration():
    depth = DepthFromPressure(1025.0, surface_hpa=1000.0)
    assert depth.depth(1000.0) == 0.0 and depth.calibrated


def test_the_link_is_lost_once_after_the_timeout_and_recovers():
    link = LinkMonitor(2.0)
    assert link.state == "waiting" and link.update(100.0) is None   # never up: not "lost"
    assert link.beat(0.0) is None and link.state == "up"
    assert link.update(2.0) is None
    assert link.update(2.01) == "lost" and link.update(3.0) is None and link.losses == 1
    assert link.beat(5.0) == "recovered" and link.state == "up"


def test_px4_offboard_rules():
    rules = OffboardRules(stream_s=1.0, loss_s=0.5)
    assert not rules.may_enter(0.0)
    for k in range(11):
        rules.setpoint(k * 0.1)
    assert not rules.may_enter(1.0)        # streamed for exactly 1 s, not over
    rules.setpoint(1.05)
    assert rules.may_enter(1.06)
    assert rules.lost(1.56) and not rules.may_enter(1.56)
    rules.setpoint(2.0)                    # a new stream starts its own second
    assert not rules.may_enter(2.5)


@pytest.fixture
def bridge_tree():
    with open(ROOT / "config" / "bridge.yaml", encoding="utf-8") as stream:
        return yaml.safe_load(stream)


def test_the_shipped_bridge_configuration_parses(bridge_tree):
    config = parse_bridge_config(bridge_tree, "/dev/ttyAMA0:921600")
    assert (config.fcu_url, config.baud) == ("/dev/ttyAMA0", 921600)
    assert config.surface_pressure_hpa is None and config.setpoint_rate_hz >= 10.0
    assert parse_bridge_config(bridge_tree, "/dev/ttyACM0", 57600).baud == 57600
    assert parse_bridge_config(bridge_tree, "udpin:0.0.0.0:14540").fcu_url == "udpin:0.0.0.0:14540"


@pytest.mark.parametrize("url, message", [("fcu.log", "~fcu_url: expected udpin"),
                                          ("udpin:0.0.0.0:99999", "port out of range"),
                                          (14540, "~fcu_url: expected a string")])
def test_bad_fcu_urls_are_refused(bridge_tree, url, message):
    with pytest.raises(ConfigError, match=message):
        parse_bridge_config(bridge_tree, url)


@pytest.mark.parametrize("key, value, message", [
    ("setpoint_rate_hz", 5.0, "bridge.setpoint_rate_hz: must be >= 10"),
    ("cmd_vel_timeout_s", 0.0, "bridge.cmd_vel_timeout_s: must be > 0"),
    ("pressure_message", "VFR_HUD", "bridge.pressure_message: expected one of"),
    ("system_id", 300, r"bridge.system_id: must be in \[1, 255\]"),
    ("fcu_system_id", 0, "bridge.fcu_system_id: expected an integer >= 1"),
    ("fcu_component_id", 191, "the bridge cannot have the FCU's ids"),
    ("surface_pressure_hpa", -1.0, "bridge.surface_pressure_hpa: must be >= 0"),
    ("signing_key", "abc", "bridge.signing_key: expected 64 hex digits"),
    ("signing_key", "zz" * 32, "bridge.signing_key: expected 64 hex digits"),
    ("signing_key", 12, "bridge.signing_key: expected 64 hex digits"),
    ("setpoint_hz", 20.0, "bridge.setpoint_hz: unknown key")])
def test_bad_bridge_settings_are_refused_by_name(bridge_tree, key, value, message):
    bridge_tree[key] = value
    with pytest.raises(ConfigError, match=message):
        parse_bridge_config(bridge_tree, "udpin:0.0.0.0:14540")


def test_a_serial_device_that_vanishes_is_dropped_said_once_and_reopened_at_the_period(bridge_tree):
    # a USB-serial unplugged mid-run (here: a pty closed under the bridge): every read of the dead
    # port fails at once; the bridge must not spin on it (it did: ~3700 loops and as many error
    # logs a second until the reopen period) but drop it, say so once and reopen on its period
    import os
    import pty
    import tty

    from caves_bridge.bridge import FcuBridge
    master, slave = pty.openpty()
    tty.setraw(slave)
    config = parse_bridge_config(bridge_tree, "%s:921600" % os.ttyname(slave))
    logs = []
    now = [0.0]
    bridge = FcuBridge(config, CommandGate({"x": 0.1, "y": 0.1, "yaw": 0.2}, 0.5),
                       lambda level, text: logs.append((level, text)), lambda *_: None,
                       lambda _: None, clock=lambda: now[0])
    bridge.spin_once(0.0)
    assert bridge.conn is not None and not logs
    os.close(master)
    os.close(slave)

    def read_errors():
        return [text for level, text in logs if "read failed" in text]
    # the kernel hangs the pty up in its own time (a starved machine: after the reads of a few
    # hundred loops): the simulated clock stands still until the first failed read
    deadline = time.monotonic() + 10.0
    while not read_errors() and time.monotonic() < deadline:
        bridge.spin_once(0.0)
    for _ in range(200):   # then 200 loops within one reopen period (simulated clock)
        now[0] += 0.001
        bridge.spin_once(0.0)
    assert len(read_errors()) == 1 and "reopening every" in read_errors()[0]
    assert bridge.conn is None and bridge.reconnects == 1
    now[0] += config.reconnect_period_s          # the next period: one reopen attempt, refused
    bridge.spin_once(0.0)
    bridge.spin_once(0.0)
    opens = [text for level, text in logs if "cannot open the FCU link" in text]
    assert len(opens) == 1 and bridge.conn is None


def test_a_forged_signature_never_moves_the_stream_timestamp():
    """pymavlink 2.4.50 stored a packet's timestamp before checking its signature; with
    px4.connect's check (signature first) a forged packet carrying the FCU's ids and a
    timestamp near 2^48 is refused and the genuine packets after it are still accepted."""
    from pymavlink.dialects.v20 import common as mavlink

    from caves_bridge import px4

    key, wrong = bytes(range(32)), bytes(32)

    def sender(secret: bytes, timestamp: int):
        out = []

        class Sink:
            def write(self, data):
                out.append(bytes(data))

        mav = mavlink.MAVLink(Sink(), srcSystem=1, srcComponent=1)
        mav.signing.secret_key, mav.signing.sign_outgoing = secret, True
        mav.signing.timestamp = timestamp
        return mav, out

    receiver = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    receiver.robust_parsing = True
    receiver.signing.secret_key = key
    receiver.check_signature = px4.signature_first(receiver.check_signature, key)
    forged, forged_out = sender(wrong, 2 ** 48 - 2)
    genuine, genuine_out = sender(key, 1000)
    forged.heartbeat_send(12, 12, 0, 0, 4)
    genuine.heartbeat_send(12, 12, 0, 0, 4)
    genuine.heartbeat_send(12, 12, 0, 0, 4)
    kinds = [m.get_type() for data in forged_out + genuine_out
             for m in receiver.parse_buffer(data) or ()]
    assert kinds == ["BAD_DATA", "HEARTBEAT", "HEARTBEAT"]
    assert receiver.signing.timestamp < 2 ** 40


def test_the_fake_autopilots_water_is_the_bridges():
    """The fakes' pressure sensors are in config/bridge.yaml's water: its depth reads back."""
    from caves_bridge.bridge_config import parse_bridge_config
    from caves_common.validation import load_yaml
    config = parse_bridge_config(load_yaml(str(ROOT / "config" / "bridge.yaml"), "bridge"),
                                 "udpin:0.0.0.0:14540")
    assert config.water_density_kg_m3 == POND_WATER_DENSITY


def test_the_simulator_tells_the_bridges_its_fcus_surface_pressure():
    """sim.launch gives U's bridge the surface pressure of the simulated FCUs (U starts under
    water, so the bridge cannot calibrate it): the one value, caves_bridge.depth's."""
    import xml.etree.ElementTree as ElementTree
    launch = ElementTree.parse(str(ROOT / "launch" / "sim.launch")).getroot()
    values = [float(a.get("value")) for a in launch.iter("arg")
              if a.get("name") == "surface_pressure_hpa" and a.get("value")]
    assert values == [STANDARD_ATMOSPHERE_HPA]
