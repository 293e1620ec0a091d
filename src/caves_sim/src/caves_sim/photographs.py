"""Real photographs of tags seen through simulated water: the detector's murky-water test set.

The AprilTag library's photographs (tests/data/apriltag-upstream, with reference corners) have
tags of 20-45 px; cropped around each tag and enlarged ENLARGE times (the camera 3 times closer)
their tags are the robots' size at 0.5-1.5 m (60-135 px). Each crop is then degraded with the
render mode's image formation (caves_sim.render.degrade) at a chosen transmission e^(-c r).
"""
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, List, Mapping, Sequence, Tuple

import cv2
import numpy as np

from caves_common.paths import config_file
from caves_control.tag_geometry import tag_geometry
from caves_sim.medium import patch_field
from caves_sim.render import degrade
from caves_sim.sim_config import RenderParams
from caves_sim.water import Water, parse_water
from caves_vision.detector import Detector, load_params
from caves_vision.tag_image import tag_bitmap

ENLARGE = 3
WIDTH, HEIGHT = 640, 480
RANGE_M = 1.0            # the whole scene at this range; c = -ln(T) / RANGE_M
VEIL_GREY = 150.0        # B_inf, between the two robots' views (config/sim.yaml)
FX = 533.0               # config/vet.yaml: the halo's width in pixels
LIBRARY_IN_AIR = {"family": "tag36h11", "decimate": "1", "refine_edges": "false",
                  "min_white_black_diff": "5", "min_decision_margin": "0", "roi_tracking": "false",
                  "low_contrast": "false", "code_tracking": "false"}


@dataclass(frozen=True)
class Shot:
    name: str
    image: np.ndarray                       # mono8, WIDTH x HEIGHT, in air
    tags: List[np.ndarray]                  # reference corners (4 x 2, pixel centres), each tag


def _reference(path: Path) -> List[np.ndarray]:
    tags = []
    for line in path.read_text().splitlines():
        numbers = [float(v) for v in line.replace("(", " ").replace(")", " ").replace(",", " ")
                   .split()]
        if len(numbers) == 9:
            # the library's corners put the top-left pixel's centre at (0.5, 0.5)
            tags.append(np.array(numbers[1:]).reshape(4, 2) - 0.5)
    return tags


def _tags_in(crop: np.ndarray, finders: Sequence[Mapping[str, str]]) -> List[np.ndarray]:
    """Every tag the detectors ``finders`` read in an enlarged crop in air."""
    return [np.array(f.corners) for params in finders for f in Detector(params).detect(crop)]


def _outline(corners: np.ndarray, scale: float) -> np.ndarray:
    centre = corners.mean(axis=0)
    return np.round(centre + (corners - centre) * scale).astype(np.int32)


def _paint_over(crop: np.ndarray, others: Sequence[np.ndarray], mine: np.ndarray) -> np.ndarray:
    """Each other tag with its white border (1.4 times its black square, for the enlarged crop's
    blur) in the grey of the crop's surroundings, but never the tag under test with its own
    white margin (its outline over the black square's, from the family's bitmap): on a cube seen
    at an angle a neighbouring face's painted border would otherwise cover part of it."""
    painted = crop.copy()
    grey = int(np.median(crop))
    for other in others:
        cv2.fillConvexPoly(painted, _outline(other, 1.4), grey)
    bitmap, border = tag_bitmap(0)
    own = np.zeros(crop.shape, np.uint8)
    cv2.fillConvexPoly(own, _outline(mine, len(bitmap) / (len(bitmap) - 2 * border)), 1)
    return np.where(own > 0, crop, painted)


def shots(directory: Path, alone: bool = False) -> List[Shot]:
    """One crop per reference tag, centred on it, with every reference tag inside it; ``alone``:
    the other tags painted over, the reference's and those the library reads in the enlarged crop
    (the robots' case: one tag of the whitelisted id in view)."""
    # Enlarged 3 times, tags that the reference (made on the photographs at their own scale) does
    # not list become readable: libapriltag at the reference's own settings (full resolution, no
    # edge refinement, its contrast floor) and the robots' detector (without a whitelist its
    # low-contrast stage searches every frame) find them, to be painted over too.
    finders = (LIBRARY_IN_AIR,
               dict(load_params(str(config_file("detector.yaml"))), roi_tracking="false"))
    out = []
    for jpg in sorted(directory.glob("*.jpg")):
        grey = cv2.imread(str(jpg), cv2.IMREAD_GRAYSCALE)
        if grey is None:
            raise OSError("cannot read %s" % jpg)
        tags = _reference(jpg.with_suffix(".txt"))
        w, h = WIDTH // ENLARGE, HEIGHT // ENLARGE
        for k, tag in enumerate(tags):
            cx, cy = tag.mean(axis=0)
            x0 = int(min(max(0, round(cx - w / 2)), grey.shape[1] - w))
            y0 = int(min(max(0, round(cy - h / 2)), grey.shape[0] - h))
            crop = cv2.resize(grey[y0:y0 + h, x0:x0 + w], (WIDTH, HEIGHT),
                              interpolation=cv2.INTER_CUBIC)
            # pixel centres: x' = (x - x0 + 0.5) * ENLARGE - 0.5
            inside = [(t - [x0, y0] + 0.5) * ENLARGE - 0.5 for t in tags]
            if alone:
                mine = inside[k]
                own = tag_geometry([tuple(p) for p in mine])
                others = inside[:k] + inside[k + 1:] + [
                    seen for seen in _tags_in(crop, finders)
                    if np.linalg.norm(seen.mean(axis=0) - own.centre) > own.side_px / 2]
                crop = _paint_over(crop, others, mine)
                inside = [mine]
            inside = [t for t in inside if np.all((t >= 4) & (t <= [WIDTH - 5, HEIGHT - 5]))]
            out.append(Shot("%s#%d" % (jpg.stem, k), crop, inside))
    return out


def water_for(transmission: float) -> Water:
    return parse_water({"beam_attenuation_per_m": -math.log(transmission) / RANGE_M}, "water",
                       "T=%g" % transmission)


def murky(shot: Shot, transmission: float, params: RenderParams, seed: int) -> np.ndarray:
    return degrade(shot.image, RANGE_M, water_for(transmission), VEIL_GREY, params, FX,
                   np.random.default_rng(seed))


def murky_video(shot: Shot, transmission: float, params: RenderParams, seed: int,
                frames: int) -> Iterator[np.ndarray]:
    """The shot filmed through still water (still_video)."""
    return still_video(shot.image, transmission, params, seed, frames)


def tag_free_scenes(rng: np.random.Generator) -> List[np.ndarray]:
    """Scenes without a tag, in air, drawn from ``rng``: clutter (random rectangles and lines), a
    checkerboard and a textured floor."""
    clutter = np.full((HEIGHT, WIDTH), 120, np.uint8)
    for _ in range(60):
        x, y = rng.integers(0, WIDTH), rng.integers(0, HEIGHT)
        cv2.rectangle(clutter, (int(x), int(y)), (int(x + rng.integers(8, 90)),
                                                  int(y + rng.integers(8, 90))),
                      int(rng.integers(0, 255)), -1 if rng.random() < 0.6 else 2)
        cv2.line(clutter, (int(rng.integers(0, WIDTH)), int(rng.integers(0, HEIGHT))),
                 (int(rng.integers(0, WIDTH)), int(rng.integers(0, HEIGHT))),
                 int(rng.integers(0, 255)), int(rng.integers(1, 4)))
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH]
    board = np.where(((xx // 40) + (yy // 40)) % 2 == 0, 30, 220).astype(np.uint8)
    floor = np.clip(100 + cv2.GaussianBlur(rng.normal(0, 60, (HEIGHT, WIDTH)), (0, 0), 2.0),
                    0, 255).astype(np.uint8)
    return [clutter, board, floor]


def tag_free(seed: int, params: RenderParams, transmission: float) -> Iterator[np.ndarray]:
    """Murky frames without a tag: each of tag_free_scenes through the water, once."""
    rng = np.random.default_rng(seed)
    scenes = tag_free_scenes(rng)
    water = water_for(transmission)
    for scene in scenes:
        yield degrade(scene, RANGE_M, water, VEIL_GREY, params, FX, rng)


def still_video(scene: np.ndarray, transmission: float, params: RenderParams, seed: int,
                frames: int) -> Iterator[np.ndarray]:
    """``scene`` (mono8, in air) filmed through still water: the medium's patches fixed, the
    sensor's noise and the compression new in every frame."""
    rng = np.random.default_rng(seed)
    water = water_for(transmission)
    c = patch_field(water, rng, scene.shape[0], scene.shape[1])
    for _ in range(frames):
        yield degrade(scene, RANGE_M, water, VEIL_GREY, params, FX, rng, c)


def found(reference: np.ndarray, detections: Sequence[Tuple[int, Sequence[Tuple[float, float]]]],
          tolerance_px: float) -> bool:
    """Whether a detection of id 0 has the reference's corners within the tolerance (the
    library's p[0..3] run the other way round from a, b, c, d; any starting corner)."""
    ours = reference[::-1]
    for tag_id, corners in detections:
        c = np.array(corners)
        if tag_id != 0 or c.shape != (4, 2):
            continue
        for shift in range(4):
            if np.max(np.hypot(*(np.roll(c, shift, axis=0) - ours).T)) <= tolerance_px:
                return True
    return False
