"""Fossen models (eq:sys_dynamic) and thrust (eq:sys_inputs) of the stub simulator."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caves_common.frames import rotation_from_rpy
from caves_common.physics import STANDARD_GRAVITY
from caves_sim.sim_config import load_sim_config
from caves_sim.vehicles import Vehicle, allocation_matrix

from conftest import ROOT

ZERO3 = (0.0, 0.0, 0.0)
WATER = load_sim_config(str(ROOT / "config" / "sim.yaml")).tank.water_density_kg_m3


def drive(vehicle, command, seconds, dt=1 / 150, current=ZERO3, force=ZERO3):
    for _ in range(int(round(seconds / dt))):
        tau, _ = vehicle.allocator.thrust(command)
        vehicle.integrate(dt, tau, current, force)


@pytest.mark.parametrize("axis,command", [(0, 0.1), (1, 0.1), (1, -0.1)])
def test_auv_holds_the_commanded_speed_at_the_design_point(sim_config, axis, command):
    # Lambda_K = D_lin + D_quad |u_design|: a constant 0.1 m/s command settles near 0.1 m/s
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.0, 0.0, 0.0), WATER)
    u = [0.0] * 6
    u[axis] = command
    drive(v, u, 20.0)
    assert v.nu[axis] == pytest.approx(command, rel=0.05)


def test_auv_is_slightly_heavy_and_self_righting(sim_config):
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.3, -0.2, 0.0), WATER)
    drive(v, [0.0] * 6, 15.0)
    assert abs(v.eta[3]) < 0.05 and abs(v.eta[4]) < 0.05   # buoyancy above gravity rights it
    assert v.eta[2] < -1.0                                   # W = 132.4 N > B = 131.5 N: sinks


def test_asv_stays_on_the_surface_and_level(sim_config):
    v = Vehicle(sim_config.asv, (0.0, 0.0, 0.0, 0.0, 0.0, 0.5), WATER)
    drive(v, [0.1, -0.1, 1.0, 1.0, 1.0, 0.2], 5.0)
    assert v.eta[2:5] == [0.0, 0.0, 0.0] and v.nu[2:5] == [0.0, 0.0, 0.0]
    assert v.nu[0] > 0.05 and v.nu[1] < -0.05 and v.nu[5] > 0.05


def test_thruster_limits_scale_the_whole_command(sim_config):
    v = Vehicle(sim_config.asv, (0.0,) * 6, WATER)
    tau, forces = v.allocator.thrust([50.0, 20.0, 0.0, 0.0, 0.0, 0.0])
    assert np.max(np.abs(forces)) == pytest.approx(10.0)
    assert tau[1] / tau[0] == pytest.approx(20.0 / 50.0)       # direction kept


def test_allocation_matrix_of_the_heavy_frame(sim_config):
    b = allocation_matrix(sim_config.auv.thrusters)
    assert b.shape == (6, 8) and np.linalg.matrix_rank(b) == 6   # fully actuated


def test_current_carries_a_vehicle_along(sim_config):
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.0, 0.0, 0.0), WATER)
    drive(v, [0.0] * 6, 30.0, current=(0.05, 0.0, 0.0))
    assert v.world_velocity()[0] == pytest.approx(0.05, abs=0.005)


def test_force_pushes_in_the_world_frame_whatever_the_heading(sim_config):
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.0, 0.0, math.pi / 2), WATER)
    drive(v, [0.0] * 6, 1.0, force=(-15.0, 0.0, 0.0))
    assert v.eta[0] < -0.1 and abs(v.eta[1]) < 0.01


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6))
def test_unforced_motion_loses_energy(nu0):
    # damping dissipates; Coriolis does no work: kinetic energy never grows without thrust
    from caves_sim.sim_config import load_sim_config

    from conftest import ROOT
    params = load_sim_config(str(ROOT / "config" / "sim.yaml")).auv
    params = params.__class__(**{**params.__dict__, "volume": params.mass / 1000.0,
                                 "buoyancy_centre": (0.0, 0.0, 0.0)})   # no restoring
    v = Vehicle(params, (0.0, 0.0, -1.0, 0.0, 0.0, 0.0), WATER)
    v.nu = list(nu0)
    m = [params.mass + a for a in params.added_mass[:3]] + \
        [i + a for i, a in zip(params.inertia, params.added_mass[3:])]
    energy = lambda: 0.5 * sum(mi * x * x for mi, x in zip(m, v.nu))
    before = energy()
    for _ in range(150):
        v.integrate(1 / 150, (0.0,) * 6, ZERO3, ZERO3)
    assert energy() <= before + 1e-9


def skew(a):
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def fossen_matrix_form(p, eta, nu, tau, current, force):
    """eq:sys_dynamic written with Fossen's (2011) matrices, in numpy: the oracle for
    src/fossen.cpp. nu_dot = M^-1 (tau + g + f - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r),
    eta_dot = J(eta) nu."""
    r = rotation_from_rpy(*eta[3:])
    nu, v, w = np.array(nu), np.array(nu[:3]), np.array(nu[3:])
    nu_r = nu - np.concatenate([r.T @ np.array(current), np.zeros(3)])
    inertia = np.diag(p.inertia)
    c_rb = np.block([[p.mass * skew(w), np.zeros((3, 3))], [np.zeros((3, 3)), -skew(inertia @ w)]])
    a11, a22 = np.diag(p.added_mass[:3]), np.diag(p.added_mass[3:])
    c_a = np.block([[np.zeros((3, 3)), -skew(a11 @ nu_r[:3])],
                    [-skew(a11 @ nu_r[:3]), -skew(a22 @ nu_r[3:])]])
    d = np.diag(p.linear_damping) + np.diag(p.quadratic_damping) * np.abs(nu_r)
    f_gravity = r.T @ [0.0, 0.0, -p.mass * STANDARD_GRAVITY]
    f_buoyancy = r.T @ [0.0, 0.0, WATER * STANDARD_GRAVITY * p.volume]
    g = np.concatenate([f_gravity + f_buoyancy, np.cross(p.buoyancy_centre, f_buoyancy)])
    f = np.concatenate([r.T @ np.array(force), np.zeros(3)])
    m = np.diag([p.mass] * 3 + list(p.inertia)) + np.diag(p.added_mass)
    nu_dot = np.linalg.solve(m, np.array(tau) + g + f - c_rb @ nu - c_a @ nu_r - d @ nu_r)
    nu_dot[~np.array(p.dof)] = 0.0
    phi, theta = eta[3], eta[4]
    t = np.array([[1.0, math.sin(phi) * math.tan(theta), math.cos(phi) * math.tan(theta)],
                  [0.0, math.cos(phi), -math.sin(phi)],
                  [0.0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)]])
    return np.concatenate([r @ v, t @ w]), nu_dot


def rk4(f, x, dt):
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


small = st.floats(-1.0, 1.0)


@pytest.mark.parametrize("robot", ["auv", "asv"])
@settings(max_examples=40, deadline=None)
@given(st.lists(small, min_size=26, max_size=26))
def test_dynamics_are_fossens_matrix_form(sim_config, robot, x):
    # the scalar C++ arithmetic (src/fossen.cpp) against the matrices, at random states and inputs
    p = getattr(sim_config, robot)
    eta = [2 * x[0], 2 * x[1], -1 + x[2], 0.5 * x[3], 0.5 * x[4], math.pi * x[5]]
    nu, tau = x[6:12], [30 * v for v in x[12:18]]
    current, force = [0.2 * v for v in x[18:21]], [20 * v for v in x[21:24]]
    vehicle = Vehicle(p, eta, WATER)
    eta_dot, nu_dot = vehicle.accelerations(eta, nu, tau, current, force)
    want_eta_dot, want_nu_dot = fossen_matrix_form(p, eta, nu, tau, current, force)
    np.testing.assert_allclose(eta_dot, want_eta_dot, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(nu_dot, want_nu_dot, rtol=1e-9, atol=1e-12)
    # and one RK4 step of it, angles wrapped
    vehicle.nu = list(nu)
    dt = 1 / 150
    vehicle.integrate(dt, tau, current, force)
    want = rk4(lambda s: np.concatenate(fossen_matrix_form(p, s[:6], s[6:], tau, current, force)),
               np.array(eta + list(nu)), dt)
    want[3:6] = np.arctan2(np.sin(want[3:6]), np.cos(want[3:6]))
    np.testing.assert_allclose(vehicle.eta + vehicle.nu, want, rtol=1e-9, atol=1e-12)
