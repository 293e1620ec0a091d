"""Scenario variants judged in process (caves_experiments.campaign.inprocess_metrics: the
in-process loop and the bag's metrics code). tests/integration/test_scenarios.py holds the
in-process loop equal to the ROS run (1e-9 m), so a variant needs no roscore of its own."""
import yaml

from caves_experiments.campaign import inprocess_metrics

from conftest import ROOT


def test_exp2_mirrored_push_recovers_within_5_s():
    """exp2's push the other way (+x): U's camera loses S on the other side, and recovery
    brings it back as fast."""
    tree = yaml.safe_load((ROOT / "config" / "scenarios" / "exp2_perturbation.yaml").read_text())
    (push,) = [p for p in tree["perturbations"] if p["force"] == [-15.0, 0.0, 0.0]]
    push["force"] = [15.0, 0.0, 0.0]
    m = inprocess_metrics(tree, "vet")
    assert m["perturbation_start_s"] is not None and not m["formation_broken"]
    assert m["recovery_time_s"] is not None and m["recovery_time_s"] <= 5.0
