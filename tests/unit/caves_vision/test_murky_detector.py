"""The robots' detector (config/detector.yaml, the C++ core through caves_vision.detector) on the
repository's photographs seen through the render mode's water, against libapriltag at its stock
settings on the same frames; tag-free murky frames give no detection. The floors are this
design's measured recall less a margin for the photographs' random degradation (docs/vision.md
has the measured numbers), so a change that loses the murky end fails here."""
import subprocess

import cv2
import numpy as np
import pytest

from caves_sim import photographs
from caves_vision.detector import Detector, load_params, stock

from conftest import ROOT

PHOTOS = ROOT / "tests" / "data" / "apriltag-upstream"
EVERY = 2                 # every other crop: 24 shots, one tag each
FRAMES = 10               # a still video of each shot through the water
TOLERANCE_PX = 4.0        # corners within this of the reference (crops enlarged 3 times)


@pytest.fixture(scope="module")
def shots():
    return photographs.shots(PHOTOS, alone=True)[::EVERY]


@pytest.fixture(scope="module")
def robots():
    return load_params(str(ROOT / "config" / "detector.yaml"))


def recall(shots, params, render, transmission, frames=FRAMES):
    found = total = 0
    for i, shot in enumerate(shots):
        detector = Detector(dict(params, id_whitelist="0"))
        for image in photographs.murky_video(shot, transmission, render, i, frames):
            seen = [(f.id, f.corners) for f in detector.detect(image)]
            found += photographs.found(shot.tags[0], seen, TOLERANCE_PX)
            total += 1
    return found / total


# (transmission, recall floor, lead over stock libapriltag); measured: 0.94/0.83, 0.96/0.55,
# 0.90/0.05, 0.67/0.01 at 20, 10, 5 and 3 % (ours/stock; 0.92, 0.82 and 0.48 at 10, 5 and 3 %
# with the code check's two planes and the edge fit's mean cell: the floors at 5 and 3 % refuse
# those; 0.95, 0.87, 0.64 with the code's shifted place reported, not the edges')
@pytest.mark.parametrize("transmission,floor,lead", [(0.2, 0.85, 0.0), (0.1, 0.92, 0.2),
                                                     (0.05, 0.86, 0.5), (0.03, 0.62, 0.2)])
def test_the_tag_is_kept_in_murky_water_where_libapriltag_loses_it(shots, robots, sim_config,
                                                                     transmission, floor, lead):
    render = sim_config.cameras.render
    ours = recall(shots, robots, render, transmission)
    theirs = recall(shots, stock(robots), render, transmission)
    assert ours >= floor, "recall %.2f at %g transmission" % (ours, transmission)
    assert ours >= theirs + lead, "ours %.2f, stock libapriltag %.2f" % (ours, theirs)


def test_each_shot_shows_one_tag(shots, robots):
    """The robots' case: the other tags of a crop, those of the reference and those readable only
    once enlarged, are painted over; neither libapriltag at the reference's settings nor the
    robots' detector (its low-contrast stage searching every frame) reads another one."""
    for shot in shots:
        mine = shot.tags[0].mean(axis=0)
        for params in (photographs.LIBRARY_IN_AIR, dict(robots, roi_tracking="false")):
            for f in Detector(params).detect(shot.image):
                assert np.linalg.norm(np.mean(f.corners, axis=0) - mine) < 3.0, shot.name


def test_the_painting_leaves_the_tag_under_test_whole(shots):
    """The other tags' paint never reaches the tag under test or its white margin (on a cube
    seen at an angle a neighbouring face's painted border covered a fifth of one)."""
    for shot, whole in zip(shots, photographs.shots(PHOTOS)[::EVERY]):
        corners = shot.tags[0]
        centre = corners.mean(axis=0)
        own = np.zeros(shot.image.shape, np.uint8)
        cv2.fillConvexPoly(own, np.int32(np.round(centre + (corners - centre) * 1.2)), 1)
        assert np.array_equal(shot.image[own > 0], whole.image[own > 0]), shot.name


def test_clear_photographs_are_found_as_before(shots, robots):
    """In air the low-contrast stage loses nothing (two of the 24 crops' tags, strongly
    foreshortened on their cubes, are missed with and without it)."""
    def hits(params):
        detector = Detector(dict(params, roi_tracking="false"))
        return [photographs.found(s.tags[0], [(f.id, f.corners) for f in detector.detect(s.image)],
                                  TOLERANCE_PX) for s in shots]
    ours, plain = hits(robots), hits(dict(robots, low_contrast="false"))
    assert np.mean(ours) >= 0.9 and all(o or not p for o, p in zip(ours, plain))


@pytest.mark.parametrize("whitelist", ["", "0"])
@pytest.mark.parametrize("transmission", [0.3, 0.1, 0.05, 0.03, 0.01])
def test_no_tag_is_invented_in_tag_free_murky_frames(robots, sim_config, transmission, whitelist):
    """Clutter, a checkerboard and a textured floor: the low-contrast stage stretches their
    noise and texture, and no id may come out of it (any id with the whitelist emptied; the
    robots' one id, looked for by its code on every dark square, with it)."""
    detector = Detector(dict(robots, id_whitelist=whitelist))
    for seed in range(3):
        for image in photographs.tag_free(seed, sim_config.cameras.render, transmission):
            assert detector.detect(image) == []


@pytest.mark.parametrize("transmission", [0.1, 0.05, 0.03])
def test_no_tag_is_acquired_in_still_tag_free_murky_videos(robots, sim_config, transmission):
    """The same scenes held still for 10 frames, as a searching robot sees them: the mean of
    frames lowers their noise, and acquisition by the code reads the robots' one id on every dark
    square of each frame and of the mean; none may come out."""
    for seed in range(2):
        for k, scene in enumerate(photographs.tag_free_scenes(np.random.default_rng(seed))):
            detector = Detector(dict(robots, id_whitelist="0"))
            for image in photographs.still_video(scene, transmission, sim_config.cameras.render,
                                                 10 * seed + k, 10):
                assert detector.detect(image) == []


def test_caves_detect_config_runs_the_robots_detector(tmp_path, shots, sim_config):
    """`caves detect --config config/detector.yaml --track` reads a murky video as the nodelet
    would; without --config (the core's defaults but no low-contrast stage) it does not."""
    paths = []
    for k, image in enumerate(photographs.murky_video(shots[3], 0.08, sim_config.cameras.render,
                                                      7, 6)):
        paths.append(tmp_path / ("frame%02d.png" % k))
        cv2.imwrite(str(paths[-1]), image)
    command = [str(ROOT / "caves"), "detect", "--config", str(ROOT / "config" / "detector.yaml"),
               "--track"]
    ours = subprocess.run(command + list(map(str, paths)), capture_output=True, text=True,
                          timeout=120)
    plain = subprocess.run([str(ROOT / "caves"), "detect", "--param", "low_contrast=false",
                            "--param", "min_white_black_diff=25"] + list(map(str, paths)),
                           capture_output=True, text=True, timeout=120)
    assert ours.returncode == 0 and plain.returncode == 0, ours.stderr + plain.stderr
    assert len(ours.stdout.splitlines()) >= 4 > len(plain.stdout.splitlines())


def test_a_bad_detector_config_is_refused_naming_the_key(tmp_path):
    bad = tmp_path / "detector.yaml"
    bad.write_text((ROOT / "config" / "detector.yaml").read_text().replace(
        "low_contrast_noise_sigmas: 4.0", "low_contrast_noise_sigmas: -1"))
    result = subprocess.run([str(ROOT / "caves"), "detect", "--config", str(bad), "x.png"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "low_contrast_noise_sigmas" in result.stderr
