"""What every fake autopilot shares (caves_bridge.fake_px4, fake_ardusub, fake_ardurover): one
MAVLink link, the vehicle's telemetry, parameters, AUTOPILOT_VERSION, arming and mode commands.

A fake is the bridge's other end in tests and in the MAVLink simulation. Each subclass embodies
one firmware as its source behaves (docs/robots.md cites the file and function of each rule):
which control messages it takes from whom and in which mode, its mode numbers and refusals, its
failsafes, and the low-level loops it closes (caves_bridge.low_level).
"""
import json
import math
import struct
import time
from typing import IO, Callable, Dict, Optional, Tuple, Union

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ardupilot, ned, px4
from caves_bridge.depth import POND_WATER_DENSITY, STANDARD_ATMOSPHERE_HPA, DepthFromPressure
from caves_common.actuation import MixerInput, VehicleState

Twist6 = Tuple[float, float, float, float, float, float]
STILL: Twist6 = (0.0,) * 6
Command = Union[Twist6, MixerInput]     # a body twist (the paper's stack) or mixer inputs
NEUTRAL = MixerInput((0.0,) * 6)
VEHICLE_TYPES = {"auv": mavlink.MAV_TYPE_SUBMARINE, "asv": mavlink.MAV_TYPE_SURFACE_BOAT}
STREAMS = {mavlink.MAVLINK_MSG_ID_ATTITUDE: "attitude",
           mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE: "pressure",
           mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2: "pressure"}   # SET_MESSAGE_INTERVAL targets


Telemetry = VehicleState    # what the fakes report of the vehicle behind them


def version_word(major: int, minor: int, patch: int) -> int:
    """AUTOPILOT_VERSION.flight_sw_version: major<<24 | minor<<16 | patch<<8 | type (official)."""
    return (major << 24) | (minor << 16) | (patch << 8) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL


def version_text(word: int) -> str:
    return "%d.%d.%d" % ((word >> 24) & 0xFF, (word >> 16) & 0xFF, (word >> 8) & 0xFF)


class FakeFcu:
    """Subclasses set AUTOPILOT, VERSION and PARAMS and implement mode_name, set_mode,
    handle_control, rules and command."""
    AUTOPILOT = mavlink.MAV_AUTOPILOT_GENERIC
    VERSION = (0, 0, 0)
    PARAMS: Dict[str, float] = {}
    INT_PARAMS: frozenset = frozenset()      # parameter names of integer type

    def __init__(self, url: str, vehicle: str = "auv", system_id: int = 1,
                 surface_hpa: float = STANDARD_ATMOSPHERE_HPA,
                 water_density: float = POND_WATER_DENSITY,
                 attitude_rate_hz: float = 10.0, pressure_rate_hz: float = 1.0,
                 record: Optional[IO[str]] = None, clock: Callable[[], float] = time.monotonic,
                 signing_key: Optional[bytes] = None,
                 params: Optional[Dict[str, float]] = None) -> None:
        self.conn = px4.connect(url, 0, system_id, mavlink.MAV_COMP_ID_AUTOPILOT1, signing_key)
        self.system_id = system_id
        self.vehicle, self.vehicle_type = vehicle, VEHICLE_TYPES[vehicle]
        self.water = DepthFromPressure(water_density, surface_hpa)
        self.clock, self.record = clock, record
        self.start = clock()
        self.params = dict(self.PARAMS)
        for name, value in (params or {}).items():
            if name not in self.params:
                raise ValueError("unknown parameter %s for %s (known: %s)"
                                 % (name, type(self).__name__, ", ".join(sorted(self.params))))
            self.params[name] = float(value)
        self.armed = False
        self.mode = 0
        self.ignored = 0          # control messages this firmware would not act on, counted
        self.periods = {"heartbeat": 1.0, "attitude": 1.0 / attitude_rate_hz,
                        "pressure": 1.0 / pressure_rate_hz, "truth": 0.1}
        self.due = {k: self.start for k in self.periods}
        self.state = Telemetry()

    # -- for subclasses -------------------------------------------------------------------------
    def mode_name(self, mode: Optional[int] = None) -> str:
        raise NotImplementedError

    def set_mode(self, mode: int, now: float) -> Tuple[int, str]:
        """(MAV_RESULT, why) for a requested custom mode."""
        raise NotImplementedError

    def handle_control(self, msg, now: float) -> bool:
        """Take a control message (setpoint, pilot input); False: not a control message."""
        raise NotImplementedError

    def rules(self, now: float, dt: float) -> None:
        """Failsafes and the low-level loops, once per poll."""
        raise NotImplementedError

    def command(self) -> Command:
        """What the vehicle's thrusters get now."""
        raise NotImplementedError

    @property
    def engaged(self) -> bool:
        """Armed in the mode the bridge's profile flies in."""
        raise NotImplementedError

    def may_arm(self, now: float) -> Tuple[bool, str]:
        return True, ""

    # -- shared ---------------------------------------------------------------------------------
    def log(self, event: str, **fields) -> None:
        if self.record is not None:
            self.record.write(json.dumps(dict(t=round(self.clock() - self.start, 4), event=event,
                                              **fields)) + "\n")
            self.record.flush()

    def text(self, severity: int, message: str) -> None:
        """STATUSTEXT, as the firmware tells the ground station why."""
        self.log("text", text=message)
        self.conn.mav.statustext_send(severity, message.encode()[:50])

    def change_mode(self, mode: int, why: str) -> None:
        if mode != self.mode:
            self.mode = mode
            self.log("mode", mode=self.mode_name(), why=why)
            self.due["heartbeat"] = self.clock()    # the new mode's heartbeat at once

    def disarm(self, why: str) -> None:
        if self.armed:
            self.armed = False
            self.log("armed", armed=False, why=why)

    def poll(self, state: Telemetry) -> None:
        """Handle what arrived, apply the firmware's rules, send the telemetry that is due."""
        while True:
            msg = self.conn.recv_match(blocking=False)
            if msg is None:
                break
            self._handle(msg)
        now = self.clock()
        dt = now - getattr(self, "_last_poll", now)
        self._last_poll = now
        self.state = state
        self.rules(now, dt)
        self._send_due(now, state)

    def _send_due(self, now: float, state: Telemetry) -> None:
        boot_ms = int((now - self.start) * 1000.0) & 0xFFFFFFFF
        mav = self.conn.mav
        if now >= self.due["heartbeat"]:
            base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
                mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
            status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
            mav.heartbeat_send(self.vehicle_type, self.AUTOPILOT, base, self.mode, status)
        if now >= self.due["attitude"]:
            roll, pitch, yaw = ned.attitude_enu_ned(state.roll, state.pitch, state.yaw)
            p, q, r = ned.body_rates_flu_frd(state.p, state.q, state.r)
            mav.attitude_send(boot_ms, roll, pitch, yaw, p, q, r)
        if now >= self.due["pressure"]:
            water = self.water.pressure(min(state.z, 0.0))
            mav.scaled_pressure_send(boot_ms, self.water.surface_hpa, 0.0, 2500)   # dry hull
            mav.scaled_pressure2_send(boot_ms, water, 0.0, 1500)                    # Bar30
        if now >= self.due["truth"]:
            self.log("truth", z=state.z, yaw=state.yaw)
        for k, period in self.periods.items():
            if now >= self.due[k]:
                self.due[k] = max(self.due[k] + period, now)

    def _handle(self, msg) -> None:
        kind, now = msg.get_type(), self.clock()
        if kind == "COMMAND_LONG":
            if msg.target_system not in (0, self.system_id):
                return
            result, why = self._command(msg, now)
            self.log("command", command=msg.command, result=px4.RESULTS.get(result, str(result)),
                     why=why)
            if why and result != mavlink.MAV_RESULT_ACCEPTED:
                self.text(mavlink.MAV_SEVERITY_WARNING, why)
            self.conn.mav.command_ack_send(msg.command, result)
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id.rstrip("\x00") if isinstance(msg.param_id, str) else \
                msg.param_id.decode().rstrip("\x00")
            if msg.param_index >= 0:
                names = sorted(self.params)
                name = names[msg.param_index] if msg.param_index < len(names) else ""
            if name in self.params:
                self.send_param(name)
        elif kind == "PARAM_SET":
            name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
            name = name.rstrip("\x00")
            if name in self.params:
                self.params[name] = self.decode_param(name, msg.param_value)
                self.log("param", name=name, value=self.params[name])
                self.send_param(name)
        elif not self.handle_control(msg, now):
            return

    def _command(self, msg, now: float) -> Tuple[int, str]:
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if msg.param1 == 1.0:
                ok, why = self.may_arm(now)
                if not ok:
                    return mavlink.MAV_RESULT_FAILED, why
                if not self.armed:
                    self.armed = True
                    self.log("armed", armed=True, why="command")
                return mavlink.MAV_RESULT_ACCEPTED, ""
            if msg.param1 == 0.0:
                self.disarm("command")
                return mavlink.MAV_RESULT_ACCEPTED, ""
            return mavlink.MAV_RESULT_UNSUPPORTED, ""
        if msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            stream = STREAMS.get(int(msg.param1))
            if stream is None or not msg.param2 > 0:
                return mavlink.MAV_RESULT_DENIED, ""
            self.periods[stream] = msg.param2 * 1e-6
            self.due[stream] = min(self.due[stream], now + self.periods[stream])
            self.log("interval", message=int(msg.param1), period_s=self.periods[stream])
            return mavlink.MAV_RESULT_ACCEPTED, ""
        if msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            if int(msg.param1) != mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
                return mavlink.MAV_RESULT_UNSUPPORTED, ""
            self.conn.mav.autopilot_version_send(
                mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2, version_word(*self.VERSION), 0, 0, 0,
                [0] * 8, [0] * 8, [0] * 8, 0, 0, 0)
            return mavlink.MAV_RESULT_ACCEPTED, ""
        if msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            return self.set_mode(int(msg.param2) if self.AUTOPILOT != mavlink.MAV_AUTOPILOT_PX4
                                 else px4.custom_mode(int(msg.param2), int(msg.param3)), now) \
                if int(msg.param1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED \
                else (mavlink.MAV_RESULT_DENIED, "only custom modes")
        return mavlink.MAV_RESULT_UNSUPPORTED, ""

    # -- parameters: PX4 sends integers bytewise in the float, ArduPilot as C-cast floats ----------
    def encode_param(self, name: str) -> Tuple[float, int]:
        value = self.params[name]
        if name not in self.INT_PARAMS:
            return value, mavlink.MAV_PARAM_TYPE_REAL32
        if self.AUTOPILOT == mavlink.MAV_AUTOPILOT_PX4:
            return struct.unpack("<f", struct.pack("<i", int(value)))[0], \
                mavlink.MAV_PARAM_TYPE_INT32
        return float(int(value)), mavlink.MAV_PARAM_TYPE_INT32

    def decode_param(self, name: str, value: float) -> float:
        if name in self.INT_PARAMS and self.AUTOPILOT == mavlink.MAV_AUTOPILOT_PX4:
            return float(struct.unpack("<i", struct.pack("<f", value))[0])
        return float(value)

    def send_param(self, name: str) -> None:
        names = sorted(self.params)
        value, kind = self.encode_param(name)
        self.conn.mav.param_value_send(name.encode(), value, kind, len(names), names.index(name))

    def close(self) -> None:
        self.conn.close()


class ArduPilotFcu(FakeFcu):
    """ArduPilot's shared rules: custom mode = the vehicle's mode number (MODES), flown from
    the GCS in EXTERNAL_MODE."""
    AUTOPILOT = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    MODES: Dict[int, str] = {}
    EXTERNAL_MODE = ""

    @property
    def engaged(self) -> bool:
        return self.armed and self.mode_name() == self.EXTERNAL_MODE

    def mode_name(self, mode: Optional[int] = None) -> str:
        return ardupilot.mode_text(self.MODES, self.mode if mode is None else mode)


def from_gcs(msg, gcs_id: float) -> bool:
    """ArduPilot's rule for pilot input: 'Only accept control from our gcs' (msg.sysid ==
    MAV_GCS_SYSID); the component is never checked."""
    return msg.get_srcSystem() == int(gcs_id)


def finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)
