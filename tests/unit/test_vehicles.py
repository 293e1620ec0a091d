"""Fossen models (eq:sys_dynamic) and thrust (eq:sys_inputs) of the stub simulator."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from caves_sim.vehicles import Vehicle, allocation_matrix

ZERO3 = (0.0, 0.0, 0.0)


def drive(vehicle, command, seconds, dt=1 / 150, current=ZERO3, force=ZERO3):
    for _ in range(int(round(seconds / dt))):
        tau, _ = vehicle.allocator.thrust(command)
        vehicle.integrate(dt, tau, current, force)


@pytest.mark.parametrize("axis,command", [(0, 0.1), (1, 0.1), (1, -0.1)])
def test_auv_holds_the_commanded_speed_at_the_design_point(sim_config, axis, command):
    # Lambda_K = D_lin + D_quad |u_design|: a constant 0.1 m/s command settles near 0.1 m/s
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.0, 0.0, 0.0))
    u = [0.0] * 6
    u[axis] = command
    drive(v, u, 20.0)
    assert v.nu[axis] == pytest.approx(command, rel=0.05)


def test_auv_is_slightly_heavy_and_self_righting(sim_config):
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.3, -0.2, 0.0))
    drive(v, [0.0] * 6, 15.0)
    assert abs(v.eta[3]) < 0.05 and abs(v.eta[4]) < 0.05   # buoyancy above gravity rights it
    assert v.eta[2] < -1.0                                   # W = 132.4 N > B = 131.5 N: sinks


def test_asv_stays_on_the_surface_and_level(sim_config):
    v = Vehicle(sim_config.asv, (0.0, 0.0, 0.0, 0.0, 0.0, 0.5))
    drive(v, [0.1, -0.1, 1.0, 1.0, 1.0, 0.2], 5.0)
    assert v.eta[2:5] == [0.0, 0.0, 0.0] and v.nu[2:5] == [0.0, 0.0, 0.0]
    assert v.nu[0] > 0.05 and v.nu[1] < -0.05 and v.nu[5] > 0.05


def test_thruster_limits_scale_the_whole_command(sim_config):
    v = Vehicle(sim_config.asv, (0.0,) * 6)
    tau, forces = v.allocator.thrust([50.0, 20.0, 0.0, 0.0, 0.0, 0.0])
    assert np.max(np.abs(forces)) == pytest.approx(10.0)
    assert tau[1] / tau[0] == pytest.approx(20.0 / 50.0)       # direction kept


def test_allocation_matrix_of_the_heavy_frame(sim_config):
    b = allocation_matrix(sim_config.auv.thrusters)
    assert b.shape == (6, 8) and np.linalg.matrix_rank(b) == 6   # fully actuated


def test_current_carries_a_vehicle_along(sim_config):
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.0, 0.0, 0.0))
    drive(v, [0.0] * 6, 30.0, current=(0.05, 0.0, 0.0))
    assert v.world_velocity()[0] == pytest.approx(0.05, abs=0.005)


def test_force_pushes_in_the_world_frame_whatever_the_heading(sim_config):
    v = Vehicle(sim_config.auv, (0.0, 0.0, -1.0, 0.0, 0.0, math.pi / 2))
    drive(v, [0.0] * 6, 1.0, force=(-15.0, 0.0, 0.0))
    assert v.eta[0] < -0.1 and abs(v.eta[1]) < 0.01


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6))
def test_unforced_motion_loses_energy(nu0):
    # damping dissipates; Coriolis does no work: kinetic energy never grows without thrust
    from conftest import ROOT
    from caves_sim.sim_config import load_sim_config
    params = load_sim_config(str(ROOT / "config" / "sim.yaml")).auv
    params = params.__class__(**{**params.__dict__, "volume": params.mass / 1000.0,
                                 "buoyancy_centre": (0.0, 0.0, 0.0)})   # no restoring
    v = Vehicle(params, (0.0, 0.0, -1.0, 0.0, 0.0, 0.0))
    v.nu = list(nu0)
    m = [params.mass + a for a in params.added_mass[:3]] + \
        [i + a for i, a in zip(params.inertia, params.added_mass[3:])]
    energy = lambda: 0.5 * sum(mi * x * x for mi, x in zip(m, v.nu))
    before = energy()
    for _ in range(150):
        v.integrate(1 / 150, (0.0,) * 6, ZERO3, ZERO3)
    assert energy() <= before + 1e-9
