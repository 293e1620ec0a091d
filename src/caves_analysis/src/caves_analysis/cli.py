"""./caves analyze BAG... --out DIR: metrics, figures and (where S saw U) the PnP
reconstruction of U's trajectory for each bag; no ROS install needed (rosbags).

For BAG = X/run.bag the results go to DIR/X/, otherwise to DIR/<bag name>/.
With --robots the bags are one run on the robots (S's bag, and U's if you have it; see
caves_analysis.field_run): metrics and figures go to DIR/.
"""
import argparse
import sys
from pathlib import Path
from typing import Dict

from caves_analysis.analysis import analyze, analyze_field
from caves_analysis.bagio import BagError
from caves_common.config import BREAK_DISTANCE_M
from caves_common.paths import config_file
from caves_common.validation import ConfigError


def print_gaps(metrics: Dict) -> None:
    """One line per topic with gaps (the instants in them are left out of the metrics)."""
    if not metrics["gaps"]:
        print("  every topic complete (no gaps)")
        return
    for topic, c in metrics["topics"].items():
        if c["gaps"]:
            first = c["gap_list"][0]
            longest = max(c["gap_list"], key=lambda g: g["length_s"])
            print("  GAPS %s: %d (%d of ~%d samples missing), first %.3f s long after t = %.3f s, "
                  "longest listed %.3f s" % (topic, c["gaps"], c["missing_samples"],
                                             c["samples"] + c["missing_samples"], first["length_s"],
                                             first["after_s"], longest["length_s"]))


def parser() -> argparse.ArgumentParser:
    cli = argparse.ArgumentParser(prog="caves analyze", description=__doc__.splitlines()[0])
    cli.add_argument("bags", nargs="+", type=Path)
    cli.add_argument("--out", type=Path, required=True)
    cli.add_argument("--config", type=Path, default=config_file("vet.yaml"),
                     help="the VET configuration the run used (mountings, camera)")
    cli.add_argument("--break-distance", type=float, default=BREAK_DISTANCE_M)
    cli.add_argument("--robots", action="store_true",
                     help="the bags are one run on the robots (S's, and U's if given)")
    cli.add_argument("--pose-topic", default="",
                     help="--robots: S's SLAM pose topic in its bag (asv.launch pose_topic; "
                          "default: <S's namespace>/pose)")
    return cli


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.robots:
        args.out.mkdir(parents=True, exist_ok=True)
        try:
            m = analyze_field(args.bags, args.out, args.config, args.pose_topic,
                              args.break_distance)
        except (BagError, ConfigError, ValueError) as error:
            print("caves analyze: %s" % error, file=sys.stderr)
            return 1
        print("run on the robots: %.1f s, estimated max distance %s, formation %s, S lost U for "
              "%.1f s -> %s" % (m["duration_s"], "-" if m["max_estimated_distance_m"] is None else
                                "%.3f m" % m["max_estimated_distance_m"],
                                "BROKEN" if m["formation_broken"] else "kept",
                                m["los_lost_s"]["asv"],
                                args.out))
        print_gaps(m)
        return 0
    status = 0
    for bag in args.bags:
        name = bag.parent.name if bag.name == "run.bag" else bag.stem
        out = args.out / name
        out.mkdir(parents=True, exist_ok=True)
        try:
            m = analyze(bag, out, args.config, args.break_distance, name)
        except (BagError, ConfigError, ValueError) as error:
            print("caves analyze: %s" % error, file=sys.stderr)
            status = 1
            continue
        err = m["pnp_reconstruction"]["error"]
        print("%s: max distance %.3f m, formation %s, PnP %s -> %s" % (
            bag, m["max_projected_distance_m"], "BROKEN" if m["formation_broken"] else "kept",
            "none" if err is None else "RMS %.3f m over %d images" % (err["horizontal_rms_m"],
                                                                      err["samples"]), out))
        print_gaps(m)
    return status


if __name__ == "__main__":
    sys.exit(main())
