"""The simulated world: tank, disturbances, sensors, determinism."""
import numpy as np
import pytest

from caves_sim.world import World

from conftest import scenario


def test_same_seed_same_run(sim_config):
    runs = []
    for _ in range(2):
        w = World(sim_config, scenario("exp2_perturbation"))
        trace = []
        for _ in range(60):
            s = w.sensors()
            trace.append((s.auv_depth, s.asv_pose))
            w.step_frame({"auv": (0.05, 0.02, 0.0, 0.0, 0.0, 0.0), "asv": (0.0, 0.1, 0, 0, 0, 0)})
        runs.append((trace, list(w.auv.eta)))
    assert runs[0] == runs[1]
    other = World(sim_config, scenario("exp2_perturbation", seed=8))
    assert other.sensors().auv_depth != runs[0][0][0][0]


def test_walls_and_floor_hold_the_robots_in(sim_config):
    w = World(sim_config, scenario("exp1_nominal"))
    t, m = sim_config.tank, sim_config.tank.wall_margin
    touched = set()
    for _ in range(30 * 60):
        w.step_frame({"auv": (-0.1, -0.1, -0.2, 0, 0, 0), "asv": (0.1, 0.1, 0, 0, 0, 0)})
        for name, v in (("auv", w.auv), ("asv", w.asv)):
            assert t.x[0] + m - 1e-9 <= v.eta[0] <= t.x[1] - m + 1e-9
            assert t.y[0] + m - 1e-9 <= v.eta[1] <= t.y[1] - m + 1e-9
        assert -t.depth + m - 1e-9 <= w.auv.eta[2] <= 0.0 and w.asv.eta[2] == 0.0
        touched |= {"floor"} if w.auv.eta[2] == pytest.approx(-t.depth + m) else set()
        touched |= {"corner"} if (w.asv.eta[0], w.asv.eta[1]) == pytest.approx(
            (t.x[1] - m, t.y[1] - m)) else set()
    assert touched == {"floor", "corner"}


def test_position_trigger_fires_once_for_its_duration(sim_config):
    w = World(sim_config, scenario("exp2_perturbation"))   # -x 15 N on U when y > 0.75, 2 s
    assert w.external_force("auv") == (0.0, 0.0, 0.0)
    w.auv.eta[1] = 0.8
    w.step_frame({})
    start = w.perturbations[0].start
    assert start is not None and w.external_force("auv") == (-15.0, 0.0, 0.0)
    assert w.external_force("asv") == (0.0, 0.0, 0.0)
    while w.time < start + 2.0 + 0.05:
        w.step_frame({})
    assert w.external_force("auv") == (0.0, 0.0, 0.0) and w.perturbations[0].start == start


def test_time_trigger(sim_config):
    from caves_sim.scenario import Perturbation
    p = Perturbation("asv", "time", 0.5, (0.0, 5.0, 0.0), 1.0)
    w = World(sim_config, scenario("exp1_nominal", perturbations=(p,)))
    while w.time < 0.45:
        w.step_frame({})
    assert w.external_force("asv") == (0.0, 0.0, 0.0)
    while w.time < 0.6:
        w.step_frame({})
    assert w.external_force("asv") == (0.0, 5.0, 0.0)


def test_sensor_noise_has_the_configured_spread(sim_config):
    w = World(sim_config, scenario("exp1_nominal"))
    depths = np.array([w.sensors().auv_depth for _ in range(2000)])
    assert np.mean(depths) == pytest.approx(-1.0, abs=0.001)
    assert np.std(depths) == pytest.approx(sim_config.sensors.depth_noise_m, rel=0.1)


@pytest.mark.parametrize("robot, initial, axis", [
    ("auv", (10.0, 0.0, -1.0, 0.0, 0.0, 0.0), "x"), ("asv", (0.1, -5.0, 0.0), "y"),
    ("auv", (0.1, 0.0, -5.0, 0.0, 0.0, 0.0), "z")])
def test_a_robot_starting_outside_the_tank_is_refused_naming_the_key(sim_config, robot, initial,
                                                                      axis):
    from caves_common.validation import ConfigError
    bad = scenario("exp1_nominal", **{robot + "_initial": initial})
    with pytest.raises(ConfigError, match=r"%s\.initial: %s = .* is outside the tank, whose %s "
                                          r"range is \[" % (robot, axis, axis)):
        World(sim_config, bad)


def test_caves_run_refuses_a_scenario_outside_the_tank_before_starting(tmp_path, capsys):
    import yaml

    from caves_experiments.runner import main

    from conftest import ROOT
    tree = yaml.safe_load((ROOT / "config" / "scenarios" / "exp1_nominal.yaml").read_text())
    tree["auv"]["initial"][0] = 10.0
    path = tmp_path / "outside.yaml"
    path.write_text(yaml.safe_dump(tree))
    assert main([str(path), "--out", str(tmp_path / "o")]) == 1
    assert "auv.initial: x = 10 is outside the tank" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_an_autopilots_inner_loop_runs_at_every_integration_step(sim_config):
    """A MixerInput with a loop is evaluated by the vehicle at each RK4 step (the firmware's
    loops run far faster than the camera frame), with the true state and the step's dt."""
    from caves_common.actuation import MixerInput
    world = World(sim_config, scenario("exp1_nominal"))
    calls = []

    def loop(state, dt):
        calls.append((state.z, dt))
        return (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)        # full forward thrust
    world.step_frame({"auv": MixerInput((0.0,) * 6, loop=loop)})
    assert len(calls) == sim_config.steps_per_frame
    assert all(dt == pytest.approx(sim_config.step_s) for _, dt in calls)
    assert world.thrust["auv"][0] == pytest.approx(world.auv.allocator.axis_max[0])
    assert world.auv.nu[0] > 0.0 and world.asv.nu[0] == 0.0
