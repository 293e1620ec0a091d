"""A fake PX4 vehicle on pymavlink, for tests and the MAVLink simulation: the bridge's other end.

It speaks what CAVES uses of PX4 over a real MAVLink link: HEARTBEAT (mode, armed) at 1 Hz,
ATTITUDE, SCALED_PRESSURE (the hull's barometer) and SCALED_PRESSURE2 (the Bar30 in the water)
from the vehicle behind it; COMMAND_LONG arm/disarm and DO_SET_MODE with COMMAND_ACK; velocity
setpoints in MAV_FRAME_BODY_NED; SET_MESSAGE_INTERVAL for its telemetry (slow until asked, as
PX4's defaults on a link may be). It enforces PX4's offboard rules: OFFBOARD is refused unless
setpoints have streamed for over offboard_stream_s, and left for HOLD when they stop for
offboard_loss_s. Only while armed in OFFBOARD does it pass the setpoint on as a command.

`fake_px4 --url udpout:127.0.0.1:14540` runs one with an ideal velocity-tracking vehicle behind
it; the physics node embeds one per robot with the stub physics behind them (caves_sim).
"""
import argparse
import json
import math
import signal
import time
from dataclasses import dataclass
from typing import IO, Callable, Optional, Tuple

from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import ned, px4
from caves_bridge.depth import DepthFromPressure
from caves_common.angles import wrap_angle

Twist6 = Tuple[float, float, float, float, float, float]
STILL: Twist6 = (0.0,) * 6
VEHICLE_TYPES = {"auv": mavlink.MAV_TYPE_SUBMARINE, "asv": mavlink.MAV_TYPE_SURFACE_BOAT}
HOLD = px4.custom_mode(px4.MAIN_MODE_AUTO, px4.SUB_MODE_AUTO_LOITER)
STREAMS = {mavlink.MAVLINK_MSG_ID_ATTITUDE: "attitude",
           mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE: "pressure",
           mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2: "pressure"}   # SET_MESSAGE_INTERVAL targets


@dataclass
class Telemetry:
    """The vehicle's state as REP 103 sees it: attitude of FLU in ENU, body rates, world z."""
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    p: float = 0.0
    q: float = 0.0
    r: float = 0.0
    z: float = 0.0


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


class FakePx4:
    def __init__(self, url: str, vehicle: str = "auv", system_id: int = 1,
                 surface_hpa: float = 1013.25, water_density: float = 997.0,
                 offboard_stream_s: float = 1.0, offboard_loss_s: float = 0.5,
                 attitude_rate_hz: float = 10.0, pressure_rate_hz: float = 1.0,
                 record: Optional[IO[str]] = None, clock: Callable[[], float] = time.monotonic,
                 signing_key: Optional[bytes] = None) -> None:
        self.conn = px4.connect(url, 0, system_id, mavlink.MAV_COMP_ID_AUTOPILOT1, signing_key)
        self.vehicle_type = VEHICLE_TYPES[vehicle]
        self.water = DepthFromPressure(water_density, surface_hpa)
        self.rules = OffboardRules(offboard_stream_s, offboard_loss_s)
        self.clock, self.record = clock, record
        self.start = clock()
        self.mode, self.armed = px4.custom_mode(px4.MAIN_MODE_MANUAL), False
        self.setpoint: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)   # FRD, last valid
        self.ignored_setpoints = 0     # wrong frame or type mask: PX4 would do something else
        self.periods = {"heartbeat": 1.0, "attitude": 1.0 / attitude_rate_hz,
                        "pressure": 1.0 / pressure_rate_hz, "truth": 0.1}
        self.due = {k: self.start for k in self.periods}

    @property
    def in_offboard(self) -> bool:
        return px4.main_mode(self.mode) == px4.MAIN_MODE_OFFBOARD

    def _log(self, event: str, **fields) -> None:
        if self.record is not None:
            self.record.write(json.dumps(dict(t=round(self.clock() - self.start, 4), event=event,
                                              **fields)) + "\n")
            self.record.flush()

    def _set_mode(self, mode: int, why: str) -> None:
        if mode != self.mode:
            self.mode = mode
            self._log("mode", mode=px4.mode_name(mode), why=why)

    def command(self) -> Twist6:
        """The body twist (FLU) the vehicle is to follow: the setpoint while armed in OFFBOARD."""
        if not (self.armed and self.in_offboard):
            return STILL
        vx, vy, vz = ned.flu_frd(*self.setpoint[:3])
        _, _, yaw_rate = ned.body_rates_flu_frd(0.0, 0.0, self.setpoint[3])
        return (vx, vy, vz, 0.0, 0.0, yaw_rate)

    def poll(self, state: Telemetry) -> None:
        """Handle what arrived, apply the offboard loss rule, send the telemetry that is due."""
        while True:
            msg = self.conn.recv_match(blocking=False)
            if msg is None:
                break
            self._handle(msg)
        now = self.clock()
        if self.in_offboard and self.rules.lost(now):
            self._set_mode(HOLD, "setpoints stopped for over %.1f s" % self.rules.loss_s)
        boot_ms = int((now - self.start) * 1000.0) & 0xFFFFFFFF
        mav = self.conn.mav
        if now >= self.due["heartbeat"]:
            base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
                mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
            system_status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
            mav.heartbeat_send(self.vehicle_type, mavlink.MAV_AUTOPILOT_PX4, base, self.mode,
                               system_status)
        if now >= self.due["attitude"]:
            roll, pitch, yaw = ned.attitude_enu_ned(state.roll, state.pitch, state.yaw)
            p, q, r = ned.body_rates_flu_frd(state.p, state.q, state.r)
            mav.attitude_send(boot_ms, roll, pitch, yaw, p, q, r)
        if now >= self.due["pressure"]:
            water = self.water.pressure(min(state.z, 0.0))
            mav.scaled_pressure_send(boot_ms, self.water.surface_hpa, 0.0, 2500)   # dry hull
            mav.scaled_pressure2_send(boot_ms, water, 0.0, 1500)                    # Bar30
        if now >= self.due["truth"]:
            self._log("truth", z=state.z, yaw=state.yaw)
        for k, period in self.periods.items():
            if now >= self.due[k]:
                self.due[k] = max(self.due[k] + period, now)

    def _handle(self, msg) -> None:
        kind, now = msg.get_type(), self.clock()
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._log("setpoint", frame=msg.coordinate_frame, type_mask=msg.type_mask,
                      v=[msg.vx, msg.vy, msg.vz], yaw_rate=msg.yaw_rate)
            values = (msg.vx, msg.vy, msg.vz, msg.yaw_rate)
            if msg.coordinate_frame != px4.SETPOINT_FRAME \
                    or msg.type_mask != px4.VELOCITY_YAW_RATE_MASK \
                    or not all(math.isfinite(v) for v in values):
                self.ignored_setpoints += 1
                return
            self.setpoint = values
            self.rules.setpoint(now)
        elif kind == "COMMAND_LONG":
            result = self._command(msg, now)
            self._log("command", command=msg.command, result=px4.RESULTS.get(result, str(result)))
            self.conn.mav.command_ack_send(msg.command, result)

    def _command(self, msg, now: float) -> int:
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = msg.param1 == 1.0
            self._log("armed", armed=self.armed)
            return mavlink.MAV_RESULT_ACCEPTED
        if msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            stream = STREAMS.get(int(msg.param1))
            if stream is None or not msg.param2 > 0:
                return mavlink.MAV_RESULT_DENIED
            self.periods[stream] = msg.param2 * 1e-6
            self._log("interval", message=int(msg.param1), period_s=self.periods[stream])
            return mavlink.MAV_RESULT_ACCEPTED
        if msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            if not int(msg.param1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return mavlink.MAV_RESULT_UNSUPPORTED
            mode = px4.custom_mode(int(msg.param2), int(msg.param3))
            if px4.main_mode(mode) == px4.MAIN_MODE_OFFBOARD and not self.rules.may_enter(now):
                self._log("refused", mode="OFFBOARD", why="no setpoint stream for over %.1f s"
                          % self.rules.stream_s)
                return mavlink.MAV_RESULT_DENIED
            self._set_mode(mode, "DO_SET_MODE")
            return mavlink.MAV_RESULT_ACCEPTED
        return mavlink.MAV_RESULT_UNSUPPORTED

    def close(self) -> None:
        self.conn.close()


class IdealVehicle:
    """Behind the standalone fake: tracks the commanded body velocity exactly (PX4's velocity loop
    taken as perfect), z <= 0 (the surface), planar for the surface robot."""

    def __init__(self, vehicle: str, z: float = 0.0) -> None:
        self.planar = vehicle == "asv"
        self.x = self.y = self.yaw = 0.0
        self.z = 0.0 if self.planar else min(z, 0.0)
        self.twist: Twist6 = STILL

    def step(self, dt: float, twist: Twist6) -> None:
        self.twist = twist
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        self.x += (c * twist[0] - s * twist[1]) * dt
        self.y += (s * twist[0] + c * twist[1]) * dt
        if not self.planar:
            self.z = min(self.z + twist[2] * dt, 0.0)
        self.yaw = wrap_angle(self.yaw + twist[5] * dt)

    def telemetry(self) -> Telemetry:
        return Telemetry(yaw=self.yaw, r=self.twist[5], z=self.z)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", required=True, help="pymavlink URL, e.g. udpout:127.0.0.1:14540")
    parser.add_argument("--vehicle", choices=sorted(VEHICLE_TYPES), default="auv")
    parser.add_argument("--system-id", type=int, default=1)
    parser.add_argument("--start-depth", type=float, default=0.0, help="world z at start (<= 0)")
    parser.add_argument("--surface-hpa", type=float, default=1013.25)
    parser.add_argument("--record", help="write what arrives and the vehicle's truth as JSON lines")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="loop rate")
    parser.add_argument("--signing-key", default="", help="MAVLink 2 signing key, 64 hex digits")
    args = parser.parse_args(argv)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    record = open(args.record, "a", encoding="utf-8") if args.record else None
    try:
        fake = FakePx4(args.url, args.vehicle, args.system_id, args.surface_hpa, record=record,
                       signing_key=bytes.fromhex(args.signing_key) if args.signing_key else None)
        vehicle = IdealVehicle(args.vehicle, args.start_depth)
        period, last = 1.0 / args.rate_hz, time.monotonic()
        while not stop:
            now = time.monotonic()
            vehicle.step(now - last, fake.command())
            last = now
            fake.poll(vehicle.telemetry())
            time.sleep(max(0.0, period - (time.monotonic() - now)))
        fake.close()
    finally:
        if record is not None:
            record.close()
    return 0
