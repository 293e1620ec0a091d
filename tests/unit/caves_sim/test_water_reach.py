"""caves_sim.water_reach: the views' lengths at U's depth setpoint against the curve's reach."""
import dataclasses
import math

import pytest

from caves_sim.water_reach import (
    KEPT_RATE,
    aligned_view_lengths,
    reach,
    warn_of_water,
    water_warning,
)


def at_depth(config, depth):
    return dataclasses.replace(config, auv=dataclasses.replace(
        config.auv, setpoint=(-depth,) + tuple(config.auv.setpoint[1:])))


def test_the_views_follow_the_mountings_and_change_one_for_one_with_the_depth(config):
    # config/vet.yaml: U's camera 0.05 m above U, S's tag 0.05 m below S; S's camera 0.05 m
    # below S, U's tag 0.10 m above U
    assert aligned_view_lengths(config) == pytest.approx({"auv": 0.90, "asv": 0.85})
    assert aligned_view_lengths(at_depth(config, 0.6)) == pytest.approx({"auv": 0.50,
                                                                         "asv": 0.45})


def test_the_reach_is_where_the_interpolated_rate_first_falls_under_the_kept_rate():
    assert reach([[0.0, 1.0], [1.0, 1.0], [2.0, 0.0]]) == pytest.approx(2.0 - KEPT_RATE)
    assert reach([[0.0, 1.0], [1.0, 0.96], [2.0, 1.0], [3.0, 0.0]]) == pytest.approx(
        2.0 + (1.0 - KEPT_RATE))
    assert reach([[0.0, 0.5], [1.0, 1.0]]) == 0.0
    assert math.isinf(reach([[0.0, 1.0], [5.0, 1.0]]))


def test_clear_water_and_the_murky_pond_leave_both_views_within_reach(config, sim_config):
    for name in ("tank", "clear_pond", "murky_pond"):
        assert water_warning(config, sim_config, sim_config.water(name)) is None


def test_very_murky_water_at_the_papers_depth_loses_both_views(config, sim_config):
    warning = water_warning(config, sim_config, sim_config.water("very_murky"))
    assert "U's view, 0.90 m long, is c r = 5.4" in warning
    assert "S's view, 0.85 m long, is c r = 5.1" in warning
    assert "both views fade" in warning


def test_a_water_past_us_reach_only_names_us_view_and_the_depth_that_keeps_it(config,
                                                                               sim_config):
    water = sim_config.water({"beam_attenuation_per_m": 3.57})
    warning = water_warning(config, sim_config, water)
    assert "S's view," not in warning and "only VET with recovery holds" in warning
    limit = reach(sim_config.cameras.water_detection["auv"])
    deepest = 1.0 - 0.90 + limit / 3.57
    assert "U at most %.2f m deep keeps it" % deepest in warning
    assert water_warning(at_depth(config, deepest - 0.005), sim_config, water) is None
    assert water_warning(at_depth(config, deepest + 0.005), sim_config, water) is not None


def test_the_warning_goes_to_stderr(config, sim_config, capsys):
    warn_of_water(config, sim_config, sim_config.water("tank"))
    assert capsys.readouterr().err == ""
    warn_of_water(config, sim_config, sim_config.water("very_murky"))
    err = capsys.readouterr().err
    assert err.startswith("warning: water very_murky (c = 6.00 1/m)") and err.count("\n") == 1


def test_a_curve_that_reads_us_view_further_leaves_only_ss_view_named(config, sim_config):
    far = ((0.0, 1.0), (9.0, 1.0))   # U's view read at every c r
    curves = dict(sim_config.cameras.water_detection, auv=far)
    sim = dataclasses.replace(sim_config, cameras=dataclasses.replace(sim_config.cameras,
                                                                 water_detection=curves))
    warning = water_warning(config, sim, sim_config.water("very_murky"))
    assert "S's view, 0.85 m long" in warning and "U's view," not in warning
    assert "U's view alone remains" in warning and "both views fade" not in warning
