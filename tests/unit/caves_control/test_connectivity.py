"""eq:image_connectivity and eq:connectivity_1 on the shipped mountings, and refusals of bad
ones."""
import math

import numpy as np
import pytest
import yaml
from hypothesis import assume, given
from hypothesis import strategies as st

from caves_common.config import parse_config
from caves_common.frames import Pose, rotation_from_rpy
from caves_control.connectivity import (
    ConnectivityError,
    aligned_offset,
    check_connectivity,
    world_tether_command,
)

from conftest import CONFIG_PATH

PI = math.pi


def _poses(config, dx, dy, dyaw=0.0):
    base = aligned_offset(config)
    u = Pose(np.eye(3), np.array([0.0, 0.0, config.auv.setpoint[0]]))
    s = Pose(rotation_from_rpy(0.0, 0.0, dyaw), np.array([base[0] + dx, base[1] + dy, 0.0]))
    return u, s


def _commands(config, dx, dy, dyaw=0.0):
    u, s = _poses(config, dx, dy, dyaw)
    return (world_tether_command(config, "sim", config.auv, u, config.asv, s),
            world_tether_command(config, "sim", config.asv, s, config.auv, u))


@pytest.mark.parametrize("parameter_set", ["sim", "tank"])
def test_shipped_config_is_connected(config, parameter_set):
    """Every probe of the check pulls back towards the aligned pose on both robots; the check
    that says so is the one that refuses a bad mounting (below)."""
    assert check_connectivity(config, parameter_set) is None
    for dx, dy in ((0.1, 0.0), (0.0, 0.1), (-0.1, 0.0), (0.0, -0.1)):
        u_cmd, s_cmd = _commands(config, dx, dy)
        assert u_cmd is not None and s_cmd is not None
        assert np.dot(u_cmd[:2], (dx, dy)) > 0.0 > np.dot(s_cmd[:2], (dx, dy))


def test_both_tethers_relax_at_the_aligned_pose(config):
    u_cmd, s_cmd = _commands(config, 0.0, 0.0)   # eq:connectivity_2
    assert np.allclose(u_cmd, 0.0, atol=1e-9) and np.allclose(s_cmd, 0.0, atol=1e-9)


@given(st.floats(-0.2, 0.2), st.floats(-0.3, 0.3))   # within both views (x is image y)
def test_world_commands_are_opposite_for_the_same_offset(dx, dy):
    # eq:connectivity_1: U is pulled towards S and S towards U
    assume(math.hypot(dx, dy) > 0.01)
    config = parse_config(yaml.safe_load(CONFIG_PATH.read_text()))
    u_cmd, s_cmd = _commands(config, dx, dy)
    assert u_cmd is not None and s_cmd is not None
    d = np.array([dx, dy])
    assert np.dot(u_cmd[:2], d) > 0.0
    assert np.dot(s_cmd[:2], d) < 0.0
    cos = np.dot(u_cmd[:2], s_cmd[:2]) / (np.linalg.norm(u_cmd[:2]) * np.linalg.norm(s_cmd[:2]))
    assert cos < -0.8


@pytest.mark.parametrize("dyaw", [0.3, -0.3])
def test_yaw_commands_are_opposite(config, dyaw):
    u_cmd, s_cmd = _commands(config, 0.0, 0.0, dyaw)
    assert u_cmd[2] * dyaw > 0.0 and s_cmd[2] * dyaw < 0.0


def test_offsets_that_break_eq_image_connectivity_are_refused(tree):
    tree["asv"]["camera_mount"]["xyz"] = [0.10, 0.0, -0.10]
    with pytest.raises(ConnectivityError, match="asv.camera_mount: eq:image_connectivity"):
        check_connectivity(parse_config(tree), "sim")


def test_a_camera_turned_half_round_is_refused(tree):
    tree["asv"]["camera_mount"]["rpy"] = [PI, 0.0, PI / 2]
    with pytest.raises(ConnectivityError, match="asv.*yaw command"):
        check_connectivity(parse_config(tree), "sim")


def test_a_camera_looking_the_wrong_way_is_refused(tree):
    tree["auv"]["camera_mount"]["rpy"] = [PI, 0.0, PI / 2]    # U's camera looking down
    with pytest.raises(ConnectivityError, match="auv.camera_mount.*does not see"):
        check_connectivity(parse_config(tree), "sim")
