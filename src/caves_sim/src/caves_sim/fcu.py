"""The simulated robots' flight controllers over MAVLink: one fake autopilot (caves_bridge.fakes)
per robot, of the profile its bridge flies, with the stub physics behind it. A simulated run goes
controller -> cmd_vel -> bridge -> MAVLink -> fake autopilot (its own low-level loops) -> physics,
and back through ATTITUDE and SCALED_PRESSURE2, as on the robots. Runs in real time (the bridges
keep wall-clock time)."""
from typing import Dict, Mapping

from caves_bridge.fake_fcu import Command
from caves_bridge.fakes import FAKES
from caves_common.config import ROBOTS
from caves_sim.world import World, state_of


class SimulatedFcus:
    def __init__(self, urls: Mapping[str, str], autopilots: Mapping[str, str]) -> None:
        self.autopilots = dict(autopilots)
        self.fakes = {r: FAKES[autopilots[r]](urls[r], r, system_id=1)
                      for r in ROBOTS}
        self.inactive_frames = {r: 0 for r in ROBOTS}

    def poll(self, world: World) -> None:
        """Take in what the bridges sent and report each vehicle's state (true values: the FCU's
        own sensors are not what this simulation studies)."""
        for r, fake in self.fakes.items():
            fake.poll(state_of(world.vehicle(r)))

    def engaged(self) -> bool:
        """Both armed in their external-control mode: the operator's (or engage node's) part."""
        return all(f.engaged for f in self.fakes.values())

    def commands(self) -> Dict[str, Command]:
        """What each vehicle's thrusters get; neutral (and counted) while not engaged."""
        for r, fake in self.fakes.items():
            self.inactive_frames[r] += not fake.engaged
        return {r: fake.command() for r, fake in self.fakes.items()}

    def close(self) -> None:
        for fake in self.fakes.values():
            fake.close()
