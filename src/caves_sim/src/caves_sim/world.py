"""The simulated world: U and S in the paper's tank, disturbances, sensors, one camera frame at a
time. Deterministic for a seed: all noise comes from one numpy Generator, drawn in a fixed order.
"""
import math
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from caves_common.actuation import MixerInput, VehicleState
from caves_common.angles import wrap_angle
from caves_common.config import ROBOTS
from caves_common.validation import ConfigError
from caves_sim.scenario import Perturbation, Scenario, triggered
from caves_sim.sim_config import SimConfig
from caves_sim.vehicles import Vehicle

ZERO3 = (0.0, 0.0, 0.0)


@dataclass
class ActivePerturbation:
    spec: Perturbation
    start: Optional[float] = None   # sim time it fired, None until then

    def force(self, time: float) -> Tuple[float, ...]:
        if self.start is not None and time < self.start + self.spec.duration:
            return self.spec.force
        return ZERO3


def check_in_tank(scenario: Scenario, config: SimConfig) -> None:
    """Both robots start inside the tank (within its wall margin; U below the surface and above
    the floor), or a ConfigError naming the key and the bounds."""
    tank, m = config.tank, config.tank.wall_margin
    bounds = {"x": (tank.x[0] + m, tank.x[1] - m), "y": (tank.y[0] + m, tank.y[1] - m),
              "z": (-tank.depth + m, 0.0)}
    for robot, initial, axes in (("auv", scenario.auv_initial, "xyz"),
                                 ("asv", scenario.asv_initial, "xy")):
        for axis, value in zip(axes, initial):
            lo, hi = bounds[axis]
            if not lo <= value <= hi:
                raise ConfigError("%s.initial: %s = %g is outside the tank, whose %s range is "
                                  "[%g, %g] inside its %g m wall margin (sim.yaml tank)"
                                  % (robot, axis, value, axis, lo, hi, m))


def state_of(vehicle: Vehicle) -> VehicleState:
    """The true state an autopilot's loops read (its estimators taken as perfect)."""
    eta, nu = vehicle.eta, vehicle.nu
    return VehicleState(roll=eta[3], pitch=eta[4], yaw=eta[5], p=nu[3], q=nu[4], r=nu[5],
                        z=eta[2], w=vehicle.world_velocity()[2], u=nu[0], v=nu[1])


@dataclass(frozen=True)
class Sensors:
    """What the robots' own sensors report (noisy)."""
    auv_depth: float
    auv_attitude: Tuple[float, ...]   # roll, pitch, yaw
    asv_pose: Tuple[float, ...]       # x, y, yaw


@dataclass
class World:
    config: SimConfig
    scenario: Scenario
    time: float = 0.0
    auv: Vehicle = field(init=False)
    asv: Vehicle = field(init=False)
    rng: np.random.Generator = field(init=False)
    perturbations: List[ActivePerturbation] = field(init=False)
    thrust: Dict[str, Tuple[float, ...]] = field(init=False)

    def __post_init__(self) -> None:
        check_in_tank(self.scenario, self.config)
        s = self.scenario
        self.auv = Vehicle(self.config.auv, s.auv_initial, self.config.tank.water_density_kg_m3)
        x, y, yaw = s.asv_initial
        self.asv = Vehicle(self.config.asv, (x, y, 0.0, 0.0, 0.0, yaw),
                           self.config.tank.water_density_kg_m3)
        self.rng = np.random.default_rng(s.seed)
        self.perturbations = [ActivePerturbation(p) for p in s.perturbations]
        self.thrust = {"auv": (0.0,) * 6, "asv": (0.0,) * 6}
        tank, m = self.config.tank, self.config.tank.wall_margin
        horizontal = [(tank.x[0] + m, tank.x[1] - m), (tank.y[0] + m, tank.y[1] - m)]
        self._bounds = {True: horizontal + [(-tank.depth + m, 0.0)],
                        False: horizontal + [(0.0, 0.0)]}
        self._clamp(self.auv, underwater=True)
        self._clamp(self.asv, underwater=False)

    def vehicle(self, robot: str) -> Vehicle:
        return self.auv if robot == "auv" else self.asv

    def current(self, robot: str) -> Tuple[float, ...]:
        total = [0.0, 0.0, 0.0]
        for c in self.scenario.currents:
            if c.robot == robot:
                total = [a + b for a, b in zip(total, c.velocity)]
        return tuple(total) if robot == "auv" else (total[0], total[1], 0.0)

    def external_force(self, robot: str) -> Tuple[float, ...]:
        """Sum of the perturbation forces acting on the robot now (world frame, N)."""
        total = [0.0, 0.0, 0.0]
        for p in self.perturbations:
            if p.spec.robot == robot:
                total = [a + b for a, b in zip(total, p.force(self.time))]
        return tuple(total)

    def _fire_triggers(self) -> None:
        for p in self.perturbations:
            if p.start is None and triggered(p.spec, self.time, self.vehicle(p.spec.robot).eta):
                p.start = self.time

    def _clamp(self, vehicle: Vehicle, underwater: bool) -> None:
        """The tank's walls and floor: the robot stops at them (inelastic contact)."""
        velocity = None
        for i, (lo, hi) in enumerate(self._bounds[underwater]):
            if vehicle.eta[i] < lo or vehicle.eta[i] > hi:
                if velocity is None:   # clamping moves the position only, not the attitude
                    velocity = vehicle.world_velocity()
                vehicle.eta[i] = min(hi, max(lo, vehicle.eta[i]))
                if (vehicle.eta[i] == lo and velocity[i] < 0) \
                        or (vehicle.eta[i] == hi and velocity[i] > 0):
                    velocity[i] = 0.0
        if velocity is not None:
            vehicle.set_world_velocity(velocity)

    def step_frame(self, commands: Mapping[str, Union[Sequence[float], MixerInput]]) -> None:
        """Advance one camera frame with the robots' commands held (zero-order hold): a body
        velocity command u (tau = Lambda_K u, eq:sys_inputs) or an autopilot's MixerInput."""
        cfg = self.config
        loops = {}
        for robot in ROBOTS:
            command = commands.get(robot, (0.0,) * 6)
            if isinstance(command, MixerInput) and command.loop is not None:
                loops[robot] = command.loop
            else:
                self._thrust(robot, command)
        for _ in range(cfg.steps_per_frame):
            self._fire_triggers()
            for robot, underwater in (("auv", True), ("asv", False)):
                vehicle = self.vehicle(robot)
                if robot in loops:      # the autopilot's loop at the integration rate
                    self._thrust(robot, MixerInput(loops[robot](state_of(vehicle), cfg.step_s)))
                vehicle.integrate(cfg.step_s, self.thrust[robot], self.current(robot),
                                  self.external_force(robot))
                self._clamp(vehicle, underwater)
            self.time += cfg.step_s

    def _thrust(self, robot: str, command: Union[Sequence[float], MixerInput]) -> None:
        allocator = self.vehicle(robot).allocator
        if isinstance(command, MixerInput):
            self.thrust[robot], _ = allocator.mixed(
                [v if math.isfinite(v) else 0.0 for v in command.inputs])
        else:
            self.thrust[robot], _ = allocator.thrust(
                [v if math.isfinite(v) else 0.0 for v in command])

    def sensors(self) -> Sensors:
        n = self.config.sensors
        r = self.rng
        eta_u, eta_s = self.auv.eta, self.asv.eta
        return Sensors(
            auv_depth=eta_u[2] + r.normal(0.0, n.depth_noise_m),
            auv_attitude=tuple(eta_u[3 + i] + r.normal(0.0, n.attitude_noise_rad)
                               for i in range(3)),
            asv_pose=(eta_s[0] + r.normal(0.0, n.pose_noise_m),
                      eta_s[1] + r.normal(0.0, n.pose_noise_m),
                      wrap_angle(eta_s[5] + r.normal(0.0, n.pose_noise_rad))),
        )
