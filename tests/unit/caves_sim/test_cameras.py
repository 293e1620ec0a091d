"""Synthetic cameras: visibility rules, dropouts, and rendered images the real detector reads."""
import json
import subprocess

import cv2
import numpy as np
import pytest

from caves_sim.cameras import Camera
from caves_sim.render import Renderer
from caves_sim.scenario import Dropout

from conftest import ROOT

U = (0.1, 0.0, -1.0, 0.0, 0.0, 0.0)


def s_at(dx, dy, yaw=0.0):
    return (0.1 + dx, dy, 0.0, 0.0, 0.0, yaw)


@pytest.fixture
def cams(config, sim_config):
    return {r: Camera(config, sim_config.cameras, r, []) for r in ("auv", "asv")}


def test_aligned_robots_see_each_other_centred(cams):
    u_view = cams["auv"].view(U, s_at(0.0, 0.0))
    assert cams["auv"].visible(u_view)
    assert u_view.corners.mean(axis=0) == pytest.approx([319.5, 239.5], abs=1e-6)
    s_view = cams["asv"].view(s_at(0.0, 0.0), U)
    assert cams["asv"].visible(s_view)
    assert s_view.corners.mean(axis=0) == pytest.approx([319.5, 239.5], abs=1e-6)


def test_field_of_view_edge(cams):
    # U's camera 0.9 m below S's tag: the half-width (320 px) covers 0.54 m, minus half a tag
    assert cams["auv"].visible(cams["auv"].view(U, s_at(0.45, 0.0)))
    assert not cams["auv"].visible(cams["auv"].view(U, s_at(0.5, 0.0)))
    assert not cams["auv"].visible(cams["auv"].view(U, s_at(0.0, 0.35)))   # 240 px half-height


def test_minimum_size_and_facing(cams, config, sim_config):
    far = Camera(config, sim_config.cameras.__class__(0.3, 200.0, 2.0, sim_config.cameras.render),
                 "auv", [])
    assert not far.visible(far.view(U, s_at(0.0, 0.0)))                  # 89 px < 200 px
    assert not cams["auv"].visible(cams["auv"].view(U, (0.1, 0.0, -2.0, 0, 0, 0)))  # S below U


def test_scheduled_and_random_dropouts(config, sim_config):
    rng = np.random.default_rng(1)
    burst = Camera(config, sim_config.cameras, "auv", [Dropout("auv", 2.0, 1.0)])
    assert [burst.dropped(t, rng) for t in (1.9, 2.0, 2.5, 3.0)] == [False, True, True, False]
    lossy = Camera(config, sim_config.cameras, "asv", [Dropout("asv", probability=0.3)])
    rate = np.mean([lossy.dropped(0.0, rng) for _ in range(4000)])
    assert rate == pytest.approx(0.3, abs=0.03)
    other = Camera(config, sim_config.cameras, "asv", [Dropout("auv", 0.0, 100.0)])
    assert not other.dropped(1.0, rng)                                    # another camera's


def test_geometric_detections_carry_noise_and_the_other_tag(cams, config):
    rng = np.random.default_rng(0)
    view = cams["asv"].view(s_at(0.0, 0.0), U)
    (tag_id, corners), = cams["asv"].detections(view, False, rng)
    assert tag_id == config.auv.tag_id
    error = np.array(corners) - view.corners
    assert 0.0 < np.max(np.abs(error)) < 2.0
    assert cams["asv"].detections(view, True, rng) == []


@pytest.mark.parametrize("robot", ["auv", "asv"])
def test_rendered_frame_is_read_by_the_real_detector(cams, sim_config, tmp_path, robot):
    viewer, target = (U, s_at(0.15, 0.1, 0.3)) if robot == "auv" else (s_at(0.15, 0.1, 0.3), U)
    view = cams[robot].view(viewer, target)
    image = Renderer(cams[robot], sim_config, sim_config.water(), 3).render(view, dropped=False)
    path = tmp_path / "frame.png"
    cv2.imwrite(str(path), image)
    out = subprocess.run([str(ROOT / "caves"), "detect", str(path)], capture_output=True,
                         text=True, check=True).stdout.splitlines()
    assert len(out) == 1
    detection = json.loads(out[0])
    assert detection["id"] == cams[robot].target.tag_id
    assert np.max(np.abs(np.array(detection["corners"]) - view.corners)) < 1.0
    blind = Renderer(cams[robot], sim_config, sim_config.water(), 3).render(view, dropped=True)
    cv2.imwrite(str(path), blind)
    assert subprocess.run([str(ROOT / "caves"), "detect", str(path)], capture_output=True,
                          text=True, check=True).stdout == ""


def test_the_renderer_says_whether_the_tags_black_square_can_be_in_the_frame(cams, sim_config):
    """Renderer.tag_in_image, what render mode tells the detector (wanted_out_of_view): a tag
    wholly or partly in the image may be; one beyond its edge by more than the lens blur and the
    streak, seen from behind or in a dropped frame is not."""
    for target, dropped, expected in ((s_at(0.0, 0.0), False, True),
                                      (s_at(0.5, 0.0), False, True),      # half out of view
                                      (s_at(0.0, 0.0), True, False),      # dropped: glare
                                      (s_at(0.8, 0.0), False, False),     # beyond the edge
                                      ((0.1, 0.0, -2.0, 0, 0, 0), False, False)):  # from behind
        view = cams["auv"].view(U, target)
        renderer = Renderer(cams["auv"], sim_config, sim_config.water(), 3)   # still: no streak
        renderer.render(view, dropped)
        assert renderer.tag_in_image == expected, (target, dropped)
