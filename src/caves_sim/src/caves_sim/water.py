"""Water: the optical properties between a camera and what it sees (docs/simulation.md, "Water").

One wideband channel of Akkaynak & Treibitz's revised model (CVPR 2018, eq. 1-3), with forward
scattering as a halo (Jaffe, IEEE J. Oceanic Eng. 15(2), 1990):

    I(x) = J(x) e^(-c r)                                      direct signal
         + eta (e^(-a r) - e^(-c r)) (G_halo * J)(x)           forward scatter (a halo)
         + B_inf (1 - e^(-beta_B r))                          backscatter (the veil)

at the range r of what pixel x sees; c is the beam attenuation, a = (1 - omega_0) c the
absorption, eta the part of the scattered light that stays in the forward lobe, G_halo a Gaussian
of `halo_rad` (angle) and beta_B the backscatter coefficient (A&T: not c in general; c by default).
A patchy medium scales c across the view by (1 + patchiness * n(x)) with n a smooth unit field.
"""
import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping

from caves_common.validation import ConfigError, brief, mapping, number

# Sighting (Secchi-like) range of a black target: c * r = 4.8 (Zaneveld & Pegau, Opt. Express
# 11(23), 2003: 4.8 +- 0.25 for the horizontal visibility of a black disk).
SIGHTING_CONSTANT = 4.8

OPTIONAL = ("scattering_albedo", "backscatter_per_m", "forward_fraction", "halo_rad", "patchiness")
# Defaults: Petzold's turbid-harbour water (Mobley, Light and Water, 1994, Table 3.10: a 0.366,
# b 1.824, c 2.190 per metre, so omega_0 = 0.83); half of its scattering within ~6 deg (Petzold
# 1972, the forward lobe): eta 0.5 and a halo of ~3 deg (0.05 rad) standard deviation.
DEFAULTS = {"scattering_albedo": 0.8, "forward_fraction": 0.5, "halo_rad": 0.05,
            "patchiness": 0.15}


@dataclass(frozen=True)
class Water:
    name: str
    beam_attenuation_per_m: float   # c
    scattering_albedo: float        # omega_0 = b / c
    backscatter_per_m: float        # beta_B
    forward_fraction: float         # eta
    halo_rad: float                 # standard deviation of the forward-scatter halo
    patchiness: float               # relative standard deviation of c across the view

    @property
    def sighting_range_m(self) -> float:
        return SIGHTING_CONSTANT / self.beam_attenuation_per_m

    @property
    def absorption_per_m(self) -> float:
        return (1.0 - self.scattering_albedo) * self.beam_attenuation_per_m

    def transmission(self, range_m: float) -> float:
        """e^(-c r): the part of the direct signal left at this range."""
        return math.exp(-self.beam_attenuation_per_m * range_m)

    def halo_weight(self, range_m: float) -> float:
        """eta (e^(-a r) - e^(-c r)): light scattered forward that still reaches the camera."""
        return self.forward_fraction * (math.exp(-self.absorption_per_m * range_m)
                                        - self.transmission(range_m))

    def veil(self, range_m: float, veil_grey: float) -> float:
        """B_inf (1 - e^(-beta_B r))."""
        return veil_grey * (1.0 - math.exp(-self.backscatter_per_m * range_m))


def parse_water(node: Any, path: str, name: str = "") -> Water:
    """A mapping with beam_attenuation_per_m and any of OPTIONAL; unknown keys are refused."""
    node = mapping(node, path, ("beam_attenuation_per_m",), OPTIONAL)
    c = number(node, "beam_attenuation_per_m", path, positive=True)
    if c > 100.0:
        raise ConfigError("%s.beam_attenuation_per_m: %g per metre leaves nothing to see beyond "
                          "5 cm (expected at most 100)" % (path, c))
    values: Dict[str, float] = {}
    for key in OPTIONAL:
        default = c if key == "backscatter_per_m" else DEFAULTS[key]
        values[key] = number(node, key, path, 0.0) if key in node else default
    for key in ("scattering_albedo", "forward_fraction"):
        if values[key] > 1.0:
            raise ConfigError("%s.%s: must be in [0, 1], got %g" % (path, key, values[key]))
    if values["halo_rad"] > 1.0:
        raise ConfigError("%s.halo_rad: must be in [0, 1] rad, got %g" % (path, values["halo_rad"]))
    if values["patchiness"] > 0.5:
        raise ConfigError("%s.patchiness: must be in [0, 0.5], got %g"
                          % (path, values["patchiness"]))
    return Water(name or "custom", c, **values)


def parse_presets(node: Any, path: str) -> Dict[str, Water]:
    if not isinstance(node, Mapping) or not node:
        raise ConfigError("%s: expected a non-empty mapping of named waters" % path)
    presets = {}
    for name, value in node.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise ConfigError("%s: preset names are identifiers, got %s" % (path, brief(name)))
        presets[name] = parse_water(value, "%s.%s" % (path, name), name)
    return presets


def resolve(choice: Any, presets: Mapping[str, Water], path: str = "water") -> Water:
    """A preset name or a mapping (parse_water)."""
    if isinstance(choice, Water):
        return choice
    if isinstance(choice, str):
        if choice not in presets:
            raise ConfigError("%s: unknown water %s (presets: %s)"
                              % (path, brief(choice), ", ".join(presets)))
        return presets[choice]
    return parse_water(choice, path)
