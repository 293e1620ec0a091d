"""make demo: the paper's simulated experiments, VET beside the baseline, and a report.

Runs exp1-3 and the dropout scenario for both controllers with ./caves run's machinery (each on
its own master), exp1 with VET once more through MAVLink (each robot's PX4 bridge and a fake
PX4, in real time, as on the robots), exp2 and exp3 with VET in murky water (rendered cameras,
the detector nodelets), shows progress with an ETA, keeps going when a run fails (reporting its
log), analyses each bag (figures, PnP reconstruction), runs the push campaign in every water
preset, and writes OUT/summary.md, OUT/summary.json and the self-contained report
OUT/../report.html (out/report.html by default).
"""
import argparse
import json
import signal
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from caves_common.paths import config_file
from caves_common.validation import ConfigError
from caves_control.controller import CONTROLLERS
from caves_experiments.campaign import SIM_CONFIG, run_campaign
from caves_experiments.campaign_stats import summary_lines
from caves_experiments.report import gaps_text, write_report
from caves_experiments.runner import ROOT, RunError, run, stopped_by, terminating_signals
from caves_experiments.water_campaign import breaking_water, describe, survival_by_water, water_plot
from caves_experiments.water_campaign import summary_lines as water_lines
from caves_sim.scenario import load_scenario
from caves_sim.sim_config import load_sim_config

SCENARIOS = ("exp1_nominal", "exp2_perturbation", "exp2_sideways", "exp3_lawnmower", "dropout")
MAVLINK = "vet via MAVLink"   # flown through the bridges: PX4 flying velocity setpoints
STOCK_ARDUPILOT = "vet via stock ArduSub + Rover"   # the robots' stock ArduPilot firmware
STOCK_PX4 = "vet via stock PX4 UUV + Rover"
# label -> the robots' autopilot profiles (caves_bridge.profiles), flown in exp1 and exp2
AUTOPILOTS = {MAVLINK: {"auv": "px4_velocity", "asv": "px4_velocity"},
              STOCK_ARDUPILOT: {"auv": "ardusub", "asv": "ardurover"},
              STOCK_PX4: {"auv": "px4_uuv", "asv": "ardurover"}}
PAPER_SETTLING_S = 20.0
MURKY_WATER = "murky_pond"
MURKY = "vet in %s" % MURKY_WATER   # exp2 and exp3 with rendered cameras in murky water
# the campaign of the report: randomised exp2 pushes, in process (docs/analysis.md)
CAMPAIGN: Dict[str, Any] = {"scenario": "exp2_perturbation", "trials": 40, "seed": 11}
SURVIVAL_AIM, RECOVERY_P90_AIM_S = 0.95, 6.0
# label in the tables -> (controller, fcu, run directory suffix, camera mode, water)
RUNS = {"vet": ("vet", "ros", "vet", "", ""), "baseline": ("baseline", "ros", "baseline", "", ""),
        MAVLINK: ("vet", "mavlink", "vet_mavlink", "", ""),
        STOCK_ARDUPILOT: ("vet", "mavlink", "vet_ardupilot", "", ""),
        STOCK_PX4: ("vet", "mavlink", "vet_px4_uuv", "", ""),
        MURKY: ("vet", "ros", "vet_murky", "render", MURKY_WATER)}


def held_text(held: Optional[bool]) -> str:
    """yes, NO, or n/a for a claim the run cannot test."""
    return "n/a" if held is None else ("yes" if held else "NO")


def claims(results: Dict[Tuple[str, str], Optional[dict]], campaign: Optional[Dict] = None,
           waters: Optional[Dict[str, Dict]] = None) -> List[Tuple[str, Optional[bool], str]]:
    """The paper's claims, checked literally against our runs: (claim, held, the numbers); held
    is None where the run cannot test the claim."""
    def get(s, c):
        return results.get((s, c))

    out = []
    vet, base = get("exp2_perturbation", "vet"), get("exp2_perturbation", "baseline")
    if vet and base:
        recovered = vet["recovery_time_s"]
        out.append(("exp2: VET keeps the formation and recovers to the pre-perturbation distance "
                    "within 5 s (abstract)",
                    not vet["formation_broken"] and recovered is not None and recovered <= 5.0,
                    "max %.2f m, back to the pre-perturbation distance %s after the push"
                    % (vet["max_projected_distance_m"], "never" if recovered is None
                       else "%.1f s" % recovered)))
        limit = vet["break_distance_m"]
        above = vet["max_projected_distance_m"] > limit
        out.append(("exp2: VET is back below %g m within 5 s" % limit,
                    vet["time_above_break_s"] <= 5.0 if above else None,
                    "%.1f s above %g m (max %.2f m)" % (vet["time_above_break_s"], limit,
                                                        vet["max_projected_distance_m"])
                    if above else "never above %g m (max %.2f m): this run cannot test it"
                    % (limit, vet["max_projected_distance_m"])))
        out.append(("exp2: the baseline breaks beyond %g m" % limit,
                    base["formation_broken"], "final %.2f m" % base["final_projected_distance_m"]))
    side, base = get("exp2_sideways", "vet"), get("exp2_sideways", "baseline")
    if side and base:
        out.append(("ours: the exp2 push turned sideways (both views lost) is recovered within 8 s",
                    not side["formation_broken"] and side["recovery_time_s"] is not None
                    and side["recovery_time_s"] <= 8.0,
                    "max %.2f m, recovered %s; the baseline %s" % (
                        side["max_projected_distance_m"], "never" if side["recovery_time_s"] is None
                        else "in %.1f s" % side["recovery_time_s"],
                        "breaks" if base["formation_broken"] else "holds")))
    lawn = get("exp3_lawnmower", "vet")
    if lawn:
        out.append(("exp3: VET completes the lawnmower below 0.2 m",
                    lawn["mission_completed"] and lawn["max_projected_distance_m"] < 0.2,
                    "max %.3f m, completed %s" % (lawn["max_projected_distance_m"],
                                                  lawn["mission_completed"])))
    vet, base = get("dropout", "vet"), get("dropout", "baseline")
    if vet and base:
        out.append(("dropout: VET holds the formation while U's camera is blind",
                    not vet["formation_broken"],
                    "U blind %.1f s, max %.2f m" % (vet["los_lost_s"]["auv"],
                                                    vet["max_projected_distance_m"])))
        out.append(("dropout: the baseline breaks", base["formation_broken"],
                    "final %.2f m" % base["final_projected_distance_m"]))
    exp1 = get("exp1_nominal", "vet")
    if exp1:
        out.append(("exp1: velocities settle (paper: by 20 s)", exp1["settling_time_s"] <= 20.0,
                    "settled at %.1f s" % exp1["settling_time_s"]))
    if campaign:
        v, p = campaign["vet"], campaign["vet_paper"]
        out.append(("ours: with the recovery VET keeps the formation in >= %.0f %% of %d "
                    "randomised pushes" % (100 * SURVIVAL_AIM, v["runs"]),
                    v["survival"] is not None and v["survival"] >= SURVIVAL_AIM,
                    "%d of %d (95 %% CI %.0f-%.0f %%); the paper's VET %d of %d, "
                    "the baseline %d of %d"
                    % (v["kept"], v["runs"], 100 * v["survival_ci95"][0],
                       100 * v["survival_ci95"][1],
                       p["kept"], p["runs"], campaign["baseline"]["kept"],
                       campaign["baseline"]["runs"])))
        out.append(("ours: recovery time p90 <= %.0f s over those pushes" % RECOVERY_P90_AIM_S,
                    v["recovery_p90_s"] is not None and v["recovery_p90_s"] <= RECOVERY_P90_AIM_S,
                    "median %s, p90 %s" % tuple("-" if x is None else "%.1f s" % x for x in
                                                (v["recovery_median_s"], v["recovery_p90_s"]))))
    murky, lawn = get("exp2_perturbation", MURKY), get("exp3_lawnmower", MURKY)
    if murky:
        out.append(("ours: in %s water VET keeps exp2's formation, its cameras rendered through "
                    "the water and read by the detector nodelets" % MURKY_WATER,
                    not murky["formation_broken"],
                    "max %.2f m, recovered %s, LoS lost U %.1f s / S %.1f s" % (
                        murky["max_projected_distance_m"],
                        "never" if murky["recovery_time_s"] is None
                        else "in %.1f s" % murky["recovery_time_s"],
                        murky["los_lost_s"]["auv"], murky["los_lost_s"]["asv"])))
    if lawn:
        out.append(("ours: exp3 completes in %s water (rendered cameras)" % MURKY_WATER,
                    lawn["mission_completed"] and not lawn["formation_broken"],
                    "max %.3f m, completed %s" % (lawn["max_projected_distance_m"],
                                                  lawn["mission_completed"])))
    if waters and MURKY_WATER in waters:
        v = waters[MURKY_WATER]["vet"]
        broken, sim = breaking_water(waters), load_sim_config(str(SIM_CONFIG))
        out.append(("ours: with the recovery VET keeps >= %.0f %% of %d randomised pushes in %s "
                    "water" % (100 * SURVIVAL_AIM, v["runs"], MURKY_WATER),
                    v["survival"] is not None and v["survival"] >= SURVIVAL_AIM,
                    "%d of %d (95 %% CI %.0f-%.0f %%); breaks: VET %s, the paper's VET %s, the "
                    "baseline %s" % (v["kept"], v["runs"], 100 * v["survival_ci95"][0],
                                     100 * v["survival_ci95"][1],
                                     *(describe(b, sim) if b else "never" for b in (
                                         broken["vet"], broken["vet_paper"],
                                         broken["baseline"])))))
    for label, autopilots in AUTOPILOTS.items():
        for scenario in ("exp1_nominal", "exp2_perturbation"):
            mav = get(scenario, label)
            if not mav:
                continue
            ok = not mav["formation_broken"] and sum(mav["fcu_inactive_frames"].values()) == 0
            if scenario == "exp1_nominal":     # the paper's settling applies to exp1's set-point
                ok = ok and mav["mission_completed"]
                timing = "settled at %.1f s (paper: %.0f s)" % (mav["settling_time_s"],
                                                                PAPER_SETTLING_S)
            else:
                timing = "recovered %s (paper: 5 s)" % (
                    "never" if mav["recovery_time_s"] is None
                    else "in %.1f s" % mav["recovery_time_s"])
            out.append(("ours: %s flown through MAVLink, U on %s and S on %s, %s"
                        % (scenario.split("_")[0], autopilots["auv"], autopilots["asv"],
                           "completes" if scenario == "exp1_nominal" else "keeps the formation"),
                        ok, "max %.3f m, %s, %d frames without an engaged FCU"
                        % (mav["max_projected_distance_m"], timing,
                           sum(mav["fcu_inactive_frames"].values()))))
    return out


def table(results: Dict[Tuple[str, str], Optional[dict]], failures: Dict[Tuple[str, str], str],
          campaign: Optional[Dict] = None, waters: Optional[Dict[str, Dict]] = None) -> str:
    lines = ["| scenario | controller | max distance m | final m | formation | recovery s | "
             "mission | LoS lost U / S s | real-time factor | recorded |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (s, c), m in results.items():
        if m is None:
            lines.append("| %s | %s | FAILED: %s ||||||||" % (s, c, failures[s, c]))
            continue
        lines.append("| %s | %s | %.3f | %.3f | %s | %s | %s | %.1f / %.1f | %.1fx | %s |" % (
            s, c, m["max_projected_distance_m"], m["final_projected_distance_m"],
            "broken" if m["formation_broken"] else "kept",
            "-" if m["recovery_time_s"] is None else "%.1f" % m["recovery_time_s"],
            "done" if m["mission_completed"] else "not done", m["los_lost_s"]["auv"],
            m["los_lost_s"]["asv"], m["real_time_factor"], gaps_text(m)))
    lines += ["", "| the paper's claim | held | ours |", "|---|---|---|"]
    for claim, held, numbers in claims(results, campaign, waters):
        lines.append("| %s | %s | %s |" % (claim, held_text(held), numbers))
    return "\n".join(lines) + "\n"


def directory_name(scenario: str, label: str) -> str:
    return "%s_%s" % (scenario, RUNS[label][2])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="make demo", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo")
    parser.add_argument("--report", type=Path, default=ROOT / "out" / "report.html")
    args = parser.parse_args(argv)
    try:
        with terminating_signals():
            return demo(args)
    except KeyboardInterrupt as stop:
        signum = stopped_by(stop)
        print("make demo: stopped by %s; every process it started was stopped"
              % signal.Signals(signum).name, file=sys.stderr)
        return 128 + signum


def demo(args: argparse.Namespace) -> int:
    """Every run, the campaign, the table and the report."""
    cases = [(s, c) for s in SCENARIOS for c in CONTROLLERS] + \
        [(s, c) for c in AUTOPILOTS for s in ("exp1_nominal", "exp2_perturbation")] + \
        [("exp2_perturbation", MURKY), ("exp3_lawnmower", MURKY)]
    durations = {s: load_scenario(str(config_file("scenarios", s + ".yaml"))).duration
                 for s in SCENARIOS}
    total_sim = sum(durations[s] for s, _ in cases)
    results: Dict[Tuple[str, str], Optional[dict]] = {}
    failures: Dict[Tuple[str, str], str] = {}
    started, done_sim = time.monotonic(), 0.0
    for i, (s, c) in enumerate(cases, start=1):
        elapsed = time.monotonic() - started
        eta = "" if done_sim == 0 else \
            ", ETA %.0f s" % (elapsed / done_sim * (total_sim - done_sim))
        print("[%d/%d] %s with %s (%.0f s simulated)%s" % (i, len(cases), s, c, durations[s], eta),
              flush=True)
        directory = args.out / directory_name(s, c)
        controller, fcu, _, camera_mode, water = RUNS[c]
        try:
            metrics = run(config_file("scenarios", s + ".yaml"), controller, directory,
                          camera_mode, figures_title="%s, %s" % (s, c), fcu=fcu, water=water,
                          autopilots=AUTOPILOTS.get(c))
            results[s, c] = metrics
        except RunError as error:
            results[s, c], failures[s, c] = None, str(error)
            print("    FAILED: %s" % error, flush=True)
        done_sim += durations[s]
    print("campaign: %(trials)d randomised variants of %(scenario)s, in process" % CAMPAIGN,
          flush=True)
    campaign_dir = args.out / "campaign"
    try:
        _, campaign = run_campaign(config_file("scenarios", CAMPAIGN["scenario"] + ".yaml"),
                                   CAMPAIGN["trials"], 2, campaign_dir, CAMPAIGN["seed"])
        print("\n".join(summary_lines(campaign)))
    except ConfigError as error:
        campaign = None
        failures["campaign", "all"] = str(error)
        print("    campaign FAILED: %s" % error, flush=True)
    waters, water_png = None, args.out / "campaign_water" / "survival_water.png"
    try:
        waters = survival_by_water(
            config_file("scenarios", CAMPAIGN["scenario"] + ".yaml"), CAMPAIGN["trials"],
            2, args.out / "campaign_water", CAMPAIGN["seed"],
            known={"tank": campaign} if campaign else None)
        water_plot(waters, water_png)
        print("\n".join(water_lines(waters)))
    except ConfigError as error:
        failures["water campaign", "all"] = str(error)
        print("    water campaign FAILED: %s" % error, flush=True)
    text = table(results, failures, campaign, waters)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.md").write_text(text)
    (args.out / "summary.json").write_text(json.dumps(
        {"%s/%s" % k: v for k, v in results.items()}, indent=2) + "\n")
    scenarios = {s: load_scenario(str(config_file("scenarios", s + ".yaml"))).description
                 for s in SCENARIOS}
    report = write_report(args.report, scenarios,
                          {k: (args.out / directory_name(*k), v) for k, v in results.items()},
                          claims(results, campaign, waters), failures,
                          None if campaign is None else (campaign_dir / "survival.png",
                                                         summary_lines(campaign), CAMPAIGN),
                          None if waters is None else (water_png, water_lines(waters)))
    print("\n" + text)
    print("runs, bags and metrics in %s; report %s (%.0f s)" % (args.out, report,
                                                             time.monotonic() - started))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
