"""The render mode's image formation (caves_sim.water, caves_sim.render) against its formulas."""
import dataclasses
import math

import cv2
import numpy as np
import pytest

from caves_common.validation import ConfigError
from caves_sim.cameras import Camera
from caves_sim.medium import patch_field, smooth_unit_field
from caves_sim.render import Formation, Renderer, background_range
from caves_sim.water import parse_water

U = (0.1, 0.0, -1.0, 0.0, 0.0, 0.0)
S = (0.1, 0.0, 0.0, 0.0, 0.0, 0.0)


def still(water):
    return dataclasses.replace(water, patchiness=0.0)


@pytest.fixture
def camera_params(sim_config):
    return sim_config.cameras.render


@pytest.mark.parametrize("c,r", [(0.25, 1.0), (3.0, 0.5), (3.0, 1.2), (6.0, 0.8)])
def test_a_flat_patch_has_the_predicted_grey(camera_params, c, r):
    water = parse_water({"beam_attenuation_per_m": c, "patchiness": 0.0}, "water")
    form = Formation(water, 150.0, camera_params, 533.0)
    scene = np.full((96, 128), 200.0, np.float32)
    cmap = np.full_like(scene, c)
    # eq: J e^(-c r) + eta (e^(-a r) - e^(-c r)) J + B_inf (1 - e^(-beta_B r)), a = (1 - w0) c
    a = (1.0 - water.scattering_albedo) * c
    expected = (200.0 * math.exp(-c * r) + 0.5 * (math.exp(-a * r) - math.exp(-c * r)) * 200.0
                + 150.0 * (1.0 - math.exp(-c * r)))
    assert water.transmission(r) * 200.0 + water.halo_weight(r) * 200.0 + \
        water.veil(r, 150.0) == pytest.approx(expected)
    formed = form.formed(scene, cmap, r)
    assert np.allclose(formed, expected, atol=1e-3)
    image = form.finish(formed, np.random.default_rng(0).normal(0, 1, scene.shape)
                        .astype(np.float32))
    assert float(image.mean()) == pytest.approx(expected, abs=0.5)   # noise and JPEG: unbiased
    noise = math.sqrt(camera_params.read_noise_grey ** 2 + camera_params.shot_noise_gain * expected)
    assert 0.3 * noise < float(image.std()) < 1.5 * noise           # compression smooths some


def edge_spread(form, r):
    """Width (px) holding the middle 80 % of a black-white edge's rise, and the share of the
    rise more than 5 px from the edge (the halo's)."""
    scene = np.zeros((64, 256), np.float32)
    scene[:, 128:] = 200.0
    formed = form.formed(scene, np.full_like(scene, form.water.beam_attenuation_per_m), r)
    row = formed[32]
    rise = (row - row[0]) / (row[-1] - row[0])
    width = np.argmax(rise > 0.9) - np.argmax(rise > 0.1)
    far = 1.0 - (rise[133] - rise[122])
    return width, far


def test_forward_scatter_blur_grows_with_range(camera_params):
    form = Formation(still(parse_water({"beam_attenuation_per_m": 3.0}, "water")), 0.0,
                     camera_params, 533.0)
    spreads = [edge_spread(form, r) for r in (0.2, 0.6, 1.0, 1.5)]
    widths, halo = zip(*spreads)
    assert list(widths) == sorted(widths) and widths[-1] > widths[0] + 10
    assert list(halo) == sorted(halo) and halo[0] < 0.25 and halo[-1] > 0.75
    # the halo's share of the edge follows eta (e^(-a r) - e^(-c r)) against e^(-c r); of a
    # Gaussian halo's rise, 1 - erf(5 / (sigma sqrt 2)) lies beyond 5 px
    w = form.water
    beyond = 1.0 - math.erf(5.0 / (form.halo_px * math.sqrt(2.0)))
    for r, measured in zip((0.2, 0.6, 1.0, 1.5), halo):
        share = w.halo_weight(r) / (w.halo_weight(r) + w.transmission(r))
        assert measured == pytest.approx(share * beyond, rel=0.05)


@pytest.mark.parametrize("sigma", [64.0, 100.0, 128.0])
def test_a_smooth_field_is_the_full_resolution_blur_of_its_noise(sigma):
    # blurred at a reduced resolution when it is this smooth: the same field nonetheless
    h, w = 480, 640
    field = smooth_unit_field(np.random.default_rng(3), h, w, sigma)
    noise = np.random.default_rng(3).normal(0.0, 1.0, (h, w)).astype(np.float32)
    full = cv2.GaussianBlur(noise, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    full = (full - full.mean()) / full.std()
    assert field.shape == (h, w) and field.dtype == np.float32
    assert np.corrcoef(field.ravel(), full.ravel())[0, 1] > 0.999
    assert float(np.abs(field - full).max()) < 0.1


def test_the_patchy_medium_varies_c_by_its_patchiness():
    water = parse_water({"beam_attenuation_per_m": 3.0, "patchiness": 0.2}, "water")
    c = patch_field(water, np.random.default_rng(1), 240, 320)
    assert float(c.mean()) == pytest.approx(3.0, rel=0.05)
    assert float(c.std()) == pytest.approx(0.6, rel=0.1)


@pytest.fixture
def cams(config, sim_config):
    return {r: Camera(config, sim_config.cameras, r, []) for r in ("auv", "asv")}


def tag_contrast(image, corners):
    x0, y0 = corners.min(axis=0).astype(int) + 8
    x1, y1 = corners.max(axis=0).astype(int) - 8
    inside = image[y0:y1, x0:x1].astype(float)
    return np.percentile(inside, 95) - np.percentile(inside, 5)


def test_the_tag_fades_with_the_water_and_the_upward_view_is_backlit(cams, sim_config):
    view = cams["auv"].view(U, S)
    contrast = []
    for name in ("tank", "clear_pond", "murky_pond", "very_murky"):
        image = Renderer(cams["auv"], sim_config, still(sim_config.water(name)), 1).render(
            view, False)
        contrast.append(tag_contrast(image, view.corners))
        if name == "tank":
            surface = np.median(image[:40])
            white = np.percentile(image[int(view.corners[0][1]) - 4, 250:390], 70)
            assert surface > white + 40          # the surface behind S's hull outshines its tag
    # very_murky: what is left is the noise (its 5-95 % spread, about 3.3 sigma = 11 grey)
    assert contrast == sorted(contrast, reverse=True) and contrast[-1] < 0.15 * contrast[0]
    assert background_range(view, sim_config.tank.depth) == pytest.approx(0.95)  # camera 5 cm up
    down = cams["asv"].view(S, U)
    assert background_range(down, sim_config.tank.depth) == pytest.approx(2.61)  # 5 cm down


@pytest.mark.parametrize("name,dx", [("tank", 0.1), ("murky_pond", 0.1), ("very_murky", 0.1),
                                     ("murky_pond", 0.45)])   # 0.45: across the image's edge
def test_the_tag_crop_is_the_whole_frame_formed(cams, sim_config, name, dx):
    """Rendering the tag's crop into a banked frame equals forming the whole frame: same noise,
    same 8x8 JPEG blocks (up to the blur at the crop's own border)."""
    water = sim_config.water(name)
    renderer = Renderer(cams["asv"], sim_config, water, 5)
    view = cams["asv"].view(S, (0.1 + dx, 0.05, -0.9, 0.0, 0.0, 0.4))
    image = renderer.render(view, False).astype(int)
    # the reference: the whole frame formed at once
    from caves_vision.tag_image import tag_layers
    value, cover = tag_layers(cams["asv"].target.tag_id, [tuple(p) for p in view.corners],
                              (0, 0, 640, 480), 2)
    scene = renderer.scene
    r_bg = background_range(view, sim_config.tank.depth)
    radiance_tag = cover * scene.tag_black_grey + value * (scene.tag_white_grey
                                                           - scene.tag_black_grey)
    form = renderer.form
    t_bg, h_bg, v_bg = form.weights(renderer.c_map, r_bg)
    t_tag, h_tag, v_tag = form.weights(renderer.c_map, view.range_m)
    direct = cover * 0 + radiance_tag * t_tag + cover * v_tag + \
        (1 - cover) * (renderer.radiance * t_bg + v_bg)
    halo = form.halo(h_tag * radiance_tag + (1 - cover) * h_bg * renderer.radiance)
    reference = form.finish(direct + halo, renderer.noise[0]).astype(int)
    diff = np.abs(image - reference)
    assert np.percentile(diff, 99) <= 2 and diff.max() <= 12


def test_beyond_the_crop_the_tags_halo_is_added_to_the_finished_frame(cams, sim_config):
    """Far from the tag (40 px beyond it: outside the crop) the frame is the banked one plus the
    halo of the tag's difference from the background, rounded: where it reaches half a grey
    level, and nowhere else."""
    renderer = Renderer(cams["asv"], sim_config, sim_config.water("very_murky"), 5)
    view = cams["asv"].view(S, (0.2, 0.05, -0.6, 0.0, 0.0, 0.4))
    r_bg = background_range(view, sim_config.tank.depth)
    banked = renderer.background(r_bg).astype(int)      # the frame render() starts from
    added = renderer.render(view, False).astype(int) - banked
    from caves_vision.tag_image import tag_layers
    value, cover = tag_layers(cams["asv"].target.tag_id, [tuple(p) for p in view.corners],
                              (0, 0, 640, 480), 2)
    scene, form = renderer.scene, renderer.form
    radiance_tag = cover * scene.tag_black_grey + value * (scene.tag_white_grey
                                                           - scene.tag_black_grey)
    _, h_bg, _ = form.weights(renderer.c_map, r_bg)
    _, h_tag, _ = form.weights(renderer.c_map, view.range_m)
    halo = form.halo(h_tag * radiance_tag - cover * h_bg * renderer.radiance)
    ys, xs = np.nonzero(cover)
    far = np.ones(cover.shape, bool)
    far[max(0, ys.min() - 40):ys.max() + 41, max(0, xs.min() - 40):xs.max() + 41] = False
    clear = np.abs(np.abs(halo) % 1.0 - 0.5) > 0.05      # not at a rounding tie
    expected = np.round(halo).astype(int)
    assert (expected[far] != 0).sum() > 100
    assert np.array_equal(added[far & clear], expected[far & clear])


def test_render_mode_needs_whole_jpeg_blocks(config, sim_config):
    odd = dataclasses.replace(config, camera=dataclasses.replace(config.camera, width=642))
    with pytest.raises(ConfigError, match="multiples of 8.*642x480"):
        Renderer(Camera(odd, sim_config.cameras, "auv", []), sim_config, sim_config.water(), 1)
