"""Vehicle models in Fossen's form (eq:sys_dynamic): M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau.

Frames as everywhere in CAVES (docs/frames.md): world ENU-style with z up, body forward-left-up.
nu = [u, v, w, p, q, r] in the body frame, eta = [x, y, z, phi, theta, psi] in the world frame.
M = M_RB + M_A (diagonal, the centre of gravity at the body origin; added mass as positive
magnitudes); C = C_RB + C_A in their skew-symmetric forms; D = D_lin + D_quad |nu| (positive
magnitudes); g(eta) = -(weight + buoyancy) in the body frame, buoyancy acting at r_B.
Damping and added-mass Coriolis act on the velocity relative to the water (currents).
Thrust: tau = Lambda_K u (eq:sys_inputs) is allocated to the thrusters by the pseudo-inverse of the
allocation matrix, scaled down as a whole if a thruster would exceed its limit, and summed back.
The dynamics are written with plain floats: for 6x6 diagonal models they are several times faster
than numpy at this size.
"""
import math
from dataclasses import dataclass
from typing import List, Sequence, Tuple

import numpy as np

GRAVITY = 9.81
WATER_DENSITY = 1000.0

Vec = List[float]


@dataclass(frozen=True)
class Thruster:
    position: Tuple[float, float, float]   # body frame, m
    direction: Tuple[float, float, float]  # unit thrust direction, body frame
    max_force: float                        # N, symmetric


@dataclass(frozen=True)
class VehicleParams:
    mass: float
    inertia: Tuple[float, float, float]       # Ixx, Iyy, Izz about the CG, kg m^2
    added_mass: Tuple[float, ...]             # 6 positive magnitudes (X_u_dot ... N_r_dot)
    linear_damping: Tuple[float, ...]         # 6
    quadratic_damping: Tuple[float, ...]      # 6
    volume: float                             # m^3 (0 for a surface vehicle: no restoring)
    buoyancy_centre: Tuple[float, float, float]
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

    def thrust(self, command: Sequence[float]) -> Tuple[Tuple[float, ...], np.ndarray]:
        """Body-frame tau (6) delivered for the command u (6), and the thruster forces."""
        wanted = self._lambda * np.asarray(command, dtype=float)
        forces = self._pinv @ wanted[self._active]
        excess = np.max(np.abs(forces) / self._limits)
        if excess > 1.0:
            forces = forces / excess
        return tuple(float(v) for v in self.matrix @ forces), forces


def rotation(phi: float, theta: float, psi: float) -> Tuple[Tuple[float, ...], ...]:
    """World <- body, R = Rz(psi) Ry(theta) Rx(phi), as caves_control.frames.rotation_from_rpy."""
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


def _cross(a, b) -> Vec:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


class Vehicle:
    """State (eta, nu) and its derivative; integrate() advances it with RK4."""

    def __init__(self, params: VehicleParams, eta: Sequence[float]) -> None:
        self.p = params
        self.eta: Vec = [float(v) for v in eta]
        self.nu: Vec = [0.0] * 6
        rb = (params.mass,) * 3 + tuple(params.inertia)
        self._m = [a + b for a, b in zip(rb, params.added_mass)]
        self._inertia = list(params.inertia)
        self._added = list(params.added_mass)
        self._weight = params.mass * GRAVITY
        self._buoyancy = WATER_DENSITY * GRAVITY * params.volume
        self.allocator = ThrustAllocator(params)

    def accelerations(self, eta: Sequence[float], nu: Sequence[float], tau: Sequence[float],
                      current_world: Sequence[float], force_world: Sequence[float]) -> Tuple[Vec, Vec]:
        p = self.p
        r = rotation(eta[3], eta[4], eta[5])
        v, w = nu[:3], nu[3:]
        vc = _mat_t_vec(r, current_world)
        vr = [v[0] - vc[0], v[1] - vc[1], v[2] - vc[2]]
        nur = vr + list(w)
        # C_RB nu = [m w x v; w x (I w)]
        m = p.mass
        wxv = _cross(w, v)
        iw = [self._inertia[i] * w[i] for i in range(3)]
        crb = [m * wxv[0], m * wxv[1], m * wxv[2]] + _cross(w, iw)
        # C_A nu_r = [-(A11 v_r) x w; -(A11 v_r) x v_r - (A22 w) x w]
        a1 = [self._added[i] * vr[i] for i in range(3)]
        a2 = [self._added[3 + i] * w[i] for i in range(3)]
        ca1 = _cross(a1, w)
        ca2a, ca2b = _cross(a1, vr), _cross(a2, w)
        ca = [-ca1[0], -ca1[1], -ca1[2], -ca2a[0] - ca2b[0], -ca2a[1] - ca2b[1], -ca2a[2] - ca2b[2]]
        # D(nu_r) nu_r
        d = [(p.linear_damping[i] + p.quadratic_damping[i] * abs(nur[i])) * nur[i] for i in range(6)]
        # restoring: weight at the CG, buoyancy at r_B (world z up), in the body frame
        g_body = _mat_t_vec(r, [0.0, 0.0, self._buoyancy - self._weight])
        buoy = _mat_t_vec(r, [0.0, 0.0, self._buoyancy])
        restoring = g_body + _cross(p.buoyancy_centre, buoy)
        f_ext = _mat_t_vec(r, force_world) + [0.0, 0.0, 0.0]
        nu_dot = []
        for i in range(6):
            if not p.dof[i]:
                nu_dot.append(0.0)
                continue
            total = tau[i] + restoring[i] + f_ext[i] - crb[i] - ca[i] - d[i]
            nu_dot.append(total / self._m[i])
        # kinematics: p_dot = R v, Euler rates from body rates (ZYX)
        pos_dot = _mat_vec(r, v)
        phi, theta = eta[3], eta[4]
        ct = math.cos(theta)
        ct = ct if abs(ct) > 1e-6 else 1e-6
        tt = math.sin(theta) / ct
        sphi, cphi = math.sin(phi), math.cos(phi)
        rates = [w[0] + sphi * tt * w[1] + cphi * tt * w[2],
                 cphi * w[1] - sphi * w[2],
                 (sphi * w[1] + cphi * w[2]) / ct]
        return pos_dot + rates, nu_dot

    def integrate(self, dt: float, tau: Sequence[float], current_world: Sequence[float],
                  force_world: Sequence[float]) -> None:
        """One classical Runge-Kutta step of length dt with tau and the disturbances held."""
        def f(eta, nu):
            return self.accelerations(eta, nu, tau, current_world, force_world)

        e0, n0 = self.eta, self.nu
        k1e, k1n = f(e0, n0)
        k2e, k2n = f([a + 0.5 * dt * b for a, b in zip(e0, k1e)], [a + 0.5 * dt * b for a, b in zip(n0, k1n)])
        k3e, k3n = f([a + 0.5 * dt * b for a, b in zip(e0, k2e)], [a + 0.5 * dt * b for a, b in zip(n0, k2n)])
        k4e, k4n = f([a + dt * b for a, b in zip(e0, k3e)], [a + dt * b for a, b in zip(n0, k3n)])
        self.eta = [a + dt / 6.0 * (b + 2 * c + 2 * d + e)
                    for a, b, c, d, e in zip(e0, k1e, k2e, k3e, k4e)]
        self.nu = [a + dt / 6.0 * (b + 2 * c + 2 * d + e)
                   for a, b, c, d, e in zip(n0, k1n, k2n, k3n, k4n)]
        for i in (3, 4, 5):
            self.eta[i] = math.atan2(math.sin(self.eta[i]), math.cos(self.eta[i]))

    def world_velocity(self) -> Vec:
        r = rotation(*self.eta[3:])
        return _mat_vec(r, self.nu[:3])

    def set_world_velocity(self, velocity: Sequence[float]) -> None:
        r = rotation(*self.eta[3:])
        self.nu[:3] = _mat_t_vec(r, velocity)
