"""Tag images for tests and the simulator: libapriltag's own bitmap (apriltag_to_image, through
ctypes), warped so that the black square's corners a, b, c, d land on given pixels.

Pixel coordinates use the centre of the top-left pixel as (0, 0), as caves_msgs does. Drawing is
supersampled (a warp of the bitmap enlarged BITMAP_SCALE times, then area downsampling),
so edges are antialiased and the corners are where they were asked to be.
"""
import ctypes
import ctypes.util
import functools
from typing import Sequence, Tuple

import cv2
import numpy as np

SUPERSAMPLE = 4
BITMAP_SCALE = 32   # texels per cell: corners placed to 1/32 of a cell


class _ImageU8(ctypes.Structure):
    _fields_ = [("width", ctypes.c_int32), ("height", ctypes.c_int32),
                ("stride", ctypes.c_int32), ("buf", ctypes.POINTER(ctypes.c_uint8))]


class _Family(ctypes.Structure):
    _fields_ = [("ncodes", ctypes.c_uint32), ("codes", ctypes.POINTER(ctypes.c_uint64)),
                ("width_at_border", ctypes.c_int), ("total_width", ctypes.c_int)]


@functools.lru_cache(maxsize=None)
def _library() -> ctypes.CDLL:
    path = ctypes.util.find_library("apriltag")
    if path is None:
        raise RuntimeError("libapriltag not found (Debian package libapriltag-dev)")
    lib = ctypes.CDLL(path)
    lib.tag36h11_create.restype = ctypes.POINTER(_Family)
    lib.apriltag_to_image.restype = ctypes.POINTER(_ImageU8)
    lib.apriltag_to_image.argtypes = [ctypes.POINTER(_Family), ctypes.c_int]
    return lib


@functools.lru_cache(maxsize=64)
def tag_bitmap(tag_id: int) -> Tuple[np.ndarray, int]:
    """tag36h11 ``tag_id`` as libapriltag draws it (white border included), and the border width."""
    lib = _library()
    family = lib.tag36h11_create()
    if not 0 <= tag_id < family.contents.ncodes:
        raise ValueError("tag36h11 has ids 0..%d, got %d" % (family.contents.ncodes - 1, tag_id))
    image = lib.apriltag_to_image(family, tag_id).contents
    bitmap = np.ctypeslib.as_array(image.buf,
                                   shape=(image.height, image.stride))[:, :image.width].copy()
    border = (family.contents.total_width - family.contents.width_at_border) // 2
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.free(image.buf)     # plain calloc memory (3.3 exports no image_u8_destroy)
    lib.tag36h11_destroy(family)
    return bitmap, border


@functools.lru_cache(maxsize=64)
def _layers(tag_id: int) -> np.ndarray:
    """The bitmap enlarged BITMAP_SCALE times, with a coverage channel."""
    bitmap, _ = tag_bitmap(tag_id)
    big = np.kron(bitmap, np.ones((BITMAP_SCALE, BITMAP_SCALE), np.uint8))
    return np.dstack([big, np.full_like(big, 255)])


def tag_homography(tag_id: int, corners: Sequence[Tuple[float, float]],
                   scale: float = 1.0, texels: int = 1) -> np.ndarray:
    """Homography from the bitmap (``texels`` per cell) to an image (``scale`` times finer)
    putting the black square's corners a, b, c, d on ``corners``."""
    bitmap, border = tag_bitmap(tag_id)
    lo, hi = border * texels - 0.5, (bitmap.shape[1] - border) * texels - 0.5
    src = np.array([[lo, lo], [hi, lo], [hi, hi], [lo, hi]], dtype=np.float32)
    dst = (np.array(corners, dtype=np.float32) + 0.5) * scale - 0.5
    return cv2.getPerspectiveTransform(src, dst)


def tag_box(tag_id: int, corners: Sequence[Tuple[float, float]], width: int, height: int
            ) -> Tuple[int, int, int, int]:
    """x0, y0, x1, y1 (exclusive) of the pixels the tag with its white border may touch, clipped
    to the image (empty if x1 <= x0 or y1 <= y0)."""
    bitmap, _ = tag_bitmap(tag_id)
    pts = np.array(corners, dtype=np.float32)
    centre = pts.mean(axis=0)
    outer = centre + (pts - centre) * (bitmap.shape[0] / (bitmap.shape[0] - 2.0)) * 1.1
    x0, y0 = np.maximum(np.floor(outer.min(axis=0)).astype(int) - 2, 0)
    x1, y1 = np.minimum(np.ceil(outer.max(axis=0)).astype(int) + 3, [width, height])
    return int(x0), int(y0), int(x1), int(y1)


def tag_layers(tag_id: int, corners: Sequence[Tuple[float, float]],
               box: Tuple[int, int, int, int], supersample: int = SUPERSAMPLE
               ) -> Tuple[np.ndarray, np.ndarray]:
    """Over ``box`` (x0, y0, x1, y1): the tag's reflectance (0 black, 1 white) premultiplied by
    its coverage, and the coverage (0..1), float32: a pixel is coverage * tag + (1 - coverage) *
    background."""
    x0, y0, x1, y1 = box
    k = supersample
    big = np.zeros(((y1 - y0) * k, (x1 - x0) * k, 2), np.uint8)
    local = [(x - x0, y - y0) for x, y in corners]
    cv2.warpPerspective(_layers(tag_id), tag_homography(tag_id, local, k, BITMAP_SCALE),
                        (big.shape[1], big.shape[0]), big, flags=cv2.INTER_NEAREST,
                        borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    small = cv2.resize(big, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    out = small.astype(np.float32) * (1.0 / 255.0)
    return out[:, :, 0], out[:, :, 1]


def draw_tag(image: np.ndarray, tag_id: int, corners: Sequence[Tuple[float, float]]) -> None:
    """Draws the tag into the mono8 ``image`` in place, within the tag's bounding box only."""
    h, w = image.shape
    box = tag_box(tag_id, corners, w, h)
    x0, y0, x1, y1 = box
    if x1 <= x0 or y1 <= y0:
        return
    value, cover = tag_layers(tag_id, corners, box)
    patch = image[y0:y1, x0:x1].astype(np.float32)
    image[y0:y1, x0:x1] = np.clip(255.0 * value + (1.0 - cover) * patch + 0.5, 0, 255
                                  ).astype(np.uint8)
