"""The geometric cameras' detection curve in water (config/sim.yaml cameras.water_detection) is
the render mode's, measured again here on fewer frames, and the geometric mode follows it."""
from dataclasses import replace

import numpy as np
import pytest

from caves_sim import detection_curve
from caves_sim.cameras import Camera, rate_at
from caves_vision.detector import load_params

from conftest import ROOT

U = (0.1, 0.0, -1.0, 0.0, 0.0, 0.0)
S = (0.1, 0.0, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("robot", ["auv", "asv"])
def test_the_shipped_curve_is_the_measured_one(config, sim_config, robot):
    # measured again where the curve falls most steeply: the same seeds and frames give the same
    # rate to the shipped digits (the render and the detector are deterministic)
    shipped = sim_config.cameras.water_detection[robot]
    (depth, _), _ = max(zip(shipped, shipped[1:]), key=lambda pair: pair[0][1] - pair[1][1])
    assert depth in detection_curve.DEPTHS
    (point,) = detection_curve.mean_curve(config, sim_config,
                                          load_params(str(ROOT / "config" / "detector.yaml")),
                                          robot, (depth,))
    assert round(point.rate, 3) == rate_at(shipped, depth), point


def test_a_detection_centred_on_the_tag_is_the_tag():
    truth = np.array([[100.0, 100.0], [180.0, 100.0], [180.0, 180.0], [100.0, 180.0]])  # 80 px
    off = truth + [[12.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]   # a corner 12 px off
    assert detection_curve.on_the_tag(off, truth)
    assert detection_curve.on_the_tag(truth + [28.0, 28.0], truth)     # 39.6 px < 40
    assert not detection_curve.on_the_tag(truth + [29.0, 29.0], truth)  # 41 px: beside it


def test_the_geometric_camera_detects_at_the_curves_rate(config, sim_config):
    # murky_pond with c set so that U's view lies half way down the curve's steepest fall
    curve = sim_config.cameras.water_detection["auv"]
    fall = max(zip(curve, curve[1:]), key=lambda pair: pair[0][1] - pair[1][1])
    depth = (fall[0][0] + fall[1][0]) / 2.0
    range_m = Camera(config, sim_config.cameras, "auv", [], sim_config.water("tank")).view(
        U, S).range_m
    water = replace(sim_config.water("murky_pond"), beam_attenuation_per_m=depth / range_m)
    camera = Camera(config, sim_config.cameras, "auv", [], water)
    view = camera.view(U, S)
    expected = rate_at(curve, water.beam_attenuation_per_m * view.range_m)
    assert 0.1 < expected < 0.9
    rng = np.random.default_rng(4)
    seen = np.mean([bool(camera.detections(view, False, rng)) for _ in range(4000)])
    assert seen == pytest.approx(expected, abs=0.03)
    clear = Camera(config, sim_config.cameras, "auv", [], sim_config.water("tank"))
    assert all(clear.detections(view, False, rng) for _ in range(200))


def test_the_geometric_camera_reads_the_render_modes_medium(config, sim_config):
    # one camera seed, one medium: the geometric mode's c at the tag's centre is the renderer's
    from caves_sim.cameras import camera_seed
    from caves_sim.render import Renderer
    water = sim_config.water("murky_pond")
    for robot, seed in (("auv", camera_seed(7, "auv")), ("asv", camera_seed(7, "asv"))):
        camera = Camera(config, sim_config.cameras, robot, [], water, seed)
        renderer = Renderer(Camera(config, sim_config.cameras, robot, []), sim_config, water, seed)
        for dx, dy in ((0.0, 0.0), (0.3, -0.1), (-0.2, 0.15)):
            view = camera.view(U, (0.1 + dx, dy, 0, 0, 0, 0)) if robot == "auv" else \
                camera.view((0.1 + dx, dy, 0, 0, 0, 0), U)
            x, y = np.round(view.corners.mean(axis=0)).astype(int)
            assert camera.optical_depth(view) == pytest.approx(
                float(renderer.c_map[y, x]) * view.range_m, rel=1e-6)
    assert camera_seed(7, "asv") != camera_seed(7, "auv")
    # without a seed, the water's c; without water, no depth
    plain = Camera(config, sim_config.cameras, "auv", [], water)
    view = plain.view(U, S)
    assert plain.optical_depth(view) == water.beam_attenuation_per_m * view.range_m
    assert Camera(config, sim_config.cameras, "auv", []).optical_depth(view) == 0.0


def test_a_tag_seen_through_a_denser_patch_is_detected_at_that_patchs_rate(config, sim_config):
    # U's view half way down the curve's steepest fall at the water's c; a seed whose medium is
    # 10 % denser or clearer than c at the tag moves the rate to the curve's at that depth
    curve = sim_config.cameras.water_detection["auv"]
    fall = max(zip(curve, curve[1:]), key=lambda pair: pair[0][1] - pair[1][1])
    range_m = Camera(config, sim_config.cameras, "auv", [], sim_config.water("tank")).view(
        U, S).range_m
    water = replace(sim_config.water("murky_pond"),
                    beam_attenuation_per_m=(fall[0][0] + fall[1][0]) / 2.0 / range_m)
    nominal = water.beam_attenuation_per_m * range_m
    found = {}
    for seed in range(60):
        camera = Camera(config, sim_config.cameras, "auv", [], water, seed)
        view = camera.view(U, S)
        ratio = camera.optical_depth(view) / nominal
        if ratio > 1.1:
            found.setdefault("denser", (camera, view))
        elif ratio < 0.9:
            found.setdefault("clearer", (camera, view))
    assert set(found) == {"denser", "clearer"}
    rng = np.random.default_rng(5)
    for camera, view in found.values():
        expected = rate_at(curve, camera.optical_depth(view))
        assert abs(expected - rate_at(curve, nominal)) > 0.1
        seen = np.mean([bool(camera.detections(view, False, rng)) for _ in range(3000)])
        assert seen == pytest.approx(expected, abs=0.03)
