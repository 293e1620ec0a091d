"""One simulated run through MAVLink end to end, as on the robots: controller -> cmd_vel -> PX4
bridge -> UDP -> fake PX4 -> stub physics, and U's depth and attitude back the same way
(`./caves run --fcu mavlink`, real time, the engage node arming both)."""
import numpy as np
import pytest

from caves_analysis.bagio import read_topics
from test_scenarios import caves_run


@pytest.fixture(scope="module")
def mavlink_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mavlink_exp1")
    return out, caves_run(out, "exp1_nominal", "vet", "--fcu", "mavlink")


def test_the_vet_mission_completes_through_mavlink(mavlink_run):
    _, m = mavlink_run
    assert m["fcu"] == "mavlink"
    assert m["fcu_inactive_frames"] == {"auv": 0, "asv": 0}, "a fake PX4 was not armed in OFFBOARD"
    assert m["fcu_ignored_setpoints"] == {"auv": 0, "asv": 0}
    assert m["mission_completed"] and not m["formation_broken"]
    assert m["max_projected_distance_m"] < 0.2


def test_the_robots_reach_the_goal_and_u_holds_its_depth(mavlink_run):
    out, _ = mavlink_run
    s = read_topics(out / "run.bag", ["/sim/auv/ground_truth", "/sim/asv/ground_truth", "/bluerov/depth"])
    for topic in ("/sim/auv/ground_truth", "/sim/asv/ground_truth"):
        p = s[topic].messages[-1].pose.pose.position
        assert [p.x, p.y] == pytest.approx([1.0, 1.0], abs=0.1), topic
    assert s["/sim/auv/ground_truth"].messages[-1].pose.pose.position.z == pytest.approx(-1.0, abs=0.05)


def test_u_depth_comes_from_pressure_over_mavlink_and_matches_the_truth(mavlink_run):
    out, _ = mavlink_run
    s = read_topics(out / "run.bag", ["/sim/auv/ground_truth", "/bluerov/depth"])
    truth, depth = s["/sim/auv/ground_truth"], s["/bluerov/depth"]
    assert len(depth.messages) > 20 * 30   # SCALED_PRESSURE2 at 20 Hz for the 40 s run
    z_true = np.interp(depth.stamps, truth.stamps, [m.pose.pose.position.z for m in truth.messages])
    z = np.array([m.z for m in depth.messages])
    assert np.max(np.abs(z - z_true)) < 0.01
