"""Tracking by the code (caves_vision/code_check.hpp, docs/vision.md): a tracked tag that no
window pass finds is looked for at its predicted place by its own code; it keeps a tag whose
contrast is below the noise, follows it when it moves, and never reports a tag that has gone or
been swapped for another."""
from typing import Iterator, List, Sequence, Tuple

import cv2
import numpy as np
import pytest

from caves_vision.detector import Detector, load_params
from caves_vision.tag_image import draw_tag

from conftest import ROOT

CORNERS = np.array([(260.3, 180.6), (360.2, 185.1), (356.4, 284.9), (255.8, 279.7)])
CELL_PX = 100.0 / 8          # the black square is 8 cells of tag36h11
GREY, BLUR_PX = 128.0, 1.5
SEEDS, FRAMES = range(5), 30


@pytest.fixture(scope="module")
def robots():
    return load_params(str(ROOT / "config" / "detector.yaml"))


def frame(rng: np.random.Generator, contrast: float, noise: float, shift=(0.0, 0.0),
          tag_id: int = 0, tag: bool = True) -> np.ndarray:
    """A mid-grey frame with the tag (``contrast`` grey levels from black to white) blurred
    by the water's halo and the lens, and sensor noise of ``noise`` grey levels."""
    drawn = np.full((480, 640), GREY, np.uint8)
    if tag:
        draw_tag(drawn, tag_id, [tuple(p) for p in CORNERS + shift])
    image = GREY + (drawn.astype(float) - GREY) * (contrast / 255.0)
    image = cv2.GaussianBlur(image, (0, 0), BLUR_PX) + rng.normal(0.0, noise, image.shape)
    return np.clip(image + 0.5, 0, 255).astype(np.uint8)


def tracked(robots, code: bool, seed: int, whitelist: str = "0"
            ) -> Tuple[Detector, np.random.Generator]:
    """A detector that found the tag plainly in a clear first frame."""
    rng = np.random.default_rng(seed)
    detector = Detector(dict(robots, id_whitelist=whitelist,
                             code_tracking="true" if code else "false"))
    assert [f.id for f in detector.detect(frame(rng, 200.0, 2.0))] == [0]
    return detector, rng


def errors(robots, code: bool, contrast: float, noise: float, motion=(0.0, 0.0),
           seeds: Sequence[int] = SEEDS) -> Iterator[List[float]]:
    """Per seed: the corner error (px) of each frame in which the tag was found."""
    for seed in seeds:
        detector, rng = tracked(robots, code, seed)
        found = []
        for k in range(FRAMES):
            shift = np.multiply(motion, k + 1)
            seen = detector.detect(frame(rng, contrast, noise, shift))
            if seen:
                found.append(float(np.max(np.hypot(*(np.array(seen[0].corners)
                                                      - (CORNERS + shift)).T))))
        yield found


def kept(runs: Sequence[List[float]]) -> int:
    return sum(len(r) for r in runs)


def test_a_tag_below_the_noise_is_kept_by_its_code(robots):
    """2.5 grey levels of contrast under noise of 3: the cells, averaged, still hold the code
    (a still tag: the mean of frames and acquisition by the code, which would find it too, are
    left out of both; with acquisition 0.99 of the frames are kept, 0.93 by it alone). At this
    contrast a frame's 36 bits have more than one error about half the time and the track ends
    there, so how long it lasts varies widely from seed to seed: 20 seeds (measured: 0.69 of
    the frames kept, the same over 30 seeds; without the code 0.06; before the stage's edges
    were fitted on the linear image, edge_fit.hpp, 0.54 over 30 seeds, and 0.85 over the 5
    seeds this test used then)."""
    single = dict(robots, low_contrast_frames="1", code_acquisition="false")
    seeds = range(20)
    ours = list(errors(single, True, 2.5, 3.0, seeds=seeds))
    without = list(errors(single, False, 2.5, 3.0, seeds=seeds))
    assert kept(ours) >= 0.6 * len(seeds) * FRAMES, [len(r) for r in ours]
    assert kept(ours) >= kept(without) + 0.4 * len(seeds) * FRAMES
    assert max(np.median(r) for r in ours if r) <= 0.4 * CELL_PX


def test_a_still_tags_corners_stay_put(robots):
    """3 grey levels under noise of 3, held still for 30 frames after a clear one: tracked by its
    code, the corners reported are those of the edges fitted where the code reads, so they
    scatter with the noise but do not walk with the code's shifts (measured: at most 2.7 px over
    these seeds, against a quarter cell of 3.1 px; 1.0-1.4 px at 5 grey levels)."""
    single = dict(robots, low_contrast_frames="1", code_acquisition="false")
    seeds = range(10)
    runs = list(errors(single, True, 3.0, 3.0, seeds=seeds))
    assert kept(runs) >= 0.9 * len(seeds) * FRAMES, [len(r) for r in runs]
    assert max(max(r) for r in runs if r) <= CELL_PX / 4.0, [max(r) for r in runs if r]


def test_a_moving_tag_is_followed(robots):
    """0.5 px right and 0.3 px up per frame: the prediction moves with it, the shifts correct it."""
    ours = list(errors(robots, True, 3.0, 3.0, (0.5, -0.3)))
    assert kept(ours) >= 0.85 * len(SEEDS) * FRAMES, [len(r) for r in ours]
    assert max(np.median(r) for r in ours if r) <= 0.4 * CELL_PX
    assert max(max(r) for r in ours if r) <= CELL_PX


@pytest.mark.parametrize("contrast", [3.0, 30.0])
def test_a_tag_that_has_gone_or_changed_is_not_reported(robots, contrast):
    """Where the tracked tag was: nothing (the same noise), then a tag of another id. The first
    tag-free frame ends the track; the other id is found for itself, never as the old one."""
    detector, rng = tracked(robots, True, 7, whitelist="0,5")
    for _ in range(5):
        detector.detect(frame(rng, contrast, 3.0))
    gone = [detector.detect(frame(rng, contrast, 3.0, tag=False)) for _ in range(100)]
    assert all(seen == [] for seen in gone)
    detector, rng = tracked(robots, True, 8, whitelist="0,5")
    swapped = [[f.id for f in detector.detect(frame(rng, contrast, 3.0, tag_id=5))]
               for _ in range(FRAMES)]
    assert all(0 not in ids for ids in swapped)
    assert sum(5 in ids for ids in swapped) >= FRAMES // 2   # the new tag is there
