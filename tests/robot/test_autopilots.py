"""Each autopilot profile end to end: the bridge (roslaunch) and that firmware's fake over UDP:
signs, neutral on timeout, the external-control mode, refusals in words, failsafes; and
`caves fcu-check` against each fake, including misconfigured ones (it never arms)."""
import contextlib
import os
import signal
import subprocess

import pytest
from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import px4
from caves_experiments.runner import _stop

from conftest import ROOT, FakeRecord, await_true, free_udp_port, node_pid

FAKE = str(ROOT / "devel" / "lib" / "caves_bridge" / "fake_fcu")


@contextlib.contextmanager
def standalone(tmp_path, autopilot, *args):
    """A fake on its own port and a test client speaking as the GCS (system 255): (fake's
    record, client, port)."""
    port = free_udp_port()
    record = FakeRecord(tmp_path / ("%s.jsonl" % autopilot))
    fake = subprocess.Popen([FAKE, "--autopilot", autopilot, "--url", "udpout:127.0.0.1:%d" % port,
                             "--record", str(record.path), *args], start_new_session=True)
    client = px4.connect("udpin:127.0.0.1:%d" % port, 0, 255, 190)
    try:
        assert client.wait_heartbeat(timeout=10) is not None
        yield record, client, port
    finally:
        client.close()
        _stop(fake)


def stream_rate(record, n=40):
    """The control messages' rate at the fake, from its last n arrivals (Hz), once it has n."""
    events = await_true(lambda: (lambda e: e if len(e) >= n else None)(record.events("setpoint")),
                        10.0, "%d control messages at the fake" % n)
    times = [e["t"] for e in events][-n:]
    return (n - 1) / (times[-1] - times[0])


def frozen(rig):
    """The bridge stopped (SIGSTOP) for the block: its stream ends as if it had died."""
    pid = node_pid(rig.ns + "fcu_bridge")
    os.kill(pid, signal.SIGSTOP)
    return pid


# -- ArduSub -------------------------------------------------------------------------------------
def test_ardusub_sticks_have_the_signs_of_each_axis_and_go_neutral_on_timeout(rig_factory):
    rig = rig_factory(autopilot="ardusub")
    rig.await_link()
    cases = [((0.1, 0, 0), (0, 0, 0), lambda e: e["x"] > 0 and e["y"] == 0 and e["r"] == 0
              and e["z"] == 500),
             ((0, 0.1, 0), (0, 0, 0), lambda e: e["y"] < 0 and e["x"] == 0),   # left -> right<0
             ((0, 0, 0.1), (0, 0, 0), lambda e: e["z"] > 500),                # up -> climb
             ((0, 0, -0.1), (0, 0, 0), lambda e: e["z"] < 500),
             ((0, 0, 0), (0, 0, 0.2), lambda e: e["r"] < 0)]                  # left turn
    for linear, angular, seen in cases:
        rig.command(linear, angular)
        rig.await_setpoint(seen, "MANUAL_CONTROL for %s %s" % (linear, angular))
    rig.stop_commanding()
    rig.await_setpoint(lambda e: (e["x"], e["y"], e["z"], e["r"]) == (0, 0, 500, 0),
                       "neutral sticks (depth hold) after the cmd_vel timeout")
    assert stream_rate(rig.record) == pytest.approx(20.0, rel=0.25)    # setpoint_rate_hz


def test_ardusub_alt_hold_arming_and_the_pilot_input_failsafe(rig_factory):
    rig = rig_factory(autopilot="ardusub")
    rig.await_link()
    response = rig.call("external_control")
    assert response.success and response.message == "ALT_HOLD", response.message
    assert rig.call("arm").success

    def lost_control() -> int:   # also before the bridge's first MANUAL_CONTROL, if it was slow
        return sum(e["text"] == "Lost manual control" for e in rig.record.events("text"))
    before = lost_control()
    pid = frozen(rig)
    try:     # no MANUAL_CONTROL for FS_PILOT_TIMEOUT (3 s): "Lost manual control", disarmed
        await_true(lambda: lost_control() > before, 8.0, "the pilot failsafe")
        await_true(lambda: rig.record.last("armed")["armed"] is False, 2.0, "disarmed")
    finally:
        os.kill(pid, signal.SIGCONT)


def test_ardusub_without_depth_sensor_refuses_alt_hold_and_says_why(rig_factory):
    rig = rig_factory(autopilot="ardusub", fake_args=["--no-depth-sensor"])
    rig.await_link()
    response = rig.call("external_control")
    assert not response.success
    assert "refused ALT_HOLD: FAILED" in response.message, response.message
    assert "Depth sensor is not connected." in response.message, response.message


def test_ardusub_refuses_guided_without_position_and_other_senders_pilot_input(tmp_path):
    with standalone(tmp_path, "ardusub") as (record, gcs, port):
        gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0,
                                  mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 0, 0, 0, 0, 0)
        text = gcs.recv_match(type="STATUSTEXT", blocking=True, timeout=5)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_FAILED
        assert text is not None and "GUIDED requires position" in text.text
        gcs.mav.manual_control_send(2, 500, 0, 500, 0, 0)              # aimed at another vehicle
        gcs.mav.srcSystem = 1                                          # the companion's own id
        gcs.mav.manual_control_send(1, 500, 0, 500, 0, 0)
        await_true(lambda: len(record.events("ignored")) >= 2, 5.0, "both ignored")
        assert not record.events("setpoint")


# -- PX4 UUV -------------------------------------------------------------------------------------
def test_px4_uuv_thrust_body_signs_level_attitude_and_offboard(rig_factory):
    rig = rig_factory(autopilot="px4_uuv")
    rig.await_link()
    rig.command((0.1, 0.1, 0.1))       # forward, left, up -> FRD thrust: +, -, -
    event = rig.await_setpoint(lambda e: e["thrust_body"][0] > 0 and e["thrust_body"][1] < 0
                               and e["thrust_body"][2] < 0, "thrust_body forward, left, up")
    assert event["type_mask"] == px4.ATTITUDE_THRUST_MASK
    roll, pitch, _ = px4.euler_from_quaternion(event["q"])
    assert roll == pytest.approx(0.0, abs=1e-6) and pitch == pytest.approx(0.0, abs=1e-6)
    assert max(abs(v) for v in event["thrust_body"]) <= 0.1 + 1e-6    # UUV_THRUST_SAT
    assert stream_rate(rig.record) == pytest.approx(20.0, rel=0.25)
    response = rig.call("external_control")
    assert response.success and response.message == "OFFBOARD", response.message
    assert rig.call("arm").success
    rig.stop_commanding()
    rig.await_setpoint(lambda e: e["thrust_body"] == [0.0, 0.0, 0.0],
                       "zero thrust after the cmd_vel timeout")
    pid = frozen(rig)
    try:     # COM_OF_LOSS_T 1 s, COM_OBL_RC_ACT 0 (Position): no position -> ALTCTL
        await_true(lambda: (rig.record.last("mode") or {}).get("mode") == "ALTCTL", 6.0,
                   "the offboard-loss fallback")
    finally:
        os.kill(pid, signal.SIGCONT)


def test_px4_uuv_ignores_velocity_setpoints(tmp_path):
    with standalone(tmp_path, "px4_uuv") as (record, gcs, _):
        for _ in range(5):
            gcs.mav.set_position_target_local_ned_send(0, 1, 1, px4.SETPOINT_FRAME,
                                                       px4.VELOCITY_YAW_RATE_MASK, 0, 0, 0,
                                                       0.1, 0, 0, 0, 0, 0, 0, 0)
        await_true(lambda: len(record.events("ignored")) >= 5, 5.0, "velocity setpoints ignored")
        gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0,
                                  mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                  px4.MAIN_MODE_OFFBOARD, 0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_DENIED   # no usable stream


# -- ArduPilot Rover -----------------------------------------------------------------------------
def test_ardurover_overrides_signs_manual_and_the_radio_failsafe(rig_factory):
    rig = rig_factory(autopilot="ardurover")
    rig.await_link()
    cases = [((0.1, 0, 0), (0, 0, 0), lambda p: p["3"] > 1500 and p["1"] == p["4"] == 1500),
             ((0, 0.1, 0), (0, 0, 0), lambda p: p["4"] < 1500),      # left -> lateral right<0
             ((0, 0, 0), (0, 0, 0.2), lambda p: p["1"] < 1500),      # left turn -> steer < 0
             ((-0.1, 0, 0), (0, 0, 0.2), lambda p: p["3"] < 1500 and p["1"] > 1500)]  # astern
    for linear, angular, seen in cases:
        rig.command(linear, angular)
        rig.await_setpoint(lambda e: seen(e["pwm"]), "RC overrides for %s %s" % (linear, angular))
    rig.stop_commanding()
    rig.await_setpoint(lambda e: e["pwm"] == {"1": 1500, "3": 1500, "4": 1500},
                       "neutral overrides after the cmd_vel timeout")
    assert stream_rate(rig.record) == pytest.approx(20.0, rel=0.25)
    response = rig.call("external_control")
    assert response.success and response.message == "MANUAL", response.message
    assert rig.call("arm").success
    pid = frozen(rig)
    try:
        await_true(lambda: (rig.record.last("mode") or {}).get("mode") == "HOLD", 8.0,
                   "HOLD after the radio failsafe (1 s + FS_TIMEOUT 1.5 s)")
    finally:
        os.kill(pid, signal.SIGCONT)


def test_a_profile_for_another_firmware_sends_nothing_and_says_so(rig_factory):
    rig = rig_factory(autopilot="ardusub", fake_autopilot="px4_velocity")
    await_true(lambda: rig.diagnostic() and "the FCU is PX4" in rig.diagnostic()[2], 20.0,
               "the diagnostics to name the FCU's firmware")
    response = rig.call("arm")
    assert not response.success and "the FCU is PX4 but autopilot:=ardusub" in response.message
    assert not rig.record.events("setpoint") and not rig.record.events("armed")


# -- fcu-check -----------------------------------------------------------------------------------
def fcu_check(port, *args, timeout=60):
    return subprocess.run([str(ROOT / "caves"), "fcu-check", "udpin:127.0.0.1:%d" % port,
                           *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("autopilot, fake_args, robot", [
    ("ardusub", [], "auv"), ("px4_uuv", ["--param", "COM_OBL_RC_ACT=1"], "auv"),
    ("px4_velocity", [], "auv"), ("ardurover", [], "asv")])
def test_fcu_check_passes_a_well_set_up_fcu_and_never_arms(tmp_path, autopilot, fake_args, robot):
    with standalone(tmp_path, autopilot, *fake_args, "--start-depth", "-0.5") as (record, _, port):
        result = fcu_check(port, "--autopilot", autopilot, "--robot", robot)
    assert result.returncode == 0, result.stdout + result.stderr
    lines = result.stdout.splitlines()[1:]
    assert lines and all(line.startswith("ok ") for line in lines), result.stdout
    assert any("firmware " in line for line in lines) and any("ATTITUDE at" in line
                                                              for line in lines)
    assert not record.events("armed") and not record.events("mode") \
        and not record.events("param"), "fcu-check changed the FCU"


@pytest.mark.parametrize("autopilot, param, robot, named", [
    ("ardusub", "SYSID_MYGCS=254", "auv", "SYSID_MYGCS = 254: is 254, the bridge assumes 255"),
    ("ardusub", "JS_GAIN_DEFAULT=0.7", "auv", "set JS_GAIN_DEFAULT=0.5 on the FCU"),
    ("ardusub", "FS_PILOT_INPUT=0", "auv", "set FS_PILOT_INPUT=2"),
    ("px4_uuv", "COM_OBL_RC_ACT=0", "auv", "set 1 (Altitude: hold depth)"),
    ("ardurover", "FS_THR_ENABLE=0", "asv", "FS_THR_ENABLE = 0"),
    ("ardurover", "RC_OVERRIDE_TIME=0", "asv", "overrides are disabled")])
def test_fcu_check_names_what_to_change_on_a_misconfigured_fcu(tmp_path, autopilot, param, robot,
                                                               named):
    with standalone(tmp_path, autopilot, "--param", param) as (record, _, port):
        result = fcu_check(port, "--autopilot", autopilot, "--robot", robot)
    assert result.returncode == 1, result.stdout + result.stderr
    fixes = [line for line in result.stdout.splitlines() if line.startswith("FIX")]
    assert len(fixes) == 1 and named in fixes[0], result.stdout
    assert not record.events("armed") and not record.events("mode")


def test_fcu_check_on_another_firmware_and_on_no_fcu(tmp_path):
    with standalone(tmp_path, "px4_velocity") as (_, _, port):
        # its default wait: the FCU is there, and its 1 Hz heartbeat may take a second and more
        # to arrive on a loaded machine
        result = fcu_check(port, "--autopilot", "ardusub")
    assert result.returncode == 1, result.stdout
    assert "FIX  autopilot PX4" in result.stdout and "choose the profile" in result.stdout
    result = fcu_check(free_udp_port(), "--timeout", "1")
    assert result.returncode == 2 and "no HEARTBEAT" in result.stdout, result.stdout
