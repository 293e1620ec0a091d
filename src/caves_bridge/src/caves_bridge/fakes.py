"""The fake autopilots by profile name, and `fake_fcu`: one of them in its own process with an
ideal vehicle behind it, for tests (`fake_fcu --autopilot ardusub --url udpout:127.0.0.1:14540`)."""
import argparse
import math
import signal
import time
from typing import Any, Dict, List, Type

from caves_bridge.depth import STANDARD_ATMOSPHERE_HPA
from caves_bridge.fake_ardurover import FakeArduRover
from caves_bridge.fake_ardusub import FakeArduSub
from caves_bridge.fake_fcu import STILL, Command, FakeFcu, MixerInput, Telemetry, Twist6
from caves_bridge.fake_px4 import FakePx4, FakePx4Uuv
from caves_common.angles import wrap_angle

FAKES: Dict[str, Type[FakeFcu]] = {"px4_velocity": FakePx4, "px4_uuv": FakePx4Uuv,
                                   "ardusub": FakeArduSub, "ardurover": FakeArduRover}
# the ideal vehicle's speed at full mixer input on each axis (m/s, rad/s): a stand-in for tests
# of signs and timing, not a vehicle model (the simulator's vehicles are caves_sim.vehicles)
FULL_INPUT_SPEED = 1.0


class IdealVehicle:
    """Behind the standalone fake: follows a commanded body twist exactly (a velocity loop taken
    as perfect), or moves at FULL_INPUT_SPEED times each mixer input; z <= 0 (the surface),
    planar for the surface robot."""

    def __init__(self, vehicle: str, z: float = 0.0) -> None:
        self.planar = vehicle == "asv"
        self.x = self.y = self.yaw = 0.0
        self.z = 0.0 if self.planar else min(z, 0.0)
        self.twist: Twist6 = STILL

    def step(self, dt: float, command: Command) -> None:
        if isinstance(command, MixerInput):
            inputs = command.inputs if command.loop is None else \
                command.loop(self.telemetry(), dt)
            twist = tuple(FULL_INPUT_SPEED * v for v in inputs)
        else:
            twist = tuple(command)
        self.twist = (twist[0], twist[1], twist[2], twist[3], twist[4], twist[5])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        self.x += (c * twist[0] - s * twist[1]) * dt
        self.y += (s * twist[0] + c * twist[1]) * dt
        if not self.planar:
            self.z = min(self.z + twist[2] * dt, 0.0)
        self.yaw = wrap_angle(self.yaw + twist[5] * dt)

    def telemetry(self) -> Telemetry:
        w = 0.0 if self.planar else self.twist[2]
        return Telemetry(yaw=self.yaw, r=self.twist[5], z=self.z, w=w, u=self.twist[0],
                         v=self.twist[1])


def _param(text: str):
    name, _, value = text.partition("=")
    if not name or not value:
        raise argparse.ArgumentTypeError("expected NAME=VALUE, got %r" % text)
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError("%s: not a number: %r" % (name, value)) from None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", required=True, help="pymavlink URL, e.g. udpout:127.0.0.1:14540")
    parser.add_argument("--autopilot", choices=sorted(FAKES), default="px4_velocity")
    parser.add_argument("--vehicle", choices=("auv", "asv"), default=None,
                        help="default: asv for ardurover, auv otherwise")
    parser.add_argument("--system-id", type=int, default=1)
    parser.add_argument("--start-depth", type=float, default=0.0, help="world z at start (<= 0)")
    parser.add_argument("--surface-hpa", type=float, default=STANDARD_ATMOSPHERE_HPA)
    parser.add_argument("--param", type=_param, action="append", default=[],
                        help="NAME=VALUE: a firmware parameter other than its default")
    parser.add_argument("--no-depth-sensor", action="store_true",
                        help="ardusub: boot without a depth sensor")
    parser.add_argument("--record", help="write what arrives and the vehicle's truth as JSON lines")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="loop rate")
    parser.add_argument("--signing-key", default="", help="MAVLink 2 signing key, 64 hex digits")
    args = parser.parse_args(argv)
    vehicle = args.vehicle or ("asv" if args.autopilot == "ardurover" else "auv")
    stop: List[bool] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    record = open(args.record, "a", encoding="utf-8") if args.record else None
    extra: Dict[str, Any] = {"depth_sensor": False} if args.no_depth_sensor else {}
    try:
        try:
            fake = FAKES[args.autopilot](
                args.url, vehicle, system_id=args.system_id, surface_hpa=args.surface_hpa,
                record=record, params=dict(args.param), **extra,
                signing_key=bytes.fromhex(args.signing_key) if args.signing_key else None)
        except (ValueError, TypeError) as error:
            parser.error(str(error))
        ideal = IdealVehicle(vehicle, args.start_depth)
        period, last = 1.0 / args.rate_hz, time.monotonic()
        while not stop:
            now = time.monotonic()
            ideal.step(now - last, fake.command())
            last = now
            fake.poll(ideal.telemetry())
            time.sleep(max(0.0, period - (time.monotonic() - now)))
        fake.close()
    finally:
        if record is not None:
            record.close()
    return 0
