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
    depths = (1.0, 2.5, 3.0, 3.5, 4.5)
    measured = detection_curve.measure(config, sim_config,
                                       load_params(str(ROOT / "config" / "detector.yaml")),
                                       robot, depths, frames=20, seed=2)
    shipped = sim_config.cameras.water_detection[robot]
    for point in measured:
        assert point.rate == pytest.approx(rate_at(shipped, point.depth), abs=0.3), point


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
