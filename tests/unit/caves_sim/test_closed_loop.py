"""The in-process loop (world, cameras and the pure controllers) for a seed. The outcomes of the
paper's experiments are judged through ROS in tests/integration/test_scenarios.py, which also
holds that loop's trace equal to the ROS run's; what is left here is the loop's own determinism."""
import numpy as np

from caves_sim.closed_loop import run

from conftest import scenario


def test_deterministic_for_a_seed(config, sim_config):
    first, again = (run(config, sim_config, scenario("exp2_perturbation"), "vet")
                    for _ in range(2))
    assert np.array_equal(np.array(again.auv), np.array(first.auv))
    assert np.array_equal(np.array(again.asv), np.array(first.asv))
