"""One simulated run through MAVLink end to end, as on the robots: controller -> cmd_vel -> PX4
bridge -> UDP -> fake PX4 -> stub physics, and U's depth and attitude back the same way
(`./caves run --fcu mavlink`, real time, the engage node arming both)."""
import numpy as np
import pytest
from test_scenarios import caves_run

from caves_analysis.bagio import read_topics

# the tests sharing mavlink_run run in one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group(__name__)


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
    s = read_topics(out / "run.bag",
                    ["/sim/auv/ground_truth", "/sim/asv/ground_truth", "/bluerov/depth"])
    for topic in ("/sim/auv/ground_truth", "/sim/asv/ground_truth"):
        p = s[topic].messages[-1].pose.pose.position
        assert [p.x, p.y] == pytest.approx([1.0, 1.0], abs=0.1), topic
    final = s["/sim/auv/ground_truth"].messages[-1].pose.pose.position
    assert final.z == pytest.approx(-1.0, abs=0.05)


def test_u_depth_comes_from_pressure_over_mavlink_and_matches_the_truth(mavlink_run):
    out, _ = mavlink_run
    s = read_topics(out / "run.bag", ["/sim/auv/ground_truth", "/bluerov/depth"])
    truth, depth = s["/sim/auv/ground_truth"], s["/bluerov/depth"]
    assert len(depth.messages) > 20 * 30   # SCALED_PRESSURE2 at 20 Hz for the 40 s run
    z_true = np.interp(depth.stamps, truth.stamps, [m.pose.pose.position.z for m in truth.messages])
    z = np.array([m.z for m in depth.messages])
    assert np.max(np.abs(z - z_true)) < 0.01


def split_by_robot(bag, out_dir):
    """The simulated run's bag as the two robots would have recorded it (auv/asv.launch): each
    robot's own topics only, no ground truth."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag1 import Writer

    from caves_analysis.bagio import typestore
    store = typestore()
    bags = {}
    with AnyReader([bag], default_typestore=store) as reader:
        for ns in ("bluerov", "mallard"):
            bags[ns] = out_dir / ("%s.bag" % ns)
            mine = [c for c in reader.connections if c.topic.startswith("/%s/" % ns)]
            with Writer(bags[ns]) as writer:
                conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=store)
                         for c in mine}
                for c, t, raw in reader.messages(connections=mine):
                    writer.write(conns[c.id], t, raw)
    return bags


def test_the_robots_bags_analyse_like_the_ground_truth(mavlink_run, tmp_path):
    """./caves analyze --robots on the robots' own bags: the PnP-estimated distance agrees with the
    simulator's ground truth, the mission and U's depth are read as they were."""
    import json
    import subprocess

    from conftest import ROOT
    out, truth = mavlink_run
    bags = split_by_robot(out / "run.bag", tmp_path)
    result = subprocess.run([str(ROOT / "caves"), "analyze", "--robots", str(bags["mallard"]),
                             str(bags["bluerov"]), "--out", str(tmp_path / "field")],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    m = json.loads((tmp_path / "field" / "metrics.json").read_text())
    # the maximum over ~1200 images of PnP (9 mm RMS, docs/analysis.md) and S's noisy SLAM pose
    assert m["max_estimated_distance_m"] == pytest.approx(truth["max_projected_distance_m"],
                                                          abs=0.03)
    assert m["mission_completed"] and not m["formation_broken"]
    assert m["los_lost_s"] == {"auv": 0.0, "asv": 0.0}
    assert m["auv_depth_m"]["mean"] == pytest.approx(-1.0, abs=0.05)
    assert m["duration_s"] == pytest.approx(40.0, abs=0.5)
    for name in m["figures"].values():
        assert (tmp_path / "field" / name).stat().st_size > 10000
    # S's bag alone is enough for the distance; U's bag alone is refused with the reason
    alone = subprocess.run([str(ROOT / "caves"), "analyze", "--robots", str(bags["bluerov"]),
                            "--out", str(tmp_path / "u_only")], capture_output=True, text=True)
    assert alone.returncode == 1 and "S's bag is needed" in alone.stderr


def test_a_hole_in_the_robots_bag_is_reported_and_left_out(mavlink_run, tmp_path):
    """Half a second of S's SLAM pose lost by its recorder: --robots names the topic and the hole,
    and the images of those instants have no pose to pair with, so they are left out."""
    import json
    import subprocess

    from bag_factory import copy_with_hole
    from conftest import ROOT
    out, truth = mavlink_run
    bags = split_by_robot(out / "run.bag", tmp_path)
    holed = copy_with_hole(bags["mallard"], tmp_path / "mallard_holed.bag", "/mallard/pose",
                           19.99, 20.49)                       # frames 600-614
    result = subprocess.run([str(ROOT / "caves"), "analyze", "--robots", str(holed),
                             "--out", str(tmp_path / "field")], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "GAPS /mallard/pose: 1 (15 of ~1200 samples missing)" in result.stdout
    m = json.loads((tmp_path / "field" / "metrics.json").read_text())
    pose = m["topics"]["/mallard/pose"]
    assert pose["gaps"] == 1 and pose["gap_list"][0]["after_s"] == pytest.approx(19.9667, abs=1e-3)
    seen = sum(1 for msg in read_topics(holed, ["/mallard/tag_detections"])[
        "/mallard/tag_detections"].messages if msg.detections)
    assert m["reconstructed_images"] == m["paired_images"] == seen - 15
    assert m["max_estimated_distance_m"] == pytest.approx(truth["max_projected_distance_m"],
                                                          abs=0.03)


@pytest.mark.parametrize("auv, asv", [("ardusub", "ardurover")])
def test_exp1_completes_through_the_stock_autopilots(tmp_path, auv, asv):
    """The robots' stock firmware as its source behaves (the fakes' own loops closing depth,
    attitude and yaw), the bridges speaking each one's messages. The stock PX4 UUV pair is flown
    by make demo (real time: one pair here keeps make test within its budget); its bridge and
    loops are tested end to end in tests/robot/test_autopilots.py."""
    m = caves_run(tmp_path, "exp1_nominal", "vet", "--fcu", "mavlink", "--auv-autopilot", auv,
                  "--asv-autopilot", asv)
    assert m["autopilots"] == {"auv": auv, "asv": asv}
    assert m["fcu_inactive_frames"] == {"auv": 0, "asv": 0}, "an FCU was not engaged"
    assert m["fcu_ignored_setpoints"] == {"auv": 0, "asv": 0}
    assert m["mission_completed"] and not m["formation_broken"]
    assert m["max_projected_distance_m"] < 0.2
