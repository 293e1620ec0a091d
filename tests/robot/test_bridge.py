"""caves_bridge/fcu_bridge against the fake PX4 (tests/robot/conftest.py): real processes, real
MAVLink over loopback UDP, a real roscore."""
import math
import os
import signal
import subprocess
import time

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import px4
from caves_common.frames import rotation_from_quaternion, rpy_from_rotation
from caves_experiments.runner import _stop

from conftest import ROOT, await_true, free_udp_port, node_pid

MASK, BODY_NED = 1479, 8   # velocity + yaw rate; MAV_FRAME_BODY_NED


def near(values, expected, tolerance=1e-6) -> bool:
    """MAVLink carries float32: 0.1 arrives as 0.10000000149."""
    return len(values) == len(expected) and \
        all(abs(a - b) < tolerance for a, b in zip(values, expected))


def test_the_constants_are_the_mavlink_ones():
    assert px4.VELOCITY_YAW_RATE_MASK == MASK and px4.SETPOINT_FRAME == BODY_NED


def test_setpoints_have_the_frame_mask_and_signs_of_each_axis(rig):
    # REP 103 body twist -> FRD: forward stays, left -> -y, up -> -z, yaw rate CCW -> -yaw rate
    cases = [((0.05, 0.0, 0.0), (0.0, 0.0, 0.0), ([0.05, 0.0, 0.0], 0.0)),
             ((0.0, 0.05, 0.0), (0.0, 0.0, 0.0), ([0.0, -0.05, 0.0], 0.0)),
             ((0.0, 0.0, 0.05), (0.0, 0.0, 0.0), ([0.0, 0.0, -0.05], 0.0)),
             ((0.0, 0.0, 0.0), (0.0, 0.0, 0.1), ([0.0, 0.0, 0.0], -0.1))]
    for linear, angular, (v, yaw_rate) in cases:
        rig.command(linear, angular)
        rig.await_setpoint(lambda e: near(e["v"], v) and near([e["yaw_rate"]], [yaw_rate]),
                           "setpoint v=%s yaw_rate=%s for cmd_vel %s %s"
                           % (v, yaw_rate, linear, angular))
    setpoints = await_true(lambda: (lambda s: s if s[-1]["t"] - s[0]["t"] > 2.1 else None)(
        rig.record.events("setpoint")), 5.0, "2 s of setpoints")
    assert {(e["frame"], e["type_mask"]) for e in setpoints} == {(BODY_NED, MASK)}
    window = [e for e in setpoints if e["t"] > setpoints[-1]["t"] - 2.0]
    assert len(window) >= 19, "fewer than 10 setpoints per second: %d in 2 s" % len(window)


def test_out_of_range_commands_are_clamped_and_malformed_ones_zeroed_and_counted(rig):
    rig.command((1.0, -1.0, 0.0), (0.0, 0.0, 5.0))   # u_max: 0.1 m/s, 0.2 rad/s
    rig.await_setpoint(lambda e: near(e["v"], [0.1, 0.1, 0.0]) and near([e["yaw_rate"]], [-0.2]),
                       "the clamped setpoint [0.1, 0.1 (FRD)], yaw rate -0.2")
    rig.command((float("nan"), 0.05, 0.0))
    since = rig.record.events("setpoint")[-1]["t"]
    rig.await_setpoint(lambda e: e["v"] == [0.0, 0.0, 0.0] and e["yaw_rate"] == 0.0,
                       "zero velocity for a NaN command", after=since)
    await_true(lambda: int(rig.link().get("cmd_vel_clamped", 0)) >= 1
               and int(rig.link().get("cmd_vel_malformed", 0)) >= 1, 5.0, "the counters")
    assert all(math.isfinite(x)
               for e in rig.record.events("setpoint") for x in e["v"] + [e["yaw_rate"]])


def test_no_cmd_vel_for_half_a_second_streams_zero_velocity(rig):
    rig.command((0.08, 0.0, 0.0))
    moving = rig.await_setpoint(lambda e: near(e["v"], [0.08, 0.0, 0.0]), "the forward setpoint")
    stopped_at = time.monotonic()
    rig.stop_commanding()
    zero = rig.await_setpoint(lambda e: e["v"] == [0.0, 0.0, 0.0], "zero after the timeout",
                              after=moving["t"])
    elapsed = time.monotonic() - stopped_at
    assert elapsed > 0.4, "zeroed before the 0.5 s timeout (%.2f s)" % elapsed
    # the stream goes on (PX4 would leave OFFBOARD otherwise)
    rig.await_setpoint(lambda e: e["v"] == [0.0, 0.0, 0.0], "the stream to continue",
                       after=zero["t"] + 1.0)
    assert all(e["v"] == [0.0, 0.0, 0.0]
               for e in rig.record.events("setpoint") if e["t"] > zero["t"])


def test_offboard_handshake_arming_and_the_loss_of_the_stream(rig):
    response = rig.call("external_control")
    assert response.success, response.message
    first = rig.record.events("setpoint")[0]["t"]
    entered = rig.record.last("mode")
    assert entered["mode"] == "OFFBOARD" and entered["t"] - first > 1.0, \
        "OFFBOARD requested before the setpoints streamed for 1 s"
    response = rig.call("arm")
    assert response.success and rig.record.last("armed")["armed"], response.message
    await_true(lambda: rig.link().get("mode") == "OFFBOARD" and rig.link().get("armed") == "True",
               5.0, "diagnostics: OFFBOARD, armed")
    # the bridge stops streaming (frozen): PX4 leaves OFFBOARD after 0.5 s
    bridge = node_pid("/bluerov/fcu_bridge")
    os.kill(bridge, signal.SIGSTOP)
    try:
        left = await_true(lambda: (lambda m: m if m["mode"] != "OFFBOARD" else None)(
            rig.record.last("mode")), 5.0, "the fake to leave OFFBOARD")
    finally:
        os.kill(bridge, signal.SIGCONT)
    assert left["mode"] == "HOLD"
    assert rig.call("disarm").success and not rig.record.last("armed")["armed"]


def test_the_bridge_asks_px4_for_its_telemetry_rates(rig):
    """SET_MESSAGE_INTERVAL for ATTITUDE (50 Hz) and SCALED_PRESSURE2 (20 Hz) when the link is
    up."""
    intervals = await_true(
        lambda: (lambda e: e if len(e) >= 2 else None)(rig.record.events("interval")),
        5.0, "two SET_MESSAGE_INTERVAL requests")
    assert {(e["message"], round(e["period_s"], 6)) for e in intervals} == \
        {(mavlink.MAVLINK_MSG_ID_ATTITUDE, 0.02), (mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2, 0.05)}


def test_the_fake_refuses_offboard_without_a_setpoint_stream(ros, tmp_path):
    """A ground station asks the fake for OFFBOARD with no setpoints: DENIED, as PX4 does."""
    port = free_udp_port()
    fake = subprocess.Popen([str(ROOT / "devel" / "lib" / "caves_bridge" / "fake_fcu"), "--url",
                             "udpout:127.0.0.1:%d" % port], start_new_session=True)
    gcs = px4.connect("udpin:127.0.0.1:%d" % port, 0, 255, 190)
    try:
        assert gcs.wait_heartbeat(timeout=10) is not None
        gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0,
                                  mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, px4.MAIN_MODE_OFFBOARD,
                                  0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_DENIED
    finally:
        gcs.close()
        _stop(fake)


def test_heartbeat_loss_is_an_error_and_the_link_recovers(rig):
    os.killpg(rig.fake.pid, signal.SIGSTOP)   # the FCU goes silent
    frozen = time.monotonic()
    try:
        lost = await_true(lambda: next((d for d in reversed(rig.diagnostics) if d[0] > frozen
                                        and d[3]["link"] == "lost"), None), 6.0, "link lost")
        assert lost[1] == 2 and "heartbeat" in lost[2]   # DiagnosticStatus.ERROR
        assert lost[0] - frozen > 1.9, "lost declared before 2 s of silence"
        time.sleep(2.0)   # let the bridge try to reconnect while the FCU stays silent
    finally:
        os.killpg(rig.fake.pid, signal.SIGCONT)
    back = await_true(lambda: next((d for d in reversed(rig.diagnostics) if d[0] > lost[0]
                                    and d[3]["link"] == "up"), None), 10.0, "link back up")
    assert int(back[3]["heartbeat_losses"]) == 1 and int(back[3]["reconnects"]) >= 1
    # the telemetry rates are asked again of the returned FCU
    await_true(lambda: len(rig.record.events("interval")) >= 4, 5.0, "the rates asked again")
    log = (rig.tmp / "bridge.log").read_text()
    assert "FCU heartbeat lost" in log and "FCU heartbeat back" in log
    since = rig.record.events("setpoint")[-1]["t"]
    rig.await_setpoint(lambda e: True, "setpoints after the recovery", after=since)


def test_depth_and_attitude_follow_the_vehicle_with_rep103_signs(rig):
    """Calibrated at the surface, then down at 0.1 m/s turning left: depth from SCALED_PRESSURE2
    (the hull's SCALED_PRESSURE stays at the surface pressure) and yaw from ATTITUDE, in REP 103."""
    await_true(lambda: "depth" in rig.latest, 10.0, "the first depth (after calibration)")
    assert abs(rig.latest["depth"].z) < 1e-3
    assert rig.call("external_control").success and rig.call("arm").success
    rig.command((0.0, 0.0, -0.1), (0.0, 0.0, 0.15))   # down, yaw CCW
    await_true(lambda: rig.latest["depth"].z < -0.2, 10.0, "the depth to pass -0.2 m")
    rig.command()
    time.sleep(0.3)   # the vehicle holds still: compare the bridge's view with the fake's truth
    truth = rig.record.last("truth")
    imu = rig.latest["imu"]
    q = imu.orientation
    yaw = rpy_from_rotation(rotation_from_quaternion(q.x, q.y, q.z, q.w))[2]
    assert abs(rig.latest["depth"].z - truth["z"]) < 0.005
    assert yaw > 0.1 and abs(yaw - truth["yaw"]) < 0.01
    assert rig.latest["depth"].header.frame_id == "bluerov/base_link"


def test_a_given_surface_pressure_is_used_without_calibration(rig_factory, tmp_path):
    config = (tmp_path / "bridge.yaml")
    text = (ROOT / "config" / "bridge.yaml").read_text().replace(
        "surface_pressure_hpa: 0.0", "surface_pressure_hpa: 1013.25")
    config.write_text(text)
    rig = rig_factory(fake_args=["--start-depth", "-0.5"], bridge_config=str(config))
    rig.await_link()
    await_true(lambda: "depth" in rig.latest, 10.0, "a depth")
    assert abs(rig.latest["depth"].z + 0.5) < 1e-3


def test_a_bad_fcu_url_is_refused_at_start_naming_the_key(ros, tmp_path):
    log = tmp_path / "bridge.log"
    with open(log, "w") as out:
        launch = subprocess.Popen(["roslaunch", str(ROOT / "launch" / "bridge.launch"),
                                   "robot:=auv", "namespace:=bluerov",
                                   "fcu_url:=fcu.log"], stdout=out, stderr=subprocess.STDOUT,
                                  env=ros, start_new_session=True)
    try:
        await_true(lambda: "process has died" in log.read_text(), 30.0, "the bridge to exit")
        text = log.read_text()
        assert "configuration refused: ~fcu_url: expected udpin:HOST:PORT" in text
        assert "exit code 1" in text
    finally:
        _stop(launch)


class SerialFcu:
    """The FCU's end of a pseudo-terminal: the bridge opens the other end as its serial device."""

    def __init__(self) -> None:
        import pty
        import tty
        self.master, self.slave = pty.openpty()
        tty.setraw(self.slave)   # no echo of what the FCU writes before the bridge opens it
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self.slave)
        self.mav = mavlink.MAVLink(self, srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self.received = []

    def write(self, data: bytes) -> None:   # for mavlink.MAVLink's sends
        os.write(self.master, data)

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_PX4,
                                mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, px4.custom_mode(1), 3)

    def read(self) -> None:
        try:
            data = os.read(self.master, 4096)
        except BlockingIOError:
            return
        self.received.extend(self.mav.parse_buffer(data) or [])

    def close(self) -> None:
        if self.master is not None:
            os.close(self.master)
            os.close(self.slave)
            self.master = self.slave = None


def test_the_bridge_speaks_mavlink_over_a_serial_line(rig_factory):
    """The robots' default link: a serial device (here a pty) at 921600 baud, through pyserial."""
    fcu = SerialFcu()
    try:
        rig = rig_factory(fcu_url="%s:921600" % fcu.path)
        rig.command((0.05, 0.0, 0.0))

        def forward_setpoint():
            fcu.heartbeat()
            fcu.read()
            return next((m for m in fcu.received if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
                         and near([m.vx], [0.05])), None)

        sp = await_true(forward_setpoint, 20.0, "a forward setpoint over the serial line",
                        log=rig.tmp / "bridge.log")
        assert (sp.coordinate_frame, sp.type_mask) == (BODY_NED, MASK)
        assert any(m.get_type() == "HEARTBEAT" and m.autopilot == mavlink.MAV_AUTOPILOT_INVALID
                   for m in fcu.received)
        # the device vanishes under the bridge (a USB-serial unplugged): an ERROR on diagnostics,
        # and the bridge still exits on SIGINT by itself
        gone = time.monotonic()
        fcu.close()
        await_true(lambda: next((d for d in rig.diagnostics if d[0] > gone and d[1] == 2), None),
                   20.0, "an ERROR on diagnostics once the serial device is gone")
        os.killpg(rig.bridge.pid, signal.SIGINT)
        rig.bridge.wait(15.0)
        rig.close()
    finally:
        if fcu.master is not None:
            fcu.close()


def test_a_missing_serial_device_is_an_error_and_retried(rig_factory):
    rig = rig_factory(fcu_url="/dev/ttyCAVES_none:921600")
    error = await_true(lambda: next((d for d in rig.diagnostics if d[1] == 2), None), 20.0,
                       "an ERROR on diagnostics")
    assert "cannot open the FCU link" in error[2] and "ttyCAVES_none" in error[2]
    assert rig.bridge.poll() is None   # still running, retrying


class Rogue:
    """Another sender on the bridge's UDP port, with its own socket: MAVLink as any system."""

    def __init__(self, rig, system: int, component: int) -> None:
        import socket
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = rig.port
        self.received = bytearray()
        rogue = self

        class Out:
            def write(self, data):
                rogue.sock.sendto(data, ("127.0.0.1", rogue.port))

        self.mav = mavlink.MAVLink(Out(), srcSystem=system, srcComponent=component)

    def drain(self) -> None:
        try:
            while True:
                self.received += self.sock.recv(65536)
        except (BlockingIOError, ConnectionRefusedError):
            pass

    def armed_offboard_rolled_over(self) -> None:
        self.mav.heartbeat_send(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_PX4,
                                mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                                | mavlink.MAV_MODE_FLAG_SAFETY_ARMED, px4.custom_mode(6), 4)
        self.mav.attitude_send(0, 1.0, 0.5, 2.0, 0.0, 0.0, 0.0)
        self.mav.scaled_pressure2_send(0, 2000.0, 0.0, 2000)

    def close(self) -> None:
        self.sock.close()


def test_mavlink_from_another_system_is_never_used_nor_answered(rig):
    """A second vehicle (system 2, armed, rolled over) on the bridge's UDP port once the link
    is up: the link is pinned to the FCU's address, so its heartbeat, attitude and pressure are
    not even parsed (the kernel drops them), and no datagram is sent to it."""
    rig.await_link()
    rig.command((0.05, 0.0, 0.0))
    rogue = Rogue(rig, 2, 1)
    deadline = time.monotonic() + 3.0
    try:
        while time.monotonic() < deadline:
            rogue.armed_offboard_rolled_over()
            rogue.drain()
            time.sleep(0.05)
    finally:
        rogue.close()
    diag = rig.diagnostic()
    assert diag[3]["fcu_address"].startswith("127.0.0.1:")
    assert diag[3]["foreign_messages"] == "0"       # never reached the parser
    assert diag[3]["armed"] == "False" and diag[3]["fcu"] == "1/1"
    assert diag[3]["mode"] != "OFFBOARD"            # the rogue claimed OFFBOARD (custom mode 6)
    imu = rig.latest.get("imu")
    assert imu is not None and abs(imu.orientation.x) < 0.1   # not the rogue's 1 rad roll
    assert len(rogue.received) == 0, "the bridge sent %d bytes to the other system" \
        % len(rogue.received)
    setpoints = rig.record.events("setpoint")
    assert setpoints and all(near(e["v"][:1], [0.05]) or e["v"] == [0.0, 0.0, 0.0]
                             for e in setpoints[-20:])


def test_a_flood_claiming_the_fcus_ids_changes_nothing(rig):
    """20,000 datagrams a second with the FCU's own ids (1/1) from another address, for 3 s,
    once the link is up: setpoints keep going to the real FCU and none to the flooder, the link
    is never lost, and the IMU is republished at no more than twice the rate asked of PX4."""
    import rospy
    from sensor_msgs.msg import Imu
    rig.await_link()
    rig.command((0.05, 0.0, 0.0))
    losses = rig.diagnostic()[3]["heartbeat_losses"]
    flooder = Rogue(rig, 1, 1)
    imus = []
    rig.subs.append(rospy.Subscriber("/bluerov/imu/data", Imu,
                                     lambda _m: imus.append(time.monotonic())))
    start = time.monotonic()
    before = len(rig.record.events("setpoint"))
    sent = 0
    try:
        while time.monotonic() - start < 3.0:
            for _ in range(200):
                flooder.armed_offboard_rolled_over()
            sent += 600
            flooder.drain()
            time.sleep(max(0.0, start + sent / 20000.0 - time.monotonic()))
    finally:
        flooder.close()
    end = time.monotonic()
    during = len(rig.record.events("setpoint")) - before
    assert during >= 20, "only %d setpoints reached the FCU during the 3 s flood" % during
    assert len(flooder.received) == 0, "the bridge answered the flooder (%d bytes)" \
        % len(flooder.received)
    diag = rig.diagnostic()
    assert diag[3]["link"] == "up" and diag[3]["heartbeat_losses"] == losses
    window = [t for t in imus if start + 0.5 < t < end]
    assert len(window) <= 2 * 50.0 * (end - start - 0.5) + 5, "%d IMU messages in %.1f s" \
        % (len(window), end - start - 0.5)
    imu = rig.latest.get("imu")
    assert imu is not None and abs(imu.orientation.x) < 0.1   # not the flooder's 1 rad roll


KEY = "a5" * 32   # a test key: 32 bytes


def signed_bridge_config(tmp_path):
    config = tmp_path / "bridge.yaml"
    config.write_text((ROOT / "config" / "bridge.yaml").read_text().replace(
        'signing_key: ""', 'signing_key: "%s"' % KEY))
    return str(config)


def test_mavlink_2_signing_links_signed_peers_and_refuses_the_unsigned(rig_factory, tmp_path):
    """With signing_key set, a fake PX4 with the same key links up and gets setpoints; one
    without it is refused: no link, its messages counted as unsigned."""
    signed = rig_factory(fake_args=["--signing-key", KEY],
                         bridge_config=signed_bridge_config(tmp_path))
    signed.await_link()
    signed.command((0.05, 0.0, 0.0))
    signed.await_setpoint(lambda e: near(e["v"][:1], [0.05]), "a signed setpoint arriving")
    assert signed.diagnostic()[3]["signing"] == "on"
    signed.close()
    unsigned = rig_factory(bridge_config=signed_bridge_config(tmp_path))
    diag = await_true(lambda: unsigned.diagnostic() if unsigned.diagnostic()
                      and int(unsigned.diagnostic()[3]["unsigned_rejected"]) > 5 else None,
                      15.0, "unsigned messages refused")
    assert diag[3]["link"] != "up" and diag[1] == 2       # an error: no FCU heartbeat


def test_a_forged_signed_packet_does_not_cut_the_link(rig_factory, tmp_path):
    """Signing on: packets with the FCU's ids and a timestamp near 2^48, signed with a wrong
    key, from before the FCU appears until its link is up: they are refused before their
    timestamp is trusted, so the genuine FCU links up (with pymavlink 2.4.50 alone the forged
    timestamp was stored first, and every genuine packet after it refused as old)."""
    import threading
    rig = rig_factory(fake_args=["--signing-key", KEY],
                      bridge_config=signed_bridge_config(tmp_path), fake=False)
    forger = Rogue(rig, 1, 1)
    forger.mav.signing.secret_key = bytes.fromhex("5a" * 32)   # not the key
    forger.mav.signing.sign_outgoing = True
    forger.mav.signing.link_id = 0
    done = threading.Event()

    def forge() -> None:
        while not done.is_set():
            forger.mav.signing.timestamp = 2 ** 48 - 2
            forger.armed_offboard_rolled_over()
            done.wait(0.2)

    thread = threading.Thread(target=forge, daemon=True)
    thread.start()
    try:
        await_true(lambda: rig.diagnostic() and int(rig.diagnostic()[3]["unsigned_rejected"]) >= 3,
                   20.0, "the forged packets refused")
        rig.start_fake()
        rig.await_link(10.0)
        rig.command((0.05, 0.0, 0.0))
        rig.await_setpoint(lambda e: near(e["v"][:1], [0.05]), "a signed setpoint arriving")
    finally:
        done.set()
        thread.join()
        forger.close()
    assert rig.diagnostic()[3]["heartbeat_losses"] == "0"


def refusals_counted(rig):
    """The diagnostics once the link is up and more than ten of each impossible message were
    refused; None before (also before the bridge's first diagnostics)."""
    link = rig.link()
    counted = int(link.get("pressure_rejected", 0)) > 10 and \
        int(link.get("attitude_rejected", 0)) > 10
    return rig.diagnostic() if link.get("link") == "up" and counted else None


def test_impossible_telemetry_from_the_fcu_is_refused_where_it_enters(rig_factory):
    """An FCU (here scripted) sending SCALED_PRESSURE2 of 1e30 hPa and an ATTITUDE of 1e30 rad:
    no depth of -1e28 m nor such an attitude is published; both are counted."""
    rig = rig_factory(fake=False)
    fcu = Rogue(rig, 1, 1)
    try:
        # sent until the bridge's diagnostics count the refusals, the link up all along
        deadline = time.monotonic() + 30.0
        diag = None
        while diag is None:
            assert time.monotonic() < deadline, "the refusals counted: %s" % (rig.diagnostic(),)
            fcu.mav.heartbeat_send(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_PX4, 0,
                                   px4.custom_mode(1), 4)
            fcu.mav.scaled_pressure2_send(0, 1e30, 0.0, 2000)
            fcu.mav.attitude_send(0, 1e30, 0.0, 0.0, 0.0, 0.0, 0.0)
            time.sleep(0.05)
            diag = refusals_counted(rig)
    finally:
        fcu.close()
    assert diag[3]["surface_pressure_hpa"] == "calibrating"
    assert "depth" not in rig.latest and "imu" not in rig.latest
