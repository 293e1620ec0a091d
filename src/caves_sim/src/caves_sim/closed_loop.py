"""The closed loop without ROS: world, cameras and both robots' pure controllers, frame by frame.

The ROS simulation (caves_sim.ros.physics_node with the controller nodes) runs the same world and
cameras; this in-process loop runs the same controller classes, and serves fast tests, tuning and
campaigns (`./caves campaign --engine inprocess`): caves_experiments.inprocess turns its trace into
the same RunData a bag gives, so the same metrics code judges both.

With ``camera_mode="render"`` each camera's frame is rendered through the water (caves_sim.render)
and read by the robots' detector, the C++ core the nodelet runs (caves_vision.detector, with the
other robot's tag whitelisted as the launch files do), instead of the geometric detections.
"""
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Tuple, cast

import numpy as np

from caves_common.config import ROBOTS, VetConfig
from caves_control.controller import AsvController, AuvController, make_controller
from caves_control.planner import mission_waypoints
from caves_control.tether import Detection, zone_of
from caves_sim.cameras import Camera, camera_seed
from caves_sim.frame import Frame, observe
from caves_sim.scenario import Scenario
from caves_sim.sim_config import SimConfig
from caves_sim.water import Water
from caves_sim.world import World


def ros_stamp(t: float) -> float:
    """t as a controller node sees it: through rospy.Time.from_sec (truncated to whole
    nanoseconds) and back with to_sec. The same stamps in both engines keep time boundaries such
    as the grace period's on the same frame."""
    secs = int(t)
    return float(secs) + float(int((t - secs) * 1000000000)) / 1e9


def planner_area(sim: SimConfig) -> List[float]:
    """The area S's planner may use: the tank inside its wall margin."""
    t = sim.tank
    m = t.wall_margin
    return [t.x[0] + m, t.x[1] - m, t.y[0] + m, t.y[1] - m]


@dataclass
class Trace:
    time: List[float] = field(default_factory=list)
    auv: List[List[float]] = field(default_factory=list)    # eta
    asv: List[List[float]] = field(default_factory=list)
    los: Dict[str, List[bool]] = field(default_factory=lambda: {"auv": [], "asv": []})
    commands: Dict[str, List[tuple]] = field(default_factory=lambda: {"auv": [], "asv": []})
    velocity: Dict[str, List[list]] = field(default_factory=lambda: {"auv": [], "asv": []})
    force: Dict[str, List[tuple]] = field(default_factory=lambda: {"auv": [], "asv": []})
    # per robot: (zone, mode, error_x, error_y) of each frame's tether state
    tether: Dict[str, List[tuple]] = field(default_factory=lambda: {"auv": [], "asv": []})
    goal: Optional[Tuple[float, float]] = None

    def projected_distance(self) -> np.ndarray:
        u, s = np.array(self.auv), np.array(self.asv)
        return np.hypot(u[:, 0] - s[:, 0], u[:, 1] - s[:, 1])


class RenderedCameras:
    """Both cameras rendered through the water and read by the robots' detector."""

    def __init__(self, vet: VetConfig, sim: SimConfig, scenario: Scenario,
                 cameras: Dict[str, Camera], water: Water, detector: Mapping[str, str],
                 search_out_of_view: bool = False) -> None:
        from caves_sim.render import Renderer  # OpenCV and libapriltag
        from caves_vision.detector import Detector  # the C++ core
        self.renderers = {r: Renderer(cameras[r], sim, water, camera_seed(scenario.seed, r))
                          for r in ROBOTS}
        self.detectors = {r: Detector(dict(detector, id_whitelist=str(vet.other(r).tag_id)))
                          for r in ROBOTS}
        self.search_out_of_view = search_out_of_view

    def detections(self, frame: Frame) -> Dict[str, List[Tuple[int, List[Tuple[float, float]]]]]:
        out = {}
        for r in ROBOTS:
            seen = frame.cameras[r]
            renderer = self.renderers[r]
            image = renderer.render(seen.view, seen.dropped)
            # the partner's tag out of the image: the same detections, without the full-frame
            # searches that could find it only there (TagDetectorCore::detect)
            hidden = not (renderer.tag_in_image or self.search_out_of_view)
            found = self.detectors[r].detect(image, wanted_out_of_view=hidden)
            out[r] = [(f.id, f.corners) for f in found]
        return out


def run(vet: VetConfig, sim: SimConfig, scenario: Scenario, controller: str,
        camera_mode: str = "geometric", water: Optional[Water] = None,
        detector: Optional[Mapping[str, str]] = None, search_out_of_view: bool = False) -> Trace:
    """``camera_mode`` render needs the detector's parameters (caves_vision.detector.load_params);
    ``water``: None for the scenario's (or the sim's default); ``search_out_of_view``: every frame
    searched whole, the partner's tag in the image or not (the same trace, at a lost robot's
    cost: tests and `make bench` hold the two equal)."""
    world = World(sim, scenario)
    water = water or sim.water(scenario.water)
    cameras = {r: Camera(vet, sim.cameras, r, scenario.dropouts, water,
                         camera_seed(scenario.seed, r)) for r in ROBOTS}
    rendered = None
    if camera_mode == "render":
        if detector is None:
            raise ValueError("closed_loop.run: render mode needs the detector's parameters")
        rendered = RenderedCameras(vet, sim, scenario, cameras, water, detector,
                                   search_out_of_view)
    elif camera_mode != "geometric":
        raise ValueError("closed_loop.run: camera_mode is geometric or render, got %r"
                         % camera_mode)
    robots = {r: make_controller(vet, r, scenario.parameters, vet.robot(r).camera_mount.rotation,
                                 controller) for r in ROBOTS}
    auv, asv = cast(AuvController, robots["auv"]), cast(AsvController, robots["asv"])
    m = scenario.mission
    path = mission_waypoints(m.type, m.points, m.spacing, m.margin, planner_area(sim),
                             scenario.asv_initial[:2])
    asv.set_path(path)
    asv.set_area(planner_area(sim))
    trace = Trace(goal=(path[-1][0], path[-1][1]) if path else None)
    frames = int(round(scenario.duration * sim.camera_rate_hz))
    w, h = vet.camera.width, vet.camera.height
    for _ in range(frames):
        t = ros_stamp(world.time)
        frame = observe(world, cameras, geometric=rendered is None)
        sensors = frame.sensors
        seen = rendered.detections(frame) if rendered is not None else \
            {r: frame.cameras[r].detections for r in ROBOTS}
        auv.on_depth(t, t, sensors.auv_depth)
        auv.on_attitude(t, t, *sensors.auv_attitude)
        asv.on_pose(t, t, *sensors.asv_pose)
        commands = {}
        for r in ROBOTS:
            out = robots[r].on_detections(t, t, w, h, [Detection(i, c) for i, c in seen[r]])
            commands[r] = out.command
            trace.los[r].append(out.tether.line_of_sight)
            trace.commands[r].append(out.command)
            camera = out.tether.camera
            trace.tether[r].append((int(zone_of(out.tether)[2]), int(out.tether.mode),
                                    *(camera.error if camera is not None else (0.0, 0.0))))
            trace.velocity[r].append(list(world.vehicle(r).nu))
            trace.force[r].append(tuple(world.external_force(r)))
        trace.time.append(t)
        trace.auv.append(list(world.auv.eta))
        trace.asv.append(list(world.asv.eta))
        world.step_frame(commands)
    return trace
