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


def test_a_rendered_run_is_the_same_without_the_searches_of_frames_without_the_tag(
        config, sim_config, monkeypatch):
    """Render mode tells the detector when the partner's tag is out of the image (its full-frame
    searches of a frame, and of a mean, without the tag are skipped): a run whose robots lose
    each other from view is, command for command, the run in which every frame is searched."""
    from caves_common.validation import load_yaml
    from caves_sim import render
    from caves_sim.scenario import parse_scenario
    from caves_vision.detector import load_params

    from conftest import ROOT
    tree = load_yaml(str(ROOT / "config" / "scenarios" / "exp2_perturbation.yaml"))
    push = {"robot": "auv", "when": {"time": 1.0}, "force": [22.0, 12.0, 0.0], "duration": 2.0}
    dropout = {"camera": "auv", "start": 6.0, "duration": 1.5}   # glare: no tag either
    pushed = parse_scenario(dict(tree, duration=12.0, dropouts=[dropout], perturbations=[push]))
    params = load_params(str(ROOT / "config" / "detector.yaml"))
    out_of_view = []
    rendered = render.Renderer.render

    def counted(self, view, dropped):
        image = rendered(self, view, dropped)
        out_of_view.append(not self.tag_in_image)
        return image

    monkeypatch.setattr(render.Renderer, "render", counted)
    told = run(config, sim_config, pushed, "baseline", "render", sim_config.water("murky_pond"),
               params)
    assert 200 < sum(out_of_view) < len(out_of_view) - 200   # both kinds of frame, many of each
    assert 0 < sum(told.los["auv"]) < len(told.los["auv"])
    searched = run(config, sim_config, pushed, "baseline", "render",
                   sim_config.water("murky_pond"), params, search_out_of_view=True)
    for r in ("auv", "asv"):
        assert np.array_equal(np.array(told.commands[r]), np.array(searched.commands[r])), r
        assert told.los[r] == searched.los[r], r
    assert np.array_equal(np.array(told.auv), np.array(searched.auv))
