"""The workspace's C++ libraries for ctypes, found as catkin's devel or install space sets them."""
import ctypes
import os


def load_library(name: str, package: str) -> ctypes.CDLL:
    """lib``name``.so: on LD_LIBRARY_PATH (devel/setup.bash sets it) or in a CMAKE_PREFIX_PATH
    entry's lib/; ImportError naming ``package`` if it is not built."""
    filename = "lib%s.so" % name
    candidates = [filename] + [os.path.join(prefix, "lib", filename)
                               for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(
                                   os.pathsep) if prefix]
    for candidate in candidates:
        try:
            return ctypes.CDLL(candidate)
        except OSError:
            continue
    raise ImportError("%s: %s not found: build the workspace (make setup) and source "
                      "devel/setup.bash" % (package, filename))
