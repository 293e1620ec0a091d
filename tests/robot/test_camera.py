"""caves_vision/CameraDriver and the detector in one nodelet manager (launch/camera.launch), fed a
video file written here with a rendered tag36h11 tag: real capture (OpenCV), real libapriltag."""
import subprocess

import pytest

from caves_experiments.runner import _stop

from conftest import ROOT, await_true, write_tag_video

CENTRE, SIDE = (400.0, 200.0), 120.0


@pytest.fixture
def video(tmp_path):
    return write_tag_video(tmp_path / "tag0.avi", 0, CENTRE, SIDE)


def launch_camera(env, tmp_path, device):
    with open(tmp_path / "camera.log", "w") as log:
        return subprocess.Popen(["roslaunch", str(ROOT / "launch" / "camera.launch"), "robot:=auv",
                                 "namespace:=bluerov", "device:=%s" % device, "loop:=true"],
                                stdout=log, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)


def test_frames_from_the_driver_are_detected_in_the_same_manager(ros, tmp_path, video):
    import rosgraph
    import rospy
    from sensor_msgs.msg import CameraInfo

    from caves_msgs.msg import TagDetectionArray
    got = {"detections": [], "info": []}
    subs = [rospy.Subscriber("/bluerov/tag_detections", TagDetectionArray,
                             lambda m: got["detections"].append((rospy.get_time(), m))),
            rospy.Subscriber("/bluerov/camera/camera_info", CameraInfo,
                             lambda m: got["info"].append(m))]
    launch = launch_camera(ros, tmp_path, video)
    try:
        # start-up (roslaunch, the config check, the manager and its two nodelets) may take long
        # on a loaded machine; the frames' rate is asserted once they flow
        log = tmp_path / "camera.log"
        await_true(lambda: got["detections"], 60.0, "the first detection array", log=log)
        await_true(lambda: len(got["detections"]) >= 60, 30.0,
                   lambda: "60 detection arrays (%d came)" % len(got["detections"]), log=log)
        arrays = [m for _, m in got["detections"]]
        assert all(len(m.detections) == 1 and m.detections[0].id == 0 for m in arrays[5:])
        centre = arrays[-1].detections[0].centre
        assert abs(centre.x - CENTRE[0]) < 1.0 and abs(centre.y - CENTRE[1]) < 1.0
        assert arrays[-1].header.frame_id == "bluerov/camera_optical_frame"
        assert (arrays[-1].image_width, arrays[-1].image_height) == (640, 480)
        times = [t for t, _ in got["detections"][-40:]]
        rate = (len(times) - 1) / (times[-1] - times[0])
        assert 20.0 < rate < 40.0, "frames at %.1f Hz, not about 30" % rate
        info = got["info"][-1]
        assert list(info.K) == [533.0, 0.0, 319.5, 0.0, 533.0, 239.5, 0.0, 0.0, 1.0]
        # one process: the manager both publishes the frames and holds the detector reading them
        publishers, subscribers, _ = rosgraph.Master("/robot_tests").getSystemState()
        topic = "/bluerov/camera/image_raw"
        assert dict(publishers).get(topic) == ["/bluerov/vision_manager"], publishers
        assert "/bluerov/vision_manager" in dict(subscribers)[topic]
    finally:
        for sub in subs:
            sub.unregister()
        _stop(launch)


def test_a_missing_camera_is_an_error_on_diagnostics_not_a_crash(ros, tmp_path):
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    errors = []

    def on_diag(msg):
        errors.extend(s.message for s in msg.status if "camera" in s.name and s.level == 2)

    sub = rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag)
    launch = launch_camera(ros, tmp_path, "/dev/video97")
    try:
        await_true(lambda: any("cannot open /dev/video97" in e for e in errors), 20.0,
                   "the device error on diagnostics", log=tmp_path / "camera.log")
        assert launch.poll() is None
    finally:
        sub.unregister()
        _stop(launch)
