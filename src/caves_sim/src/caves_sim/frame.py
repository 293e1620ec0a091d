"""One camera frame's measurements, the step both engines share: the in-process loop
(caves_sim.closed_loop) and the ROS physics node (caves_sim.ros.physics_node) take what the robots
sense from here, so the world's random draws come in one order, written once: the self-state
noise, then per camera (U's, then S's) the drop draw and the corner noise. Then the world moves
on with World.step_frame and the robots' commands."""
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

from caves_common.config import VIEWS
from caves_sim.cameras import Camera, View
from caves_sim.world import Sensors, World


@dataclass(frozen=True)
class CameraFrame:
    view: View
    dropped: bool
    detections: List[Tuple[int, List[Tuple[float, float]]]]   # geometric cameras; [] rendered


@dataclass(frozen=True)
class Frame:
    sensors: Sensors
    cameras: Dict[str, CameraFrame]


def observe(world: World, cameras: Dict[str, Camera], geometric: bool = True,
            sensors: Optional[Sensors] = None) -> Frame:
    """The frame at world.time. ``sensors``: this instant's self-state if already drawn (the
    physics node draws the first instant's before the run, to publish it while S plans)."""
    sensors = sensors or world.sensors()
    frames = {}
    for r, other in VIEWS:
        camera = cameras[r]
        view = camera.view(world.vehicle(r).eta, world.vehicle(other).eta)
        dropped = camera.dropped(world.time, world.rng)
        detections = camera.detections(view, dropped, world.rng) if geometric else []
        frames[r] = CameraFrame(view, dropped, detections)
    return Frame(sensors, frames)
