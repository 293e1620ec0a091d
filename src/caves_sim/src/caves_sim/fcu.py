"""The simulated robots' flight controllers over MAVLink: one fake PX4 (caves_bridge.fake_px4) per
robot with the stub physics behind it, so that a simulated run goes controller -> cmd_vel -> bridge
-> MAVLink -> fake PX4 -> physics, and back through ATTITUDE and SCALED_PRESSURE2, as on the robots.
Runs in real time (the bridges keep wall-clock time)."""
from typing import Dict, Mapping, Sequence

from caves_bridge.fake_px4 import FakePx4, Telemetry
from caves_common.config import ROBOTS
from caves_sim.world import World

SURFACE_HPA = 1013.25   # the bridges are told this surface pressure (U starts under water)


class SimulatedFcus:
    def __init__(self, urls: Mapping[str, str]) -> None:
        self.fakes = {r: FakePx4(urls[r], r, system_id=1, surface_hpa=SURFACE_HPA) for r in ROBOTS}
        self.inactive_frames = {r: 0 for r in ROBOTS}

    def poll(self, world: World) -> None:
        """Take in what the bridges sent and report each vehicle's state (true values: the FCU's
        own sensors are not what this simulation studies)."""
        for r, fake in self.fakes.items():
            v = world.vehicle(r)
            fake.poll(Telemetry(roll=v.eta[3], pitch=v.eta[4], yaw=v.eta[5], p=v.nu[3], q=v.nu[4],
                                r=v.nu[5], z=v.eta[2]))

    def engaged(self) -> bool:
        """Both armed in OFFBOARD: the operator's (or the engage node's) part is done."""
        return all(f.armed and f.in_offboard for f in self.fakes.values())

    def commands(self) -> Dict[str, Sequence[float]]:
        """Each vehicle's body twist from its setpoints; zero (and counted) while not engaged."""
        for r, fake in self.fakes.items():
            self.inactive_frames[r] += not (fake.armed and fake.in_offboard)
        return {r: fake.command() for r, fake in self.fakes.items()}

    def close(self) -> None:
        for fake in self.fakes.values():
            fake.close()
