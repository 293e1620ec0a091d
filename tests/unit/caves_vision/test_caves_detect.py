"""./caves detect: the detector core on image files, one JSON object per detection per line."""
import json
import math
import re
import subprocess

import cv2
import numpy as np
import pytest

from caves_common.frames import image_square as square
from caves_vision.tag_image import draw_tag  # noqa: E402  (devel space, after make setup)

from conftest import ROOT

PHOTOS = ROOT / "tests" / "data" / "apriltag-upstream"   # CC BY-SA 2.0: README.md beside them
KEYS = {"image", "id", "corners", "centre", "side_px", "diagonal_px", "yaw_rad",
        "decision_margin", "hamming"}


def detect(*args):
    result = subprocess.run([str(ROOT / "caves"), "detect", *map(str, args)],
                            capture_output=True, text=True, timeout=60)
    return result.returncode, [json.loads(l) for l in result.stdout.splitlines()], result.stderr


def test_rendered_tags_are_reported_in_a_b_c_d_order(tmp_path):
    image = np.full((480, 640), 140, np.uint8)
    first, second = square(200.2, 180.6, 70.0, 0.3), square(470.0, 330.0, 50.0, -1.2)
    draw_tag(image, 4, first)
    draw_tag(image, 9, second)
    path = tmp_path / "two tags.png"
    cv2.imwrite(str(path), image)
    rc, lines, _ = detect("--decimate", "1", path)
    assert rc == 0 and len(lines) == 2
    by_id = {line["id"]: line for line in lines}
    for tag_id, corners, yaw in ((4, first, 0.3), (9, second, -1.2)):
        line = by_id[tag_id]
        assert set(line) == KEYS and line["image"] == str(path)
        assert np.max(np.abs(np.array(line["corners"]) - np.array(corners))) < 0.5
        assert line["centre"] == pytest.approx(np.mean(corners, axis=0).tolist(), abs=0.3)
        assert line["yaw_rad"] == pytest.approx(yaw, abs=0.02)
        assert line["hamming"] == 0 and line["decision_margin"] > 15.0
    assert by_id[4]["side_px"] == pytest.approx(70.0, abs=0.5)
    assert by_id[4]["diagonal_px"] == pytest.approx(70.0 * math.sqrt(2), abs=0.7)


def test_real_photographs_match_the_reference():
    photos = sorted(PHOTOS.glob("*.jpg"))
    assert len(photos) == 3, "the photographs are read from tests/data/apriltag-upstream"
    rc, lines, _ = detect("--decimate", "1", "--no-refine-edges", *photos)
    assert rc == 0
    matched = total = 0
    for photo in photos:
        found = [np.array(l["corners"]) for l in lines if l["image"] == str(photo)]
        for row in photo.with_suffix(".txt").read_text().splitlines():
            v = [float(x) for x in re.findall(r"[-+]?[0-9]*\.?[0-9]+", row)]
            if len(v) != 9:
                continue
            # reference: libapriltag's p[0..3] and pixel origin; ours: a..d = p[3..0] - 0.5
            reference = (np.array(v[1:]).reshape(4, 2) - 0.5)[::-1]
            total += 1
            matched += any(np.max(np.hypot(*(f - reference).T)) <= 1.0 for f in found)
    assert total == 47 and matched >= 0.95 * total


def test_unreadable_image_is_an_error_but_the_others_are_read(tmp_path):
    good = tmp_path / "good.png"
    image = np.full((200, 200), 128, np.uint8)
    draw_tag(image, 1, square(100.0, 100.0, 60.0))
    cv2.imwrite(str(good), image)
    rc, lines, err = detect(tmp_path / "missing.png", good)
    assert rc == 1 and "cannot read image" in err and len(lines) == 1


@pytest.mark.parametrize("args,message", [
    (["--family", "tag99h1", "x.png"], "family"),
    (["--decimate", "0.2", "x.png"], "decimate"),
    (["--decimate", "two", "x.png"], "--decimate: not a number"),
    (["--min-white-black-diff", "300", "x.png"], "min_white_black_diff: must be in [0, 255]"),
    (["--min-white-black-diff", "2.5", "x.png"], "--min-white-black-diff: not an integer"),
    (["--bogus", "x.png"], "unknown option"),
    ([], "no image"),
])
def test_bad_arguments_exit_2_with_a_message(args, message):
    rc, lines, err = detect(*args)
    assert rc == 2 and message in err and not lines


def test_images_too_small_for_a_tag_are_skipped_with_a_message(tmp_path):
    """1x1, 2x2, 640x1 (and 3x3, 4x4 at the default decimation) used to segfault."""
    paths = []
    for w, h in ((1, 1), (2, 2), (640, 1), (3, 3), (4, 4)):
        paths.append(tmp_path / ("%dx%d.png" % (w, h)))
        cv2.imwrite(str(paths[-1]), np.full((h, w), 128, np.uint8))
    good = tmp_path / "good.png"
    image = np.full((200, 200), 128, np.uint8)
    draw_tag(image, 1, square(100.0, 100.0, 60.0))
    cv2.imwrite(str(good), image)
    rc, lines, err = detect(*paths, good)
    assert rc == 0 and [l["image"] for l in lines] == [str(good)]
    assert err.count("too small to hold a tag") == len(paths)
