"""The robots' tag detector (the C++ core, all its stages) without ROS, through ctypes: for the
simulator's render path, `caves detect` and the tests. Its parameters are config/detector.yaml's,
read here as the nodelet reads them (the nodelet-only diagnostics keys aside)."""
import ctypes
import functools
import sys
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np

from caves_common.native import load_library
from caves_common.validation import ConfigError, brief, load_yaml

NODELET_ONLY = ("diagnostics_min_rate_hz", "diagnostics_max_rate_hz")
CAPACITY = 64


@dataclass(frozen=True)
class Found:
    id: int
    corners: List[Tuple[float, float]]   # a, b, c, d, pixel-centre coordinates
    decision_margin: float
    hamming: int


@functools.lru_cache(maxsize=None)
def _library() -> ctypes.CDLL:
    lib = load_library("caves_vision_c", "caves_vision")
    strings = ctypes.POINTER(ctypes.c_char_p)
    lib.caves_detector_create.argtypes = [strings, strings, ctypes.c_int, ctypes.c_char_p,
                                          ctypes.c_int]
    lib.caves_detector_create.restype = ctypes.c_void_p
    lib.caves_detector_destroy.argtypes = [ctypes.c_void_p]
    lib.caves_detector_reset.argtypes = [ctypes.c_void_p]
    lib.caves_detector_detect.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                                          ctypes.c_int, ctypes.c_int, ctypes.c_int,
                                          ctypes.POINTER(ctypes.c_double), ctypes.c_int]
    lib.caves_detector_detect.restype = ctypes.c_int
    lib.caves_detector_stride.restype = ctypes.c_int
    lib.caves_detector_full_frame.argtypes = [ctypes.c_void_p]
    lib.caves_detector_full_frame.restype = ctypes.c_int
    return lib


def _text(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if key == "id_whitelist":
        if not isinstance(value, list) or not all(
                isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise ConfigError("id_whitelist: expected a list of integers, got %s" % brief(value))
        return ",".join(str(v) for v in value)
    if not isinstance(value, (int, float, str)):
        raise ConfigError("%s: expected a scalar, got %s" % (key, brief(value)))
    return str(value)


def load_params(path: str) -> Dict[str, str]:
    """config/detector.yaml as the core's (key, text) pairs."""
    tree = load_yaml(path, "detector configuration")
    if not isinstance(tree, Mapping):
        raise ConfigError("%s: expected a mapping of detector parameters" % path)
    return {str(k): _text(str(k), v) for k, v in tree.items() if k not in NODELET_ONLY}


def stock(params: Mapping[str, str]) -> Dict[str, str]:
    """``params`` at libapriltag's own settings: its contrast floor (min white-black 5), no
    decision-margin floor, neither the low-contrast stage nor tracking or acquisition by the code
    (the window tracking stays, as the robots')."""
    return dict(params, min_white_black_diff="5", min_decision_margin="0", low_contrast="false",
                code_tracking="false", code_acquisition="false")


class Detector:
    """One TagDetectorCore (tracking state included); ConfigError if a parameter is refused."""

    def __init__(self, params: Mapping[str, str]) -> None:
        self._lib = _library()
        keys = [k.encode() for k in params]
        values = [v.encode() for v in params.values()]
        error = ctypes.create_string_buffer(512)
        self._handle = self._lib.caves_detector_create(
            (ctypes.c_char_p * len(keys))(*keys), (ctypes.c_char_p * len(values))(*values),
            len(keys), error, len(error))
        if not self._handle:
            raise ConfigError("detector: invalid parameter %s" % error.value.decode())
        self._stride = self._lib.caves_detector_stride()
        self._out = (ctypes.c_double * (CAPACITY * self._stride))()
        self.full_frame = False   # the last frame was searched whole

    def __del__(self) -> None:
        handle, self._handle = getattr(self, "_handle", None), None
        if handle:
            self._lib.caves_detector_destroy(handle)

    def reset(self) -> None:
        self._lib.caves_detector_reset(self._handle)

    def detect(self, image: np.ndarray, wanted_out_of_view: bool = False) -> List[Found]:
        """``wanted_out_of_view``: no pixel of a wanted tag's black square is in ``image`` (a
        simulator's ground truth): the frame's full-frame searches are not run, nor the mean's
        while every frame in the mean was so told (TagDetectorCore::detect)."""
        if image.dtype != np.uint8 or image.ndim != 2:
            raise ValueError("detect: expected a mono8 image, got %s %s" % (image.dtype,
                                                                             image.shape))
        image = np.ascontiguousarray(image) if image.strides[1] != 1 else image
        n = self._lib.caves_detector_detect(self._handle, image.ctypes.data, image.shape[1],
                                            image.shape[0], image.strides[0],
                                            int(wanted_out_of_view), self._out, CAPACITY)
        rows = np.ctypeslib.as_array(self._out)[:min(n, CAPACITY) * self._stride].reshape(
            -1, self._stride)
        self.full_frame = bool(self._lib.caves_detector_full_frame(self._handle))
        return [Found(int(r[0]), [(float(r[1 + 2 * k]), float(r[2 + 2 * k])) for k in range(4)],
                      float(r[9]), int(r[10])) for r in rows]


def main(argv: Optional[List[str]] = None) -> int:
    """python -m caves_vision.detector FILE: the file's parameters as caves_detect's arguments,
    one per line (--param, KEY=VALUE, ...), or one line of error and exit status 2."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m caves_vision.detector DETECTOR.yaml", file=sys.stderr)
        return 2
    try:
        params = load_params(args[0])
        Detector(params)   # refused here, naming the parameter, as the nodelet would
    except (ConfigError, OSError) as error:
        print("caves detect: %s" % error, file=sys.stderr)
        return 2
    for key, value in params.items():
        print("--param\n%s=%s" % (key, value))
    return 0


if __name__ == "__main__":
    sys.exit(main())
