"""The analysis of one run, as files: metrics (metrics.json), the PnP reconstruction of U and the
figures. analyze() reads a simulated run's bag, analyze_field() the robots' bags; analysis_of() is
the part after the bag, shared with the experiments (caves_experiments.runner)."""
import json
from pathlib import Path
from typing import Dict

from caves_analysis.field_run import FieldRun, estimated_distance, field_metrics
from caves_analysis.figures import all_figures, field_overview, tether
from caves_analysis.metrics import MetricParams, metrics_of
from caves_analysis.pnp import reconstruct_auv, reconstruction_error
from caves_analysis.run_data import RunData, Topics
from caves_common.config import BREAK_DISTANCE_M, VetConfig, load_config
from caves_common.files import write_atomically


def analysis_of(run: RunData, out: Path, config: VetConfig, break_m: float = BREAK_DISTANCE_M,
                title: str = "") -> Dict:
    """Metrics, the PnP reconstruction of U and the figures (written to ``out``) of one run."""
    metrics = metrics_of(run, MetricParams.of(config, break_m))
    rec = reconstruct_auv(run.asv_pose, run.asv_detections, config)
    metrics["pnp_reconstruction"] = {"samples": int(len(rec.t)),
                                     "error": reconstruction_error(run, rec)}
    figures = all_figures(run, out, break_m, title)
    metrics["figures"] = {k: str(v.name) for k, v in figures.items()}
    return metrics


def analyze(bag: Path, out: Path, config_path: Path, break_m: float = BREAK_DISTANCE_M,
            title: str = "") -> Dict:
    """A simulated run's bag; one whose analysed topics have stamps out of order (duplicated
    messages, a clock gone back: caves_analysis.pairing.order) is refused, no metrics written."""
    config = load_config(str(config_path))
    run = RunData.load(bag, Topics.of(config))
    faulty = [c for c in run.coverage.values() if c.order.faults]
    if faulty:
        raise ValueError("%s: stamps out of order, no metrics written: %s"
                         % (bag, "; ".join(c.describe() for c in faulty)))
    metrics = analysis_of(run, out, config, break_m, title)
    write_atomically(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    return metrics


def analyze_field(bags, out: Path, config_path: Path, pose_topic: str,
                  break_m: float = BREAK_DISTANCE_M) -> Dict:
    """A run on the robots: PnP-estimated distance, line of sight, the mission (field_run)."""
    config = load_config(str(config_path))
    run = FieldRun.load(bags, Topics.of(config, pose_topic))
    rec = reconstruct_auv(run.asv_pose, run.asv_detections, config)
    metrics = field_metrics(run, rec, MetricParams.of(config, break_m))
    figures = {"overview": field_overview(run, rec, estimated_distance(run, rec),
                                          out / "field_overview.png", break_m),
               "tether": tether(run, out / "tether.png")}
    metrics["figures"] = {k: v.name for k, v in figures.items()}
    write_atomically(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    return metrics
