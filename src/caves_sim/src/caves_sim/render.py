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
the halo of the tag's difference from the background is added over 2.5 halo widths around the
tag (the rest is < 1 %); outside the crop that smooth, faint term is added to the finished pixels
(its noise and compression are neglected there). The tag's coverage: 2x2 samples per pixel.

The per-pixel arithmetic is C++ (src/render.cpp, through ctypes; this module keeps the bank and
the frame's bookkeeping): a campaign forms two cameras' crops every frame.
"""
import ctypes
import functools
from typing import List, Optional, Tuple

import cv2
import numpy as np

from caves_common.native import load_library
from caves_common.validation import ConfigError
from caves_sim.cameras import Camera, View
from caves_sim.medium import draw_fields, patch_field
from caves_sim.sim_config import RenderParams, SimConfig
from caves_sim.water import Water

NOISE_BANK = 8
JPEG_BLOCK = 8                # the crop is cut along MJPEG's 8x8 blocks: the frame is whole blocks
BACKGROUND_TOLERANCE = 0.02   # relative change of the background's range
GLARE_GREY = 245.0            # a dropped frame: glare, 2 % of the contrast left
MIN_RANGE_M, MAX_RANGE_M = 0.05, 20.0


class _Formation(ctypes.Structure):
    """caves_formation of include/caves_sim/render.h."""
    _fields_ = [(name, ctypes.c_double) for name in (
        "forward_fraction", "absorption_ratio", "backscatter_ratio", "veil_grey", "halo_px",
        "lens_blur_px", "read_noise_grey", "shot_noise_gain")] + [("jpeg_quality", ctypes.c_int)]


class _Background(ctypes.Structure):
    """caves_background of include/caves_sim/render.h."""
    _fields_ = [("width", ctypes.c_int), ("height", ctypes.c_int)] + [
        (name, ctypes.c_void_p) for name in ("c", "direct", "halo", "halo_source", "noise")]


@functools.lru_cache(maxsize=None)
def _library() -> ctypes.CDLL:
    lib = load_library("caves_sim_render", "caves_sim")
    form, p, n = ctypes.POINTER(_Formation), ctypes.c_void_p, ctypes.c_int
    lib.caves_render_weights.argtypes = [form, p, n, ctypes.c_double, p, p, p]
    lib.caves_render_halo.argtypes = [form, p, n, n, p]
    lib.caves_render_finish.argtypes = [form, p, p, n, n, p]
    lib.caves_render_tag.argtypes = [form, ctypes.POINTER(_Background), p, n, n,
                                     ctypes.POINTER(ctypes.c_double * 8), ctypes.c_double,
                                     ctypes.c_double, ctypes.c_double,
                                     ctypes.POINTER(ctypes.c_double * 2), p]
    for name in ("weights", "halo", "finish", "tag"):
        getattr(lib, "caves_render_" + name).restype = None
    lib.caves_render_reach.argtypes = [form, ctypes.POINTER(ctypes.c_double * 2)]
    lib.caves_render_reach.restype = ctypes.c_double
    return lib


def _dense(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def background_range(view: View, tank_depth: float) -> float:
    """Along the optical axis to the surface (looking up) or the floor (looking down)."""
    if view.axis_z > 0.1:
        r = -view.camera_z / view.axis_z
    elif view.axis_z < -0.1:
        r = (tank_depth + view.camera_z) / -view.axis_z
    else:
        r = MAX_RANGE_M
    return min(MAX_RANGE_M, max(MIN_RANGE_M, r))


class Formation:
    """caves_sim.water's image formation for one camera and one direction of view."""

    def __init__(self, water: Water, veil_grey: float, params: RenderParams, fx: float) -> None:
        self.water, self.veil_grey, self.params = water, veil_grey, params
        self.halo_px = fx * water.halo_rad
        self.native = _Formation(
            water.forward_fraction, 1.0 - water.scattering_albedo,
            water.backscatter_per_m / water.beam_attenuation_per_m, veil_grey, self.halo_px,
            params.lens_blur_px, params.read_noise_grey, params.shot_noise_gain,
            params.jpeg_quality)
        self._lib = _library()

    def halo(self, source: np.ndarray) -> np.ndarray:
        """G_halo * source, blurred on cells of up to 8 x 8 px (the halo is smooth)."""
        source = _dense(source)
        out = np.empty_like(source)
        self._lib.caves_render_halo(self.native, source.ctypes.data, source.shape[1],
                                    source.shape[0], out.ctypes.data)
        return out

    def weights(self, c: np.ndarray, r: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per pixel at range r: transmission e^(-c r), the halo weight eta (e^(-a r) - e^(-c r))
        and the veil B_inf (1 - e^(-beta_B r)); the medium's patches scale a and beta_B with c."""
        c = _dense(c)
        out = [np.empty_like(c) for _ in range(3)]
        self._lib.caves_render_weights(self.native, c.ctypes.data, c.size, r,
                                       *(o.ctypes.data for o in out))
        return out[0], out[1], out[2]

    def formed(self, radiance: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
        """Direct signal, halo and veil of a scene at one range, before the camera."""
        t, halo_w, veil = self.weights(c, r)
        return radiance * t + veil + self.halo(halo_w * radiance)

    def finish(self, image: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """The camera: lens blur, shot and read noise (noise: unit normal), quantisation, JPEG."""
        image, noise = _dense(image), _dense(noise)
        out = np.empty(image.shape, np.uint8)
        self._lib.caves_render_finish(self.native, image.ctypes.data, noise.ctypes.data,
                                      image.shape[1], image.shape[0], out.ctypes.data)
        return out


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
        from caves_vision.tag_image import tag_bitmap  # libapriltag's bitmaps
        bitmap, self._border = tag_bitmap(camera.target.tag_id)
        self._bitmap = np.ascontiguousarray(bitmap)
        self.camera, self.water = camera, water
        self.tank_depth, self.frame_s = sim.tank.depth, 1.0 / sim.camera_rate_hz
        self.params = camera.params.render
        self.scene = self.params.scene[camera.robot.name]
        self.w, self.h = camera.vet.camera.width, camera.vet.camera.height
        self._size = np.array([self.w, self.h])
        if self.w % JPEG_BLOCK or self.h % JPEG_BLOCK:
            raise ConfigError("render mode: the camera's width and height must be multiples of "
                              "%d (MJPEG's blocks), got %dx%d" % (JPEG_BLOCK, self.w, self.h))
        self.form = Formation(water, self.scene.veil_grey, self.params, camera.vet.camera.fx)
        texture_noise, c_map, rng = draw_fields(water, seed, self.h, self.w)
        texture = cv2.GaussianBlur(texture_noise, (0, 0), 6.0)
        texture *= self.scene.texture_grey / max(float(texture.std()), 1e-9)
        self.radiance = _dense(np.clip(self.scene.background_grey + texture, 0.0, 255.0))  # J
        self.c_map = _dense(c_map)
        self.noise = [rng.normal(0.0, 1.0, (self.h, self.w)).astype(np.float32)
                      for _ in range(NOISE_BANK)]
        self._bank: List[np.ndarray] = []      # finished frames without the tag
        # the background formed: direct signal and veil, its halo, the halo's source
        self._direct = self._halo = self._halo_source = np.zeros(0, np.float32)
        self._native_background = _Background()   # their addresses for render.cpp
        self._bank_range = -1.0
        self._frame = 0
        self._last: Optional[np.ndarray] = None   # the tag's corners in the last frame
        self.tag_in_image = False   # the last frame may hold a pixel of the tag's black square

    def _background(self, range_m: float) -> None:
        if self._bank and abs(range_m - self._bank_range) <= \
                BACKGROUND_TOLERANCE * self._bank_range:
            return
        t, halo_w, veil = self.form.weights(self.c_map, range_m)
        self._halo_source = _dense(halo_w * self.radiance)
        self._direct = _dense(self.radiance * t + veil)
        self._halo = self.form.halo(self._halo_source)
        self._bank = [self.form.finish(self._direct + self._halo, n) for n in self.noise]
        self._bank_range = range_m
        self._native_background = _Background(self.w, self.h, *(a.ctypes.data for a in (
            self.c_map, self._direct, self._halo, self._halo_source)), None)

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
            motion = np.add.reduce(corners - self._last) / len(corners)   # the corners' mean
        self._last = None if corners is None else corners.copy()
        self.tag_in_image = False
        if dropped:
            return cv2.addWeighted(image, 0.02, image, 0.0, GLARE_GREY)
        if corners is None or not view.facing:
            return image
        if not ((corners > -self._size) & (corners < 2 * self._size)).all():
            return image
        streak = (ctypes.c_double * 2)(*(motion * (self.params.exposure_s / self.frame_s)))
        # the black square's box, widened as render.cpp forms its crop, against the image's
        lib = _library()
        reach = lib.caves_render_reach(self.form.native, streak)
        self.tag_in_image = bool((corners.max(axis=0) + reach >= 0).all() and
                                 (corners.min(axis=0) - reach < self._size).all())
        s, bg = self.scene, self._native_background
        bg.noise = noise.ctypes.data
        lib.caves_render_tag(
            self.form.native, bg, self._bitmap.ctypes.data, self._bitmap.shape[0], self._border,
            (ctypes.c_double * 8)(*corners.ravel()), s.tag_black_grey, s.tag_white_grey,
            view.range_m, streak, image.ctypes.data)
        return image
