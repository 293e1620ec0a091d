"""make demo's claims table: each claim judged from the runs' metrics."""
import pytest

from caves_experiments.demo import MAVLINK, STOCK_ARDUPILOT, claims, directory_name, table


def metrics(**changes):
    m = {"max_projected_distance_m": 0.07, "final_projected_distance_m": 0.01,
         "formation_broken": False, "recovery_time_s": None, "time_above_break_s": 0.0,
         "mission_completed": True, "los_lost_s": {"auv": 0.0, "asv": 0.0},
         "settling_time_s": 31.0, "real_time_factor": 1.0,
         "fcu_inactive_frames": {"auv": 0, "asv": 0}}
    m.update(changes)
    return m


def judged(results):
    return {claim: held for claim, held, _ in claims(results)}


def test_the_mavlink_runs_are_judged_per_profile_on_completion_and_an_engaged_fcu():
    name = "ours: exp1 flown through MAVLink, U on px4_velocity and S on px4_velocity, completes"
    assert judged({("exp1_nominal", MAVLINK): metrics()})[name] is True
    assert judged({("exp1_nominal", MAVLINK): metrics(
        fcu_inactive_frames={"auv": 3, "asv": 0})})[name] is False
    assert judged({("exp1_nominal", MAVLINK): metrics(formation_broken=True)})[name] is False
    assert name not in judged({("exp1_nominal", "vet"): metrics()})
    stock = "ours: exp2 flown through MAVLink, U on ardusub and S on ardurover, keeps the formation"
    assert judged({("exp2_perturbation", STOCK_ARDUPILOT): metrics(mission_completed=False)}
                  )[stock] is True
    assert judged({("exp2_perturbation", STOCK_ARDUPILOT): metrics(formation_broken=True)}
                  )[stock] is False
    assert "recovered in 4.9 s (paper: 5 s)" in dict(
        (c, n) for c, _, n in claims({("exp2_perturbation", STOCK_ARDUPILOT): metrics(
            recovery_time_s=4.9)}))[stock]
    first = "ours: exp1 flown through MAVLink, U on ardusub and S on ardurover, completes"
    assert "settled at 31.0 s (paper: 20 s)" in dict(
        (c, n) for c, _, n in claims({("exp1_nominal", STOCK_ARDUPILOT): metrics()}))[first]


def test_the_exp1_settling_claim_and_the_table():
    results = {("exp1_nominal", "vet"): metrics(), ("exp1_nominal", MAVLINK): metrics()}
    assert judged(results)["exp1: velocities settle (paper: by 20 s)"] is False
    text = table(results, {})
    assert "| exp1_nominal | vet via MAVLink | 0.070 |" in text
    assert directory_name("exp1_nominal", MAVLINK) == "exp1_nominal_vet_mavlink"


def test_a_run_with_gaps_is_flagged_in_the_table_and_the_report(tmp_path):
    from caves_experiments.report import write_report
    holed = metrics(gaps=2, topics={"/sim/asv/ground_truth": {"missing_samples": 87},
                                    "/mallard/tether_state": {"missing_samples": 3}})
    results = {("exp1_nominal", "vet"): metrics(gaps=0, topics={}),
               ("exp1_nominal", "baseline"): holed}
    text = table(results, {})
    assert text.splitlines()[2].endswith("| complete |")
    assert text.splitlines()[3].endswith("| 2 gaps, 90 samples missing |")
    report = write_report(tmp_path / "r.html", {"exp1_nominal": "set-point"},
                          {k: (tmp_path, v) for k, v in results.items()}, [], {})
    page = report.read_text()
    assert '<td class="no">2 gaps, 90 samples missing</td>' in page
    assert '<td class="yes">complete</td>' in page


def test_the_claims_are_checked_literally():
    fast = metrics(recovery_time_s=4.9, perturbation_start_s=15.0, max_projected_distance_m=0.43,
                   break_distance_m=0.6)
    slow = dict(fast, recovery_time_s=8.8)
    base = metrics(formation_broken=True, final_projected_distance_m=1.8)
    within = ("exp2: VET keeps the formation and recovers to the pre-perturbation distance "
              "within 5 s (abstract)")
    below = "exp2: VET is back below 0.6 m within 5 s"
    assert judged({("exp2_perturbation", "vet"): fast,
                   ("exp2_perturbation", "baseline"): base})[within]
    slow_claims = judged({("exp2_perturbation", "vet"): slow,
                          ("exp2_perturbation", "baseline"): base})
    assert slow_claims[within] is False               # recovered, but not within the 5 s claimed
    assert slow_claims[below] is None                 # never above 0.6 m: not tested, not "yes"
    text = table({("exp2_perturbation", "vet"): slow, ("exp2_perturbation", "baseline"): base}, {})
    assert "| %s | n/a | never above 0.6 m" % below in text
    above = dict(fast, max_projected_distance_m=0.7, time_above_break_s=3.0)
    assert judged({("exp2_perturbation", "vet"): above,
                   ("exp2_perturbation", "baseline"): base})[below] is True


def test_campaign_summary_wilson_interval_and_its_claims():
    from caves_experiments.campaign_stats import summary, wilson
    low, high = wilson(40, 40)
    assert low == pytest.approx(0.9124, abs=1e-4) and high == 1.0
    low, high = wilson(20, 40)
    assert (low, high) == pytest.approx((0.3520, 0.6480), abs=1e-4)
    rows = [{"controller": "vet", "status": "ok", "formation_broken": False, "recovery_time_s": r}
            for r in (4.0, 5.0, 6.0, 9.0, "")] + \
        [{"controller": "vet_paper", "status": "ok", "formation_broken": True,
          "recovery_time_s": ""},
         {"controller": "baseline", "status": "failed: x", "formation_broken": "",
          "recovery_time_s": ""}]
    s = summary(rows)
    assert (s["vet"]["runs"], s["vet"]["kept"], s["vet"]["survival"]) == (5, 5, 1.0)
    assert s["vet"]["recovery_median_s"] == 5.5 and s["vet"]["recovery_p90_s"] == pytest.approx(8.1)
    assert s["vet_paper"]["survival"] == 0.0 and s["baseline"]["runs"] == 0
    held = {c: h for c, h, _ in claims({}, s)}
    assert held["ours: with the recovery VET keeps the formation in >= 95 % of 5 randomised pushes"]
    assert held["ours: recovery time p90 <= 6 s over those pushes"] is False


def test_murky_water_claims_and_the_water_at_which_each_controller_breaks():
    from caves_experiments.demo import MURKY
    from caves_experiments.water_campaign import breaking_water, summary_lines

    def point(vet, paper, base):
        return {label: {"kept": k, "runs": 40, "survival": k / 40, "survival_ci95": (0.0, 1.0)}
                for label, k in (("vet", vet), ("vet_paper", paper), ("baseline", base))}
    waters = {"tank": point(40, 25, 22), "clear_pond": point(40, 25, 19),
              "murky_pond": point(39, 12, 22), "very_murky": point(10, 2, 0)}
    assert breaking_water(waters) == {"vet": "very_murky", "vet_paper": "murky_pond",
                                      "baseline": "clear_pond"}
    assert summary_lines(waters)[-3:] == [
        "vet breaks in very_murky (c 6.00/m), holds in murky_pond (c 3.00/m)",
        "vet_paper breaks in murky_pond (c 3.00/m), holds in clear_pond (c 1.00/m)",
        "baseline breaks in clear_pond (c 1.00/m), holds in tank (c 0.25/m)"]
    results = {("exp2_perturbation", MURKY): metrics(recovery_time_s=6.0),
               ("exp3_lawnmower", MURKY): metrics(mission_completed=False)}
    held = {c: h for c, h, _ in claims(results, None, waters)}
    assert held["ours: in murky_pond water VET keeps exp2's formation, its cameras rendered "
                "through the water and read by the detector nodelets"] is True
    assert held["ours: exp3 completes in murky_pond water (rendered cameras)"] is False
    assert held["ours: with the recovery VET keeps >= 95 % of 40 randomised pushes in "
                "murky_pond water"] is True     # 39 of 40
    waters["murky_pond"] = point(37, 12, 22)
    held = {c: h for c, h, _ in claims(results, None, waters)}
    assert held["ours: with the recovery VET keeps >= 95 % of 40 randomised pushes in "
                "murky_pond water"] is False


def _point(vet, paper, base):
    return {label: {"kept": k, "runs": 40, "survival": k / 40, "survival_ci95": (0.0, 1.0)}
            for label, k in (("vet", vet), ("vet_paper", paper), ("baseline", base))}


def test_the_break_is_bisected_until_its_waters_are_within_the_ratio(tmp_path, monkeypatch):
    # Survival falls at c = 5.5 for VET and 3.3 for the others: the bisection must close in on
    # both, never run a water twice, and leave each break between waters <= REFINE_RATIO apart.
    from caves_experiments import water_campaign as wc

    def truth(c):
        return _point(40 if c < 5.5 else 0, 30 if c < 3.3 else 5, 25 if c < 3.3 else 0)

    sim = wc.load_sim_config(str(wc.SIM_CONFIG))
    runs = []

    def fake(scenario, trials, jobs, out, seed, camera_mode="", water=""):
        c = sim.water(water).beam_attenuation_per_m if isinstance(water, str) else \
            water["beam_attenuation_per_m"]
        runs.append(c)
        return [], truth(c)

    monkeypatch.setattr(wc, "run_campaign", fake)
    results = wc.survival_by_water(tmp_path / "s.yaml", 40, 1, tmp_path, 1)
    assert runs[:4] == [0.25, 1.0, 3.0, 6.0] and len(set(runs)) == len(runs)
    c = {w: wc.attenuation(w, sim) for w in results}
    assert list(results) == sorted(results, key=lambda w: c[w])
    for label, at in (("vet", 5.5), ("vet_paper", 3.3), ("baseline", 3.3)):
        kept, broken = wc.bracket(results, c, label)
        assert c[kept] < at <= c[broken] and c[broken] / c[kept] <= wc.REFINE_RATIO
    assert wc.next_water(results, c) is None
    assert wc.summary_lines(results)[-3:] == [
        "vet breaks in very_murky (c 6.00/m), holds in c 5.04/m",
        "vet_paper breaks in c 3.57/m, holds in murky_pond (c 3.00/m)",
        "baseline breaks in c 3.57/m, holds in murky_pond (c 3.00/m)"]


def test_a_bisected_water_is_its_clearer_preset_at_another_c():
    from caves_experiments.water_campaign import between
    from caves_sim.water import parse_water
    murky = parse_water({"beam_attenuation_per_m": 3.0, "backscatter_per_m": 2.0,
                         "patchiness": 0.3}, "w")
    water = parse_water(between(murky, 4.5), "w")
    assert water.beam_attenuation_per_m == 4.5 and water.backscatter_per_m == pytest.approx(3.0)
    assert (water.patchiness, water.halo_rad) == (murky.patchiness, murky.halo_rad)


def test_no_bisection_where_no_controller_breaks_or_one_breaks_in_the_clearest_water():
    from caves_experiments.water_campaign import bracket, next_water
    c = {"a": 1.0, "b": 4.0}
    assert next_water({"a": _point(40, 40, 40), "b": _point(40, 40, 40)}, c) is None
    results = {"a": _point(0, 40, 40), "b": _point(0, 40, 40)}
    assert bracket(results, c, "vet") == (None, "a") and next_water(results, c) is None
    results["b"] = _point(0, 40, 0)
    assert next_water(results, c) == pytest.approx(2.0)   # the baseline's, in log c


def test_the_bisection_ends_where_the_names_cannot_tell_the_waters_apart(tmp_path, monkeypatch):
    # A preset of c 0.01/m kept and one of 0.05/m broken: the middles round onto 0.01-0.03/m and
    # the bisection must stop instead of running the same named water for ever.
    from caves_experiments import water_campaign as wc
    from caves_sim.water import parse_water

    class Sim:
        def water(self, name):
            return parse_water({"beam_attenuation_per_m": {"a": 0.01, "b": 0.05}[name]}, name)

    runs = []

    def fake(scenario, trials, jobs, out, seed, camera_mode="", water=""):
        c = water if isinstance(water, str) else water["beam_attenuation_per_m"]
        runs.append(c)
        assert len(runs) < 20, "the bisection does not end"
        broken = c == "b" or (not isinstance(c, str) and c > 0.02)
        return [], _point(0 if broken else 40, 40, 40)

    monkeypatch.setattr(wc, "run_campaign", fake)
    monkeypatch.setattr(wc, "load_sim_config", lambda path: Sim())
    results = wc.survival_by_water(tmp_path / "s.yaml", 40, 1, tmp_path, 1, waters=("a", "b"))
    assert len(runs) == len(results) < 10
