"""FcuBridge: the MAVLink side of one robot's bridge to its autopilot, without ROS.

The shell (caves_bridge.ros.bridge_node) calls spin_once() in a loop and feeds cmd_vel to the gate;
this class streams the profile's control messages (caves_bridge.profiles) and heartbeats, decodes
telemetry into REP 103 callbacks, watches the link and reconnects, and runs the arm, disarm and
external-control mode commands (blocking, from service threads).
"""
import threading
import time
from typing import Callable, Dict, Optional, Tuple

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ned, px4
from caves_bridge.bridge_config import BridgeConfig
from caves_bridge.command_gate import CommandGate
from caves_bridge.depth import DepthFromPressure
from caves_bridge.link_monitor import LOST, UP, LinkMonitor
from caves_bridge.profiles import PROFILES
from caves_bridge.udp_pin import UdpPin, pin_of
from caves_common.limits import MAX_ANGLE_RAD, MAX_BODY_RATE_RAD_S, within

AttitudeCallback = Callable[[Tuple[float, float, float], Tuple[float, float, float]], None]
Log = Callable[[str, str], None]   # (level: info | warn | error, message)


class FcuBridge:
    def __init__(self, config: BridgeConfig, gate: CommandGate, log: Log,
                 on_attitude: AttitudeCallback, on_depth: Callable[[float], None],
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.config, self.gate, self.log, self.clock = config, gate, log, clock
        self.on_attitude, self.on_depth = on_attitude, on_depth
        self.depth = DepthFromPressure(config.water_density_kg_m3, config.surface_pressure_hpa,
                                       config.surface_samples)
        self.link = LinkMonitor(config.fcu_timeout_s)
        self.conn = None
        self.open_error = ""
        self.reconnects = 0
        self.setpoints_sent = 0
        self.stream_start: Optional[float] = None    # first setpoint since the link came up
        self.target = (config.fcu_system_id, config.fcu_component_id)   # the only FCU we obey
        self.foreign_messages = 0                      # MAVLink from any other system, ignored
        self.unsigned_rejected = 0                     # with signing: refused messages
        self.fcu_mode, self.armed = "", False
        profile = PROFILES[config.autopilot]
        self.profile = profile(config.firmware, config.thrust_per_velocity,
                               config.offboard_stream_s if profile.streams_first else 0.0)
        self.wrong_autopilot: Optional[int] = None     # the FCU's HEARTBEAT is another firmware
        self.yaw_ned = float("nan")                    # the FCU's heading, for px4_uuv
        self.texts: list = []                          # (time, STATUSTEXT) from the FCU, recent
        self.start = clock()
        self._next_setpoint = self._next_heartbeat = self._next_open = self.start
        self._send_lock = threading.Lock()
        self._changed = threading.Condition()          # heartbeats and acks, for the services
        self._acks: Dict[int, int] = {}
        self._foreign_senders: set = set()
        self.pin: Optional[UdpPin] = None              # udpin: the link pinned to the FCU
        self.attitude_rejected = 0                     # impossible ATTITUDE values, refused
        # Telemetry is republished at most at twice the rate asked of the FCU: a flood from the
        # FCU's address cannot make the bridge flood ROS (bounded work per message).
        self._min_interval = {"ATTITUDE": 0.5 / config.attitude_rate_hz,
                              config.pressure_message: 0.5 / config.pressure_rate_hz}
        self._last_published: Dict[str, float] = {}

    # -- connection --------------------------------------------------------------------------
    def _drop(self) -> None:
        """Close the link (to reopen it): a reconnect."""
        if self.conn is not None:
            try:
                self.conn.close()
            except OSError:   # the device is already gone
                pass
            self.conn = None
            self.reconnects += 1

    def _open(self, now: float) -> None:
        self._next_open = now + self.config.reconnect_period_s
        self._drop()
        try:
            self.conn = px4.connect(self.config.fcu_url, self.config.baud, self.config.system_id,
                                    self.config.component_id, self.config.signing_key)
            self.pin = pin_of(self.conn)
            self.open_error = ""
        except (OSError, ValueError) as error:   # serial.SerialException is an OSError
            if str(error) != self.open_error:
                self.log("error", "cannot open the FCU link %s: %s (retrying every %.1f s)"
                         % (self.config.fcu_url, error, self.config.reconnect_period_s))
            self.open_error = str(error)

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None

    # -- the loop ----------------------------------------------------------------------------
    def spin_once(self, timeout_s: float = 0.01) -> None:
        now = self.clock()
        closed = self.conn is None or self.open_error or self.link.state == LOST
        if closed and now >= self._next_open:
            self._open(now)
        if self.conn is None:
            time.sleep(timeout_s)
            return
        # wait for input at most until the next setpoint is due: the stream keeps its period
        wait = max(0.0, min(timeout_s, self._next_setpoint - now))
        try:
            msg = self.conn.recv_match(blocking=True, timeout=wait)
        except OSError as error:
            # The device went away (a USB-serial unplugged): a dead port fails every read at
            # once, so keeping it spun the loop flat out, logging each time. Drop it, say so
            # once, and reopen on the next period.
            if str(error) != self.open_error:
                self.log("error", "FCU link read failed: %s (reopening every %.1f s)"
                         % (error, self.config.reconnect_period_s))
            self.open_error = str(error)
            self._drop()
            return
        now = self.clock()
        if msg is not None and msg.get_type() == "BAD_DATA":
            if "signature" in str(getattr(msg, "reason", "")):
                self.unsigned_rejected += 1     # unsigned or badly signed, with signing on
        elif msg is not None:
            from_fcu = (msg.get_srcSystem(), msg.get_srcComponent()) == self.target
            if from_fcu:
                self._handle(msg, now)
            else:
                self._foreign(msg)
        if self.link.update(now) == "lost":
            self.stream_start = None
            self.log("error", "FCU heartbeat lost for over %.1f s on %s: no setpoints until it "
                     "returns, reconnecting" % (self.config.fcu_timeout_s, self.config.fcu_url))
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + 1.0 / self.config.heartbeat_rate_hz
            # as the profile's GCS (whose heartbeat keeps ArduPilot's GCS failsafe quiet) or as
            # an onboard computer
            kind = mavlink.MAV_TYPE_GCS if self.profile.as_gcs else \
                mavlink.MAV_TYPE_ONBOARD_CONTROLLER
            self._send(lambda mav: mav.heartbeat_send(
                kind, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE))
        if now >= self._next_setpoint:
            self._next_setpoint = max(self._next_setpoint + 1.0 / self.config.setpoint_rate_hz, now)
            if self.link.state == UP and self.wrong_autopilot is None:
                self._send_setpoint(now)

    def _send(self, write: Callable) -> None:
        if self.conn is None:
            return
        with self._send_lock:
            try:
                write(self.conn.mav)
            except OSError as error:
                self.open_error = str(error)

    def _send_setpoint(self, now: float) -> None:
        """cmd_vel (FLU, REP 103, gated) -> the profile's control message."""
        setpoint = self.gate.setpoint(now)
        boot_ms = int((now - self.start) * 1000.0) & 0xFFFFFFFF
        self._send(lambda mav: self.profile.send(mav, self.target, setpoint, self.yaw_ned, now,
                                                 boot_ms))
        self.setpoints_sent += 1
        if self.stream_start is None:
            self.stream_start = now
        self.setpoints_sent += 1
        if self.stream_start is None:
            self.stream_start = now

    def _foreign(self, msg) -> None:
        """A message from another system or component on the link: never used, counted, and
        reported once per sender (a second vehicle, a GCS, or someone spoofing)."""
        self.foreign_messages += 1
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if sender not in self._foreign_senders:
            self._foreign_senders.add(sender)
            self.log("warn", "ignoring MAVLink from system %d component %d (%s): only the FCU "
                     "%d/%d is obeyed" % (sender[0], sender[1], msg.get_type(), self.target[0],
                                          self.target[1]))

    def _handle(self, msg, now: float) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:   # a GCS or another computer
                return
            if msg.autopilot != self.profile.autopilot:
                if self.wrong_autopilot != msg.autopilot:
                    self.log("error", "the FCU is %s, not what autopilot:=%s flies (%s): no "
                             "control messages sent; choose the profile of its firmware"
                             % (autopilot_name(msg.autopilot), self.profile.name,
                                autopilot_name(self.profile.autopilot)))
                self.wrong_autopilot = msg.autopilot
            else:
                self.wrong_autopilot = None
            with self._changed:
                self.fcu_mode = self.profile.mode_name(msg.custom_mode)
                self.armed = px4.is_armed(msg.base_mode)
                was_up = self.link.state == UP
                if self.pin is not None and self.pin.source is not None:
                    # the first FCU heartbeat (verified, with signing) pins a udpin link to
                    # its sender: nobody else is heard or answered until a reconnect
                    self.pin.pin(self.pin.source)
                if self.link.beat(now) == "recovered":
                    self.log("info", "FCU heartbeat back on %s after %d reconnect(s)"
                             % (self.config.fcu_url, self.reconnects))
                self._changed.notify_all()
            if not was_up:
                self._request_streams()
        elif kind == "ATTITUDE" and self._due(kind, now):
            angles, rates = (msg.roll, msg.pitch, msg.yaw), \
                (msg.rollspeed, msg.pitchspeed, msg.yawspeed)
            if not (all(within(a, -MAX_ANGLE_RAD, MAX_ANGLE_RAD) for a in angles)
                    and all(within(r, -MAX_BODY_RATE_RAD_S, MAX_BODY_RATE_RAD_S) for r in rates)):
                self.attitude_rejected += 1
                return
            self._last_published[kind] = now
            self.yaw_ned = msg.yaw
            self.on_attitude(ned.attitude_enu_ned(*angles), ned.body_rates_flu_frd(*rates))
        elif kind == self.config.pressure_message and self._due(kind, now):
            z = self.depth.depth(msg.press_abs)
            if z is not None:
                self._last_published[kind] = now
                self.on_depth(z)
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
            with self._changed:
                self.texts = [(t, x) for t, x in self.texts if now - t < 10.0][-4:] + \
                    [(now, text.rstrip("\x00"))]
            self.log("warn" if msg.severity <= mavlink.MAV_SEVERITY_WARNING else "info",
                     "FCU says: %s" % text.rstrip("\x00"))
        elif kind == "COMMAND_ACK":
            if msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL and \
                    msg.result != mavlink.MAV_RESULT_ACCEPTED:
                self.log("warn", "the FCU refused a telemetry rate (%s): attitude or depth "
                         "may be slow"
                         % _result(msg.result))
            with self._changed:
                self._acks[msg.command] = msg.result
                self._changed.notify_all()

    def _due(self, kind: str, now: float) -> bool:
        """Whether telemetry of this kind may be republished now (at most twice its rate)."""
        last = self._last_published.get(kind)
        return last is None or not 0.0 <= now - last < self._min_interval[kind]

    def _request_streams(self) -> None:
        """ATTITUDE and the pressure message at the configured rates (PX4's defaults per link
        differ): asked each time the link comes up, the answers arrive as COMMAND_ACKs."""
        pressure = getattr(mavlink, "MAVLINK_MSG_ID_" + self.config.pressure_message)
        for message, rate in ((mavlink.MAVLINK_MSG_ID_ATTITUDE, self.config.attitude_rate_hz),
                              (pressure, self.config.pressure_rate_hz)):
            self._send(lambda mav, m=message, r=rate: mav.command_long_send(
                self.target[0], self.target[1], mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                m, 1e6 / r, 0, 0, 0, 0, 0))

    # -- services (blocking; called from other threads) --------------------------------------
    def _command(self, command: int, *params: float) -> Tuple[Optional[int], str]:
        """COMMAND_LONG: its COMMAND_ACK result (None on no answer within command_timeout_s)
        and what the FCU said about it in STATUSTEXT meanwhile ("" if nothing)."""
        values = list(params) + [0.0] * (7 - len(params))
        with self._changed:
            self._acks.pop(command, None)
            asked = self.clock()
        self._send(lambda mav: mav.command_long_send(self.target[0], self.target[1], command, 0,
                                                     *values))
        with self._changed:
            answered = self._changed.wait_for(lambda: command in self._acks,
                                              self.config.command_timeout_s)
            # ArduPilot sends its reason just before the ack: allow it a moment to arrive
            if answered and self._acks[command] != mavlink.MAV_RESULT_ACCEPTED:
                self._changed.wait_for(lambda: any(t >= asked for t, _ in self.texts), 0.2)
            said = "; ".join(x for t, x in self.texts if t >= asked)
            return (self._acks[command] if answered else None), said

    def _await(self, condition: Callable[[], bool]) -> bool:
        with self._changed:
            return self._changed.wait_for(condition, self.config.command_timeout_s)

    def _refused(self, what: str, result: Optional[int], said: str) -> str:
        return "%s (%s) refused %s: %s%s" % (
            autopilot_name(self.profile.autopilot), self.profile.name, what, _result(result),
            " (it says: %s)" % said if said else "")

    def _ready(self, what: str) -> Optional[str]:
        if self.link.state != UP:
            return "cannot %s: no heartbeat from the FCU on %s" % (what, self.config.fcu_url)
        if self.wrong_autopilot is not None:
            return "cannot %s: the FCU is %s but autopilot:=%s" % (
                what, autopilot_name(self.wrong_autopilot), self.profile.name)
        return None

    def set_armed(self, arm: bool) -> Tuple[bool, str]:
        word = "arm" if arm else "disarm"
        not_ready = self._ready(word)
        if not_ready:
            return False, not_ready
        result, said = self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0)
        if result != mavlink.MAV_RESULT_ACCEPTED:
            return False, self._refused("to " + word, result, said)
        if not self._await(lambda: self.armed == arm):
            return False, "the FCU accepted %s but its heartbeat does not show it" % word
        return True, "armed" if arm else "disarmed"

    def external_control(self) -> Tuple[bool, str]:
        """The profile's external-control mode (OFFBOARD, ALT_HOLD, MANUAL); for PX4 once the
        setpoints have streamed for over offboard_stream_s (its rule)."""
        mode = self.profile.external_mode
        not_ready = self._ready("enter " + mode)
        if not_ready:
            return False, not_ready
        # the FCU counts from the first setpoint it received: a margin of a few periods
        needed = self.profile.stream_before_mode_s + 4.0 / self.config.setpoint_rate_hz
        deadline = self.clock() + needed + self.config.command_timeout_s
        while self.stream_start is None or self.clock() - self.stream_start <= needed:
            if self.clock() > deadline:
                return False, "cannot enter %s: the setpoint stream did not start" % mode
            time.sleep(0.02)
        result, said = self._command(mavlink.MAV_CMD_DO_SET_MODE, *self.profile.mode_command())
        if result != mavlink.MAV_RESULT_ACCEPTED:
            return False, self._refused(mode, result, said)
        if not self._await(lambda: self.fcu_mode == mode):
            return False, "the FCU accepted %s but its heartbeat does not show it" % mode
        return True, mode

    # -- diagnostics -------------------------------------------------------------------------
    def status(self) -> Tuple[str, str, Dict[str, str]]:
        """(level ok | warn | error, summary, key/values) for diagnostic_msgs."""
        now = self.clock()
        age, cmd_age = self.link.age(now), self.gate.age(now)
        values = {"link": self.link.state, "fcu_url": self.config.fcu_url,
                  "heartbeat_age_s": "none" if age is None else "%.2f" % age,
                  "mode": self.fcu_mode or "unknown", "armed": str(self.armed),
                  "setpoints_sent": str(self.setpoints_sent),
                  "cmd_vel_age_s": "none" if cmd_age is None else "%.2f" % cmd_age,
                  "cmd_vel_clamped": str(self.gate.clamped),
                  "cmd_vel_malformed": str(self.gate.malformed),
                  "pressure_rejected": str(self.depth.rejected),
                  "attitude_rejected": str(self.attitude_rejected),
                  "fcu_address": ("%s:%d" % self.pin.pinned if self.pin and self.pin.pinned
                                  else "not pinned" if self.pin else "n/a"),
                  "surface_pressure_hpa": ("calibrating" if self.depth.surface_hpa is None
                                           else "%.2f" % self.depth.surface_hpa),
                  "heartbeat_losses": str(self.link.losses), "reconnects": str(self.reconnects),
                  "fcu": "%d/%d" % self.target, "autopilot": self.profile.name,
                  "foreign_messages": str(self.foreign_messages),
                  "signing": "on" if self.config.signing_key else "off",
                  "unsigned_rejected": str(self.unsigned_rejected)}
        if self.open_error:
            return "error", "cannot open the FCU link: %s" % self.open_error, values
        if self.link.state != UP:
            return "error", "no FCU heartbeat (%s)" % self.link.state, values
        if self.wrong_autopilot is not None:
            return "error", "the FCU is %s but autopilot:=%s: nothing sent" % (
                autopilot_name(self.wrong_autopilot), self.profile.name), values
        if self.fcu_mode == self.profile.external_mode and self.gate.timed_out(now):
            return "warn", "%s without cmd_vel: zero-velocity setpoints" % self.fcu_mode, values
        if not self.depth.calibrated:
            return "warn", "calibrating the surface pressure", values
        return "ok", "%s, %s" % (self.fcu_mode, "armed" if self.armed else "disarmed"), values


def autopilot_name(autopilot: int) -> str:
    return {mavlink.MAV_AUTOPILOT_PX4: "PX4",
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: "ArduPilot"}.get(autopilot,
                                                                 "autopilot %d" % autopilot)


def _result(result: Optional[int]) -> str:
    return "no COMMAND_ACK" if result is None else px4.RESULTS.get(result, str(result))
