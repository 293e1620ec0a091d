"""Render mode: the mono8 image one robot's camera takes through the water (docs/simulation.md).

Image formation is caves_sim.water's, per pixel, at the range of what the pixel sees (the tag at
its range, the background at its own: the surface over U's upward camera, the floor under S's),
then the lens blur, motion blur from the image's motion during the exposure, shot and read noise,
8-bit quantisation and the MJPEG compression of the robots' USB cameras.

Speed: the background depends on its range only, so it is formed once (and again when that range
changes by more than BACKGROUND_TOLERANCE) with a bank of NOISE_BANK finished frames. Each frame
forms only the tag's region: a crop aligned to JPEG's 8x8 blocks (a grey JPEG codes every block
on its own, so the crop's pixels are those of the whole frame's compression), pasted into a copy
of a banked frame. An edge pixel covered in part by the tag is the coverage-weighted mix of the
two radiances, each through its own range. The halo is linear: the background's is banked, and
the halo of the tag's difference from the background is added over HALO_MARGIN halo widths
around the tag; outside the crop that smooth, faint term is added to the finished pixels (its
noise and compression are neglected there).
"""
import math
from typing import List, Optional, Tuple

import cv2
import numpy as np

from caves_sim.cameras import Camera, View
from caves_sim.sim_config import RenderParams, SimConfig
from caves_sim.water import Water

NOISE_BANK = 8
BACKGROUND_TOLERANCE = 0.02   # relative change of the background's range
HALO_MARGIN = 2.5             # crop margin in halo standard deviations (the rest is < 1 %)
HALO_SCALE = 4                # the halo is smooth: blurred at 1/4 resolution
BLOCK = 8                     # JPEG block
PATCH_SCALE = 0.2             # the patchy medium's blobs: this fraction of the image width
GLARE_GREY = 245.0            # a dropped frame: glare, 2 % of the contrast left
MIN_RANGE_M, MAX_RANGE_M = 0.05, 20.0
RENDER_SUPERSAMPLE = 2        # the tag's coverage: 2x2 samples per pixel


def background_range(view: View, tank_depth: float) -> float:
    """Along the optical axis to the surface (looking up) or the floor (looking down)."""
    if view.axis_z > 0.1:
        r = -view.camera_z / view.axis_z
    elif view.axis_z < -0.1:
        r = (tank_depth + view.camera_z) / -view.axis_z
    else:
        r = MAX_RANGE_M
    return min(MAX_RANGE_M, max(MIN_RANGE_M, r))


def _smooth_unit_field(rng: np.random.Generator, h: int, w: int, sigma: float) -> np.ndarray:
    field = cv2.GaussianBlur(rng.normal(0.0, 1.0, (h, w)).astype(np.float32), (0, 0), sigma)
    return (field - field.mean()) / max(float(field.std()), 1e-9)


def _aligned(lo: float, hi: float, size: int) -> Tuple[int, int]:
    a = max(0, int(math.floor(lo / BLOCK)) * BLOCK)
    b = min(size, int(math.ceil(hi / BLOCK)) * BLOCK)
    return a, b


class Formation:
    """caves_sim.water's image formation for one camera and one direction of view."""

    def __init__(self, water: Water, veil_grey: float, params: RenderParams, fx: float) -> None:
        self.water, self.veil_grey, self.params = water, veil_grey, params
        self.halo_px = fx * water.halo_rad

    def halo(self, source: np.ndarray) -> np.ndarray:
        """G_halo * source, at 1/HALO_SCALE resolution (the halo is smooth)."""
        if self.halo_px <= 0.0:
            return np.zeros_like(source)
        h, w = source.shape
        small = cv2.resize(source, (max(1, w // HALO_SCALE), max(1, h // HALO_SCALE)),
                           interpolation=cv2.INTER_AREA)
        small = cv2.GaussianBlur(small, (0, 0), self.halo_px / HALO_SCALE,
                                 borderType=cv2.BORDER_REPLICATE)
        return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)

    def weights(self, c: np.ndarray, r: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per pixel at range r: transmission e^(-c r), the halo weight eta (e^(-a r) - e^(-c r))
        and the veil B_inf (1 - e^(-beta_B r)); the medium's patches scale a and beta_B with c."""
        wt = self.water
        cr = c * np.float32(r)
        t = np.exp(-cr)
        halo = wt.forward_fraction * (np.exp(-(1.0 - wt.scattering_albedo) * cr) - t)
        veil = self.veil_grey * (1.0 - np.exp(-(wt.backscatter_per_m
                                                / wt.beam_attenuation_per_m) * cr))
        return t, halo, veil

    def formed(self, radiance: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
        """Direct signal, halo and veil of a scene at one range, before the camera."""
        t, halo_w, veil = self.weights(c, r)
        return radiance * t + veil + self.halo(halo_w * radiance)

    def finish(self, image: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """The camera: lens blur, shot and read noise (noise: unit normal), quantisation, JPEG."""
        p = self.params
        if p.lens_blur_px > 0.0:
            image = cv2.GaussianBlur(image, (0, 0), p.lens_blur_px,
                                     borderType=cv2.BORDER_REPLICATE)
        sigma = np.sqrt(p.read_noise_grey ** 2 + p.shot_noise_gain * np.maximum(image, 0.0))
        out = np.clip(image + sigma * noise + 0.5, 0.0, 255.0).astype(np.uint8)
        if p.jpeg_quality > 0:
            ok, data = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, p.jpeg_quality])
            out = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE) if ok else out
        return out


def patch_field(water: Water, rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """c across the view: c (1 + patchiness n), n a smooth unit field fixed in the image."""
    n = _smooth_unit_field(rng, h, w, PATCH_SCALE * w)
    return (water.beam_attenuation_per_m * np.maximum(0.0, 1.0 + water.patchiness * n)
            ).astype(np.float32)


def degrade(scene: np.ndarray, range_m: float, water: Water, veil_grey: float,
            params: RenderParams, fx: float, rng: np.random.Generator,
            c: Optional[np.ndarray] = None) -> np.ndarray:
    """A mono8 photograph (taken in air: its grey levels are the radiance J) as the camera would
    see it through ``water`` with everything at ``range_m``: the whole model but motion. ``c``:
    the medium's patches (patch_field), drawn from ``rng`` if not given."""
    form = Formation(water, veil_grey, params, fx)
    radiance = scene.astype(np.float32)
    h, w = radiance.shape
    c = patch_field(water, rng, h, w) if c is None else c
    return form.finish(form.formed(radiance, c, range_m),
                       rng.normal(0.0, 1.0, (h, w)).astype(np.float32))


class Renderer:
    """Images of one camera (caves_sim.cameras.Camera) through one water."""

    def __init__(self, camera: Camera, sim: SimConfig, water: Water, seed: int) -> None:
        from caves_vision.tag_image import tag_box, tag_layers  # libapriltag's bitmaps
        self._tag_box, self._tag_layers = tag_box, tag_layers
        self.camera, self.water = camera, water
        self.tank_depth, self.frame_s = sim.tank.depth, 1.0 / sim.camera_rate_hz
        self.params = camera.params.render
        self.scene = self.params.scene[camera.robot.name]
        self.w, self.h = camera.vet.camera.width, camera.vet.camera.height
        self.form = Formation(water, self.scene.veil_grey, self.params, camera.vet.camera.fx)
        self.halo_px = self.form.halo_px
        rng = np.random.default_rng(seed)
        texture = cv2.GaussianBlur(rng.normal(0.0, 1.0, (self.h, self.w)).astype(np.float32),
                                   (0, 0), 6.0)
        texture *= self.scene.texture_grey / max(float(texture.std()), 1e-9)
        self.radiance = np.clip(self.scene.background_grey + texture, 0.0, 255.0)   # J, background
        self.c_map = patch_field(water, rng, self.h, self.w)
        self.noise = [rng.normal(0.0, 1.0, (self.h, self.w)).astype(np.float32)
                      for _ in range(NOISE_BANK)]
        self._bank: List[np.ndarray] = []      # finished frames without the tag
        # the background formed: direct signal and veil, its halo, the halo's source
        self._direct = self._halo = self._halo_source = np.zeros(0, np.float32)
        self._bank_range = -1.0
        self._frame = 0
        self._last: Optional[np.ndarray] = None   # the tag's corners in the last frame

    def _background(self, range_m: float) -> None:
        if self._bank and abs(range_m - self._bank_range) <= \
                BACKGROUND_TOLERANCE * self._bank_range:
            return
        t, halo_w, veil = self.form.weights(self.c_map, range_m)
        self._halo_source = halo_w * self.radiance
        self._direct = self.radiance * t + veil
        self._halo = self.form.halo(self._halo_source)
        self._bank = [self.form.finish(self._direct + self._halo, n) for n in self.noise]
        self._bank_range = range_m

    def background(self, range_m: float) -> np.ndarray:
        """A finished frame without the tag (the next of the bank)."""
        self._background(range_m)
        return self._bank[self._frame % NOISE_BANK]

    # --- one frame -----------------------------------------------------------------------------
    def render(self, view: View, dropped: bool) -> np.ndarray:
        r_bg = background_range(view, self.tank_depth)
        image = self.background(r_bg).copy()
        noise = self.noise[self._frame % NOISE_BANK]
        self._frame += 1
        corners = view.corners
        motion = np.zeros(2)
        if corners is not None and self._last is not None:
            motion = (corners - self._last).mean(axis=0)
        self._last = None if corners is None else corners.copy()
        if dropped:
            return cv2.addWeighted(image, 0.02, image, 0.0, GLARE_GREY)
        if corners is None or not view.facing:
            return image
        size = np.array([self.w, self.h])
        if not np.all((corners > -size) & (corners < 2 * size)):
            return image
        tid = self.camera.target.tag_id
        points = [(float(x), float(y)) for x, y in corners]
        tx0, ty0, tx1, ty1 = self._tag_box(tid, points, self.w, self.h)
        if tx1 <= tx0 or ty1 <= ty0:
            return image
        streak = motion * (self.params.exposure_s / self.frame_s)
        near = 3.0 * self.params.lens_blur_px + float(np.hypot(*streak)) + 2.0
        x0, x1 = _aligned(tx0 - near, tx1 + near, self.w)
        y0, y1 = _aligned(ty0 - near, ty1 + near, self.h)
        value, cover = self._tag_layers(tid, points, (tx0, ty0, tx1, ty1), RENDER_SUPERSAMPLE)
        s = self.scene
        tag = (slice(ty0, ty1), slice(tx0, tx1))
        # the tag's premultiplied radiance, through the water at the tag's range
        radiance = cover * s.tag_black_grey + value * (s.tag_white_grey - s.tag_black_grey)
        t, halo_w, veil = self.form.weights(self.c_map[tag], view.range_m)
        # the halo of the tag's difference from the background, over HALO_MARGIN widths around
        far = HALO_MARGIN * self.halo_px
        hx0, hx1 = _aligned(min(x0, tx0 - far), max(x1, tx1 + far), self.w)
        hy0, hy1 = _aligned(min(y0, ty0 - far), max(y1, ty1 + far), self.h)
        diff = np.zeros((hy1 - hy0, hx1 - hx0), np.float32)
        diff[ty0 - hy0:ty1 - hy0, tx0 - hx0:tx1 - hx0] = \
            halo_w * radiance - cover * self._halo_source[tag]
        halo = self.form.halo(diff)
        # far from the tag the halo is smooth and faint: added to the finished background there
        ring = image[hy0:hy1, hx0:hx1]
        ring[...] = np.clip(ring + halo + 0.5, 0.0, 255.0).astype(np.uint8)
        # near it, the whole formation: coverage-weighted radiances, each through its range
        formed = self._direct[y0:y1, x0:x1].copy()
        inner = (slice(ty0 - y0, ty1 - y0), slice(tx0 - x0, tx1 - x0))
        formed[inner] = radiance * t + cover * veil + (1.0 - cover) * formed[inner]
        formed += self._halo[y0:y1, x0:x1] + halo[y0 - hy0:y1 - hy0, x0 - hx0:x1 - hx0]
        image[y0:y1, x0:x1] = self.form.finish(self._motion_blur(formed, streak),
                                           noise[y0:y1, x0:x1])
        return image

    @staticmethod
    def _motion_blur(image: np.ndarray, d: np.ndarray) -> np.ndarray:
        """A line kernel along the streak d (px): the image's motion during the exposure."""
        length = float(np.hypot(*d))
        if length < 0.5:
            return image
        n = int(math.ceil(length)) * 2 + 1
        kernel = np.zeros((n, n), np.float32)
        c = n // 2
        cv2.line(kernel, (int(round(c - d[0] / 2)), int(round(c - d[1] / 2))),
                 (int(round(c + d[0] / 2)), int(round(c + d[1] / 2))), 1.0, 1, cv2.LINE_AA)
        kernel /= kernel.sum()
        return cv2.filter2D(image, -1, kernel, borderType=cv2.BORDER_REPLICATE)
