"""Where a package's shared files are (caves_bringup's launch/ and config/, caves_msgs's msg/):
the package's own directory in the source tree (a devel space runs the sources), or
share/PACKAGE of the install space this module was installed into (`make install`)."""
from pathlib import Path

_HERE = Path(__file__).resolve()
# src/caves_common/src/caves_common/paths.py -> src/; PREFIX/lib/python3/dist-packages/caves_common/
# paths.py -> PREFIX/share/
_CANDIDATES = (_HERE.parents[3], _HERE.parents[4] / "share")


def package_dir(package: str) -> Path:
    """The directory holding ``package``'s package.xml; FileNotFoundError naming where it
    looked."""
    for base in _CANDIDATES:
        if (base / package / "package.xml").is_file():
            return base / package
    raise FileNotFoundError("%s: no package.xml in %s" % (
        package, " or ".join(str(base / package) for base in _CANDIDATES)))


def config_file(*parts: str) -> Path:
    """A file of caves_bringup's config/ (vet.yaml, sim.yaml, scenarios/NAME.yaml, ...)."""
    return package_dir("caves_bringup").joinpath("config", *parts)


def launch_file(name: str) -> Path:
    """One of caves_bringup's launch files (auv.launch, sim.launch, ...)."""
    return package_dir("caves_bringup") / "launch" / name
