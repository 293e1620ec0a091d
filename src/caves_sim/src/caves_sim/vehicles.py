"""Vehicle models in Fossen's form (eq:sys_dynamic): M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau.

Frames as everywhere in CAVES (docs/frames.md): world ENU-style with z up, body forward-left-up.
nu = [u, v, w, p, q, r] in the body frame, eta = [x, y, z, phi, theta, psi] in the world frame.
M = M_RB + M_A (diagonal, the centre of gravity at the body origin; added mass as positive
magnitudes); C = C_RB + C_A in their skew-symmetric forms; D = D_lin + D_quad |nu| (positive
magnitudes); g(eta) = -(weight + buoyancy) in the body frame, buoyancy acting at r_B.
Damping and added-mass Coriolis act on the velocity relative to the water (currents).
Thrust: tau = Lambda_K u (eq:sys_inputs) is allocated to the thrusters by the pseudo-inverse of the
allocation matrix, scaled down as a whole if a thruster would exceed its limit, and summed back.
The derivative and the RK4 step are C++ (src/fossen.cpp, through ctypes): they are the simulation's
inner loop (5 RK4 steps per camera frame and vehicle): an RK4 step cost 29 us written in Python
floats and costs 1.6 us through ctypes. The Python side keeps the state and the per-frame work.
"""
import ctypes
import math
from dataclasses import dataclass
from typing import List, Sequence, Tuple

import numpy as np

from caves_common.native import load_library
from caves_common.physics import STANDARD_GRAVITY

Vec = List[float]


@dataclass(frozen=True)
class Thruster:
    position: Tuple[float, ...]   # body frame, m
    direction: Tuple[float, ...]  # unit thrust direction, body frame
    max_force: float                        # N, symmetric


@dataclass(frozen=True)
class VehicleParams:
    mass: float
    inertia: Tuple[float, ...]       # Ixx, Iyy, Izz about the CG, kg m^2
    added_mass: Tuple[float, ...]             # 6 positive magnitudes (X_u_dot ... N_r_dot)
    linear_damping: Tuple[float, ...]         # 6
    quadratic_damping: Tuple[float, ...]      # 6
    volume: float                             # m^3 (0 for a surface vehicle: no restoring)
    buoyancy_centre: Tuple[float, ...]
    thrusters: Tuple[Thruster, ...]
    lambda_k: Tuple[float, ...]               # diagonal of Lambda_K, per body axis
    dof: Tuple[bool, ...]                     # axes that move (S: x, y, yaw only)


def allocation_matrix(thrusters: Sequence[Thruster]) -> np.ndarray:
    """6 x n: column i is [f_i; r_i x f_i] of thruster i at unit thrust (eq:sys_inputs)."""
    cols = []
    for t in thrusters:
        f = np.array(t.direction, dtype=float)
        cols.append(np.concatenate([f, np.cross(np.array(t.position, dtype=float), f)]))
    return np.array(cols).T


class ThrustAllocator:
    def __init__(self, params: VehicleParams) -> None:
        self.matrix = allocation_matrix(params.thrusters)
        active = [i for i, moves in enumerate(params.dof) if moves]
        self._active = active
        self._pinv = np.linalg.pinv(self.matrix[active, :])
        self._limits = np.array([t.max_force for t in params.thrusters])
        self._lambda = np.array(params.lambda_k)

        # axis_max[i]: the largest |tau_i| the thrusters give on axis i alone (0 on axes that do
        # not move): an autopilot mixer's full input on that axis (thrust())
        self.axis_max = np.zeros(6)
        for row, axis in enumerate(active):
            forces = self._pinv[:, row]
            self.axis_max[axis] = 1.0 / np.max(np.abs(forces) / self._limits)

    def thrust(self, command: Sequence[float]) -> Tuple[Tuple[float, ...], np.ndarray]:
        """Body-frame tau (6) delivered for the command u (6), and the thruster forces."""
        return self.deliver(self._lambda * np.asarray(command, dtype=float))

    def mixed(self, inputs: Sequence[float]) -> Tuple[Tuple[float, ...], np.ndarray]:
        """What an autopilot's mixer delivers for its normalised inputs (forward, lateral,
        throttle, roll, pitch, yaw; each -1..1 of that axis's full thrust, axis_max)."""
        return self.deliver(self.axis_max * np.clip(np.asarray(inputs, dtype=float), -1.0, 1.0))

    def deliver(self, wanted: np.ndarray) -> Tuple[Tuple[float, ...], np.ndarray]:
        """Allocate the body wrench wanted to the thrusters, scaled down as a whole if one would
        exceed its limit: (tau delivered, thruster forces)."""
        forces = self._pinv @ wanted[self._active]
        excess = np.max(np.abs(forces) / self._limits)
        if excess > 1.0:
            forces = forces / excess
        return tuple(float(v) for v in self.matrix @ forces), forces


def rotation(phi: float, theta: float, psi: float) -> Tuple[Tuple[float, ...], ...]:
    """World <- body, R = Rz(psi) Ry(theta) Rx(phi), as caves_common.frames.rotation_from_rpy."""
    cr, sr, cp, sp, cy, sy = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    return ((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr))


def _mat_vec(m, v) -> Vec:
    return [m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]]


def _mat_t_vec(m, v) -> Vec:
    return [m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2]]


class _FossenParams(ctypes.Structure):
    """caves_vehicle of include/caves_sim/fossen.h."""
    _fields_ = [("mass", ctypes.c_double), ("inertia", ctypes.c_double * 3),
                ("added_mass", ctypes.c_double * 6), ("linear_damping", ctypes.c_double * 6),
                ("quadratic_damping", ctypes.c_double * 6), ("total_mass", ctypes.c_double * 6),
                ("weight", ctypes.c_double), ("buoyancy", ctypes.c_double),
                ("buoyancy_centre", ctypes.c_double * 3), ("dof", ctypes.c_int * 6)]


def _load_fossen() -> ctypes.CDLL:
    """libcaves_sim_fossen.so from the workspace."""
    lib = load_library("caves_sim_fossen", "caves_sim")
    double6, double12 = ctypes.c_double * 6, ctypes.c_double * 12
    params = ctypes.POINTER(_FossenParams)
    lib.caves_fossen_derivative.argtypes = [params, double6, double6, double6,
                                            ctypes.c_double * 3, ctypes.c_double * 3, double6,
                                            double6]
    lib.caves_fossen_derivative.restype = None
    lib.caves_fossen_rk4.argtypes = [params, ctypes.c_double, double12, double12]
    lib.caves_fossen_rk4.restype = None
    return lib


_FOSSEN = _load_fossen()


class Vehicle:
    """State (eta, nu) and its derivative; integrate() advances it with RK4.

    The arithmetic is src/fossen.cpp (the simulation's inner loop, 20 evaluations per camera
    frame and vehicle); tests/unit/caves_sim/test_vehicles.py holds it to the matrix form above."""

    def __init__(self, params: VehicleParams, eta: Sequence[float], water_density: float) -> None:
        """water_density: kg/m^3 of the water it floats in (its buoyancy rho g V)."""
        self.p = params
        self.eta: Vec = [float(v) for v in eta]
        self.nu: Vec = [0.0] * 6
        rb = (params.mass,) * 3 + tuple(params.inertia)
        d6 = ctypes.c_double * 6
        self._params = _FossenParams(
            params.mass, (ctypes.c_double * 3)(*params.inertia), d6(*params.added_mass),
            d6(*params.linear_damping), d6(*params.quadratic_damping),
            d6(*[a + b for a, b in zip(rb, params.added_mass)]), params.mass * STANDARD_GRAVITY,
            water_density * STANDARD_GRAVITY * params.volume,
            (ctypes.c_double * 3)(*params.buoyancy_centre), (ctypes.c_int * 6)(*params.dof))
        self._ref = ctypes.pointer(self._params)
        self._state = (ctypes.c_double * 12)()
        self._inputs = (ctypes.c_double * 12)()
        self.allocator = ThrustAllocator(params)

    def accelerations(self, eta: Sequence[float], nu: Sequence[float], tau: Sequence[float],
                      current_world: Sequence[float],
                      force_world: Sequence[float]) -> Tuple[Vec, Vec]:
        """(eta_dot, nu_dot) at (eta, nu) with tau (body) and the disturbances (world)."""
        d6, d3 = ctypes.c_double * 6, ctypes.c_double * 3
        eta_dot, nu_dot = d6(), d6()
        _FOSSEN.caves_fossen_derivative(self._ref, d6(*eta), d6(*nu), d6(*tau), d3(*current_world),
                                        d3(*force_world), eta_dot, nu_dot)
        return list(eta_dot), list(nu_dot)

    def integrate(self, dt: float, tau: Sequence[float], current_world: Sequence[float],
                  force_world: Sequence[float]) -> None:
        """One classical Runge-Kutta step of length dt with tau and the disturbances held."""
        state, inputs = self._state, self._inputs
        # (ctypes' stubs type a slice assignment as list[c_double | float] only)
        state[0:6], state[6:12] = self.eta, self.nu  # type: ignore[assignment]
        inputs[0:6], inputs[6:9], inputs[9:12] = tau, current_world, force_world  # type: ignore
        _FOSSEN.caves_fossen_rk4(self._ref, dt, inputs, state)
        self.eta, self.nu = state[0:6], state[6:12]

    def world_velocity(self) -> Vec:
        r = rotation(*self.eta[3:])
        return _mat_vec(r, self.nu[:3])

    def set_world_velocity(self, velocity: Sequence[float]) -> None:
        r = rotation(*self.eta[3:])
        self.nu[:3] = _mat_t_vec(r, velocity)
