"""Depth from the pressure sensor, calibrated at the surface.

    z = -(p - p_surface) * 100 / (rho * g)        [p in hPa, z in m, up positive: z < 0 under water]

p_surface is given, or the mean of the first samples after start (the robot must then be at the
surface, sensor just under it). rho: the water's density (config/bridge.yaml), g: standard
gravity (caves_common.physics).
"""
from typing import List, Optional

from caves_common.limits import (
    MAX_ABOVE_SURFACE_M,
    MAX_DEPTH_M,
    MAX_PRESSURE_HPA,
    MIN_PRESSURE_HPA,
    within,
)
from caves_common.physics import STANDARD_GRAVITY as G

STANDARD_ATMOSPHERE_HPA = 1013.25   # ISO 2533 sea-level pressure: a surface that is not measured
# kg/m^3, fresh water at 25 C (a pond; sea water 1025): config/bridge.yaml's water_density_kg_m3,
# and the water the fake autopilots' pressure sensors are in, so that the bridge reads their
# depth back exactly (a test holds the two equal)
POND_WATER_DENSITY = 997.0
PA_PER_HPA = 100.0


class DepthFromPressure:
    def __init__(self, water_density: float, surface_hpa: Optional[float] = None,
                 calibration_samples: int = 20) -> None:
        if not (water_density > 0.0) or calibration_samples < 1:
            raise ValueError("water density must be > 0 and calibration samples >= 1")
        self.density = water_density
        self.surface_hpa = surface_hpa
        self.calibration_samples = calibration_samples
        self._samples: List[float] = []
        self.rejected = 0

    @property
    def calibrated(self) -> bool:
        return self.surface_hpa is not None

    def depth(self, pressure_hpa: float) -> Optional[float]:
        """World z of the sensor for one absolute pressure; None while calibrating or for a
        reading no sensor gives, which is counted: not finite, outside the absolute range a
        sensor in a pond can read (caves_common.limits), or, once calibrated, a depth below
        MAX_DEPTH_M or more than MAX_ABOVE_SURFACE_M above the surface."""
        if not within(pressure_hpa, MIN_PRESSURE_HPA, MAX_PRESSURE_HPA):
            self.rejected += 1
            return None
        if self.surface_hpa is None:
            self._samples.append(pressure_hpa)
            if len(self._samples) < self.calibration_samples:
                return None
            self.surface_hpa = sum(self._samples) / len(self._samples)
        z = -(pressure_hpa - self.surface_hpa) * PA_PER_HPA / (self.density * G)
        if not within(z, -MAX_DEPTH_M, MAX_ABOVE_SURFACE_M):
            self.rejected += 1
            return None
        return z

    def pressure(self, z: float) -> float:
        """The inverse, for the fake vehicle: absolute pressure in hPa at world z."""
        assert self.surface_hpa is not None
        return self.surface_hpa - z * self.density * G / PA_PER_HPA
