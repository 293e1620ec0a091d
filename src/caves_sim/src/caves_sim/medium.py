"""The fields a camera's seed draws for the render mode (caves_sim.render): the background's
texture noise and the patchy medium, c across the view (docs/simulation.md, "Water"). One home
for their order of drawing, so that the geometric mode (caves_sim.cameras) reads the same medium
as the render mode would for the same seed: a tag is detected at the optical depth of the patch
it is seen through, in both modes.
"""
import math
from typing import Tuple

import cv2
import numpy as np

from caves_sim.water import Water

PATCH_SCALE = 0.2             # the patchy medium's blobs: this fraction of the image width
FIELD_SHRINK_SIGMAS = 32.0    # a smooth field is blurred on cells that keep sigma >= 32 cells


def smooth_unit_field(rng: np.random.Generator, h: int, w: int, sigma: float) -> np.ndarray:
    """White noise blurred by G_sigma (sigma px), to zero mean and unit spread. A field that smooth
    is blurred at 1/s of the resolution, s the largest power of two <= sigma / FIELD_SHRINK_SIGMAS:
    the noise is averaged over s x s cells (a box of variance s^2 / 12 px^2), blurred by the rest,
    sqrt(sigma^2 - s^2 / 12) / s cells, and enlarged; the full-resolution blur of the same noise
    within 2e-4 in correlation at a 15th of its cost (sigma 128 px: 1025 taps per pixel). The
    border mirrors the edge pixel too (BORDER_REFLECT): its period, twice the side, is the same at
    both resolutions, so a kernel wider than the image folds back alike."""
    noise = rng.normal(0.0, 1.0, (h, w)).astype(np.float32)
    s = 1
    while 2 * s <= sigma / FIELD_SHRINK_SIGMAS and min(h, w) >= 2 * s * FIELD_SHRINK_SIGMAS:
        s *= 2
    if s == 1:
        field = cv2.GaussianBlur(noise, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    else:
        small = cv2.resize(noise, (max(1, w // s), max(1, h // s)), interpolation=cv2.INTER_AREA)
        small = cv2.GaussianBlur(small, (0, 0), math.sqrt(sigma * sigma - s * s / 12.0) / s,
                                 borderType=cv2.BORDER_REFLECT)
        field = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    return (field - field.mean()) / max(float(field.std()), 1e-9)


def patch_field(water: Water, rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """c across the view: c (1 + patchiness n), n a smooth unit field fixed in the image."""
    n = smooth_unit_field(rng, h, w, PATCH_SCALE * w)
    return (water.beam_attenuation_per_m * np.maximum(0.0, 1.0 + water.patchiness * n)
            ).astype(np.float32)


def draw_fields(water: Water, seed: int, h: int, w: int
                ) -> Tuple[np.ndarray, np.ndarray, np.random.Generator]:
    """A camera's seed: the background's texture noise (unit normal, float32, h x w, before its
    blur), the medium's c (patch_field) and the generator, which the noise bank draws on from."""
    rng = np.random.default_rng(seed)
    texture_noise = rng.normal(0.0, 1.0, (h, w)).astype(np.float32)
    return texture_noise, patch_field(water, rng, h, w), rng
