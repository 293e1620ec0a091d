"""The render mode's detection rate against the water's optical depth c r, measured: the other
robot's tag in each camera's view at the formation's range, filmed through water of rising c and
read by a detector frame by frame (its tracking included, as on the robot). c r is that of the
patch of water the tag is seen through (its centre in the first frame), as the geometric mode
reads it.

The geometric camera mode takes the robots' detector's curve from config/sim.yaml
(cameras.water_detection, written by `scripts/measure_water_curve.py`); `make bench` sets ours
beside libapriltag at its stock settings.
"""
import dataclasses
import time
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from caves_common.config import VIEWS, VetConfig
from caves_sim.cameras import Camera
from caves_sim.render import Renderer
from caves_sim.sim_config import SimConfig
from caves_sim.water import Water

# Optical depths measured: from clear (e^-0.25 = 78 % transmission) to 0.25 % (c r = 6, very_murky
# at 1 m): the geometric mode holds the last rate beyond the table, so it ends where both are ~0.
DEPTHS = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0)
U_POSE = (0.1, 0.0, -1.0, 0.0, 0.0, 0.0)   # exp1's start: S straight above U, 0.9 m apart
SWAY_M = 0.1                               # S drifts at most this far from above U


@dataclasses.dataclass(frozen=True)
class Point:
    depth: float        # c r
    rate: float         # share of frames with the tag found (id and corners within 3 px)
    cpu_ms: float       # detector CPU per frame


def _poses(frames: int, rng: np.random.Generator) -> List[Tuple[float, ...]]:
    """S above U, swaying a few centimetres and turning a little (a slow random walk)."""
    x = y = yaw = 0.0
    out: List[Tuple[float, ...]] = []
    for _ in range(frames):
        x, y = x + rng.normal(0, 0.004), y + rng.normal(0, 0.004)
        yaw += rng.normal(0, 0.01)
        x, y = float(np.clip(x, -SWAY_M, SWAY_M)), float(np.clip(y, -SWAY_M, SWAY_M))
        out.append((0.1 + x, y, 0.0, 0.0, 0.0, yaw))
    return out


def measure(vet: VetConfig, sim: SimConfig, detector: Mapping[str, str], robot: str,
            depths: Sequence[float] = DEPTHS, frames: int = 60, seed: int = 1,
            base: Optional[Water] = None) -> List[Point]:
    """``robot``'s camera: the rate and CPU per frame at each optical depth c r, c that of the
    medium at the tag's centre in the first frame, as the geometric mode reads it
    (Camera.optical_depth); the other properties those of ``base``, the sim's default water."""
    from caves_vision.detector import Detector
    base = base or sim.water()
    camera = Camera(vet, sim.cameras, robot, [])
    medium = Camera(vet, sim.cameras, robot, [], base, seed)   # the renderers' medium (seed)
    other = dict(VIEWS)[robot]
    target = vet.robot(other)
    points = []
    for depth in depths:
        rng = np.random.default_rng(seed)
        poses = _poses(frames, rng)
        first = camera.view(U_POSE, poses[0]) if robot == "auv" else camera.view(poses[0], U_POSE)
        # the medium scales with c: c = depth / (range x its factor at the tag's centre)
        c = depth / medium.optical_depth(first) * base.beam_attenuation_per_m
        water = dataclasses.replace(base, name="c r = %g" % depth, beam_attenuation_per_m=c,
                                    backscatter_per_m=c)
        renderer = Renderer(camera, sim, water, seed)
        found = 0
        cpu = 0.0
        reader = Detector(dict(detector, id_whitelist=str(target.tag_id)))
        for pose in poses:
            view = camera.view(U_POSE, pose) if robot == "auv" else camera.view(pose, U_POSE)
            image = renderer.render(view, False)
            start = time.process_time()
            seen = reader.detect(image)
            cpu += time.process_time() - start
            found += any(f.id == target.tag_id and np.max(np.abs(
                np.array(f.corners) - view.corners)) < 3.0 for f in seen)
        points.append(Point(depth, found / frames, 1e3 * cpu / frames))
    return points


def table(points: Sequence[Point]) -> List[List[float]]:
    """[[c r, rate], ...] as config/sim.yaml keeps it."""
    return [[p.depth, round(p.rate, 3)] for p in points]


def curves(vet: VetConfig, sim: SimConfig, detector: Mapping[str, str], frames: int = 60
           ) -> Dict[str, List[Point]]:
    return {robot: measure(vet, sim, detector, robot, frames=frames) for robot, _ in VIEWS}
