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
from caves_control.tag_geometry import tag_geometry
from caves_sim.cameras import Camera
from caves_sim.render import Renderer
from caves_sim.sim_config import SimConfig
from caves_sim.water import Water

# Optical depths measured: from clear (e^-0.25 = 78 % transmission) to 0.25 % (c r = 6, very_murky
# at 1 m): the geometric mode holds the last rate beyond the table, so it ends where both are ~0.
# Quarter steps from 2.5 to 5, where the views fall (each within 0.5-0.75 of c r, convex at its
# foot: S's 4.75 reads a few % where the line from 4.5 to 5.0 gives about 20 %).
DEPTHS = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0, 4.25, 4.5, 4.75, 5.0,
          5.5, 6.0)
# Each depth: 10 s of frames on each of five seeds (a medium, a background, a noise bank and a
# walk of S's poses each), averaged. At the margin one seed's rate spans 0.04-0.7 (U, c r 3.25)
# and 0.2-0.8 (S, 4.5); a lost tag stays lost for runs of frames, so fewer frames weigh the
# first acquisition, which every stage searches (docs/simulation.md).
FRAMES = 300
SEEDS = (1, 2, 3, 4, 5)
U_POSE = (0.1, 0.0, -1.0, 0.0, 0.0, 0.0)   # exp1's start: S straight above U, 0.9 m apart
SWAY_M = 0.1                               # S drifts at most this far from above U


@dataclasses.dataclass(frozen=True)
class Point:
    depth: float        # c r
    rate: float         # share of frames with the tag found (its id, on the tag: on_the_tag)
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


def on_the_tag(corners: Sequence[Tuple[float, float]], truth: np.ndarray) -> bool:
    """A detection of the id centred within half a side of the tag's centre: on the tag, as a
    run's controller takes it. A run takes any detection of the partner's id (the whitelist), and
    a faint or blurred tag's corners some pixels off still steer it, so a corner tolerance would
    count frames as lost that a run keeps; the cut only refuses a detection elsewhere."""
    side = tag_geometry([(float(x), float(y)) for x, y in truth]).side_px
    return bool(np.hypot(*(np.mean(np.asarray(corners), axis=0) - truth.mean(axis=0)))
                < side / 2.0)


def measure(vet: VetConfig, sim: SimConfig, detector: Mapping[str, str], robot: str,
            depths: Sequence[float] = DEPTHS, frames: int = FRAMES, seed: int = 1,
            base: Optional[Water] = None) -> List[Point]:
    """``robot``'s camera: the rate and CPU per frame at each optical depth c r, c that of the
    medium at the tag's centre in the first frame, as the geometric mode reads it
    (Camera.optical_depth); the other properties those of ``base``, the sim's default water."""
    from caves_vision.detector import Detector
    base = base or sim.water()
    camera = Camera(vet, sim.cameras, robot, [], base, seed)   # the renderers' medium (seed)
    other = dict(VIEWS)[robot]
    target = vet.robot(other)
    points = []
    for depth in depths:
        rng = np.random.default_rng(seed)
        poses = _poses(frames, rng)
        first = camera.view(U_POSE, poses[0]) if robot == "auv" else camera.view(poses[0], U_POSE)
        # the medium scales with c: c = depth / (range x its factor at the tag's centre)
        c = depth / camera.optical_depth(first) * base.beam_attenuation_per_m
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
            found += view.corners is not None and any(
                f.id == target.tag_id and on_the_tag(f.corners, view.corners) for f in seen)
        points.append(Point(depth, found / frames, 1e3 * cpu / frames))
    return points


def table(points: Sequence[Point]) -> List[List[float]]:
    """[[c r, rate], ...] as config/sim.yaml keeps it."""
    return [[p.depth, round(p.rate, 3)] for p in points]


def mean_curve(vet: VetConfig, sim: SimConfig, detector: Mapping[str, str], robot: str,
               depths: Sequence[float] = DEPTHS, frames: int = FRAMES,
               seeds: Sequence[int] = SEEDS) -> List[Point]:
    """measure() on each seed, the rates and CPU averaged depth by depth."""
    runs = [measure(vet, sim, detector, robot, depths, frames, seed) for seed in seeds]
    return [Point(points[0].depth, float(np.mean([p.rate for p in points])),
                  float(np.mean([p.cpu_ms for p in points]))) for points in zip(*runs)]


def curves(vet: VetConfig, sim: SimConfig, detector: Mapping[str, str], frames: int = FRAMES,
           seeds: Sequence[int] = SEEDS) -> Dict[str, List[Point]]:
    return {robot: mean_curve(vet, sim, detector, robot, frames=frames, seeds=seeds)
            for robot, _ in VIEWS}
