#!/usr/bin/env python3
"""rostest node: caves_vision/TagDetector, in a nodelet manager or as its standalone node
(~standalone), fed rendered frames at 30 Hz (a frame once the last is answered, so that a busy
machine slows the pace rather than the detector dropping frames: it keeps only the newest)."""
import subprocess
import unittest

import cv2
import numpy as np
import roslib.packages
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image

from caves_common.frames import image_square as square
from caves_control.tag_geometry import tag_geometry
from caves_msgs.msg import TagDetectionArray
from caves_vision.tag_image import draw_tag

from ros_helpers import Collector, wait_connected, wait_connected_subscriber

W, H = 640, 480
TAG = 1


def frame(i: int):
    """Frame i of a tag moving and turning across a textured background, with its corners."""
    rng = np.random.default_rng(i)
    image = cv2.GaussianBlur(rng.integers(60, 200, (H, W), dtype=np.uint8), (0, 0), 4)
    corners = square(150.0 + 4.0 * i, 140.0 + 2.0 * i, 60.0 + 0.3 * i, 0.02 * i)
    draw_tag(image, TAG, corners)
    return image, corners


def image_msg(pixels: np.ndarray, stamp: rospy.Time, encoding: str = "mono8") -> Image:
    msg = Image()
    msg.header.stamp, msg.header.frame_id = stamp, "camera_optical_frame"
    msg.height, msg.width = pixels.shape[:2]
    msg.encoding = encoding
    msg.step = pixels.strides[0]
    msg.data = pixels.tobytes()
    return msg


def answered(messages, stamp):
    return next((m for m in messages if m.header.stamp == stamp), None)


class DetectorNodeletTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("detector_nodelet_test")
        cls.pub = rospy.Publisher("/camera/image", Image, queue_size=100)
        cls.detections = Collector("/tag_detections", TagDetectionArray)
        cls.diagnostics = Collector("/diagnostics", DiagnosticArray)
        assert wait_connected(cls.pub, 30.0), "the nodelet did not subscribe to /camera/image"
        # the first frames also connect our tag_detections subscription
        stamp = rospy.Time.now()
        while not cls.detections.wait_for(lambda m: len(m) > 0, 0.2):
            cls.pub.publish(image_msg(frame(0)[0], rospy.Time.now()))
            assert rospy.Time.now() - stamp < rospy.Duration(30.0), "no tag_detections"

    def paced(self, images, hz: float = 30.0):
        """Publishes the images at hz, each once the last is answered; their stamps."""
        rate = rospy.Rate(hz)
        stamps = []
        for pixels in images:
            stamps.append(rospy.Time.now())
            self.pub.publish(image_msg(pixels, stamps[-1]))
            self.assertTrue(self.detections.wait_for(
                lambda m: answered(m, stamps[-1]) is not None, 10.0),
                "frame %d was not answered" % (len(stamps) - 1))
            rate.sleep()
        return stamps

    def max_corner_error(self, message, corners) -> float:
        self.assertEqual(len(message.detections), 1)
        d = message.detections[0]
        self.assertEqual(d.id, TAG)
        return max(np.hypot(p.x - x, p.y - y) for p, (x, y) in zip(d.corners, corners))

    def test_1_every_frame_answered_at_30_hz(self) -> None:
        frames = [frame(i) for i in range(90)]
        stamps = self.paced(pixels for pixels, _ in frames)
        messages = self.detections.snapshot()
        for stamp, (_, corners) in zip(stamps, frames):
            m = answered(messages, stamp)
            self.assertEqual(m.header.frame_id, "camera_optical_frame")
            self.assertEqual((m.image_width, m.image_height), (W, H))
            self.assertLess(self.max_corner_error(m, corners), 0.5)
            d = m.detections[0]
            self.assertAlmostEqual(d.centre.x, np.mean([c[0] for c in corners]), delta=0.3)
            # eq:dim_image exists twice, in the detector (C++) and the controller (Python,
            # caves_control.tag_geometry): on the same corners they agree to rounding
            g = tag_geometry([(c.x, c.y) for c in d.corners])
            np.testing.assert_allclose(
                [d.centre.x, d.centre.y, d.side_px, d.diagonal_px, d.yaw_rad],
                [g.centre[0], g.centre[1], g.side_px, g.diagonal_px, g.yaw_rad], rtol=0, atol=1e-9)

    def test_2_colour_encodings(self) -> None:
        pixels, corners = frame(10)
        bgr = np.ascontiguousarray(np.dstack([pixels, pixels, pixels]))
        for encoding in ("bgr8", "rgb8"):
            stamp = rospy.Time.now()
            self.pub.publish(image_msg(bgr, stamp, encoding))
            self.assertTrue(self.detections.wait_for(lambda m: answered(m, stamp) is not None))
            self.assertLess(self.max_corner_error(answered(self.detections.snapshot(), stamp),
                                                  corners), 0.5)

    def test_3_unsupported_encoding_is_skipped(self) -> None:
        bad = rospy.Time.now()
        self.pub.publish(image_msg(np.zeros((H, W, 2), np.uint8), bad, "mono16"))
        good = bad + rospy.Duration(0.01)
        self.pub.publish(image_msg(frame(5)[0], good))
        self.assertTrue(self.detections.wait_for(lambda m: answered(m, good) is not None))
        self.assertIsNone(answered(self.detections.snapshot(), bad))

    def test_3b_images_too_small_for_a_tag_do_not_kill_the_manager(self) -> None:
        """An rgb8 image of width 0 (cvtColor threw, aborting the manager) and mono8 1x1, 640x1,
        3x3 images (libapriltag segfaulted): skipped, counted in the diagnostics, and the next
        frame is detected as usual."""
        def too_small(messages):
            return sum(int(kv.value) for m in messages for s in m.status
                       if s.name.endswith("processing time") for kv in s.values
                       if kv.key == "frames too small for a tag")
        n = len(self.diagnostics.snapshot())
        empty = Image()
        empty.header.stamp, empty.encoding = rospy.Time.now(), "rgb8"
        empty.width, empty.height = 0, 480
        self.pub.publish(empty)
        # each answered (empty) before the next: frames that come while one is searched are dropped
        self.paced(np.full(shape, 128, np.uint8) for shape in ((1, 1), (1, 640), (3, 3), (4, 4)))
        good = rospy.Time.now() + rospy.Duration(0.01)
        self.pub.publish(image_msg(frame(5)[0], good))
        self.assertTrue(self.detections.wait_for(lambda m: answered(m, good) is not None))
        self.assertEqual(len(answered(self.detections.snapshot(), good).detections), 1)
        deadline = rospy.get_time() + 10.0
        while too_small(self.diagnostics.snapshot()[n:]) < 4:   # diagnostics come at 1 Hz
            self.pub.publish(image_msg(frame(5)[0], rospy.Time.now()))
            self.assertLess(rospy.get_time(), deadline, "no 'frames too small' in diagnostics")
            rospy.rostime.wallsleep(0.05)

    def test_4_debug_image_only_while_subscribed(self) -> None:
        def statuses(messages):
            return [{kv.key: kv.value for kv in s.values} for m in messages for s in m.status
                    if s.name.endswith("processing time")]
        # frames with nobody on ~debug_image: the diagnostics count no debug image
        n = len(self.diagnostics.snapshot())
        rate = rospy.Rate(30)
        while not self.diagnostics.wait_for(lambda m: len(m) > n + 1, 0.01):
            self.pub.publish(image_msg(frame(3)[0], rospy.Time.now()))
            rate.sleep()
        quiet = statuses(self.diagnostics.snapshot()[n + 1:])
        self.assertTrue(quiet and all(int(s["frames"]) > 0 for s in quiet))
        self.assertTrue(all(s["debug images"] == "0" for s in quiet), quiet)
        debug = Collector("/tag_detector/debug_image", Image)
        deadline = rospy.get_time() + 10.0
        while not debug.wait_for(lambda m: len(m) >= 3, 0.05):
            self.pub.publish(image_msg(frame(3)[0], rospy.Time.now()))
            self.assertLess(rospy.get_time(), deadline, "no debug image while subscribed")
        shown = debug.snapshot()[-1]
        self.assertEqual((shown.encoding, shown.width, shown.height), ("bgr8", W, H))

    def test_4b_a_rendered_murky_sequence_is_tracked(self) -> None:
        """S's camera filming U's tag (id 1) through murky_pond water (c 3/m, 8 % of the
        contrast left at 0.85 m): the frames as the physics node renders them, at 30 Hz; the
        nodelet (config/detector.yaml through detector.launch) finds the tag in nearly every
        frame through its low-contrast stage (counted in its diagnostics)."""
        from caves_common.config import load_config
        from caves_sim.cameras import Camera
        from caves_sim.render import Renderer
        from caves_sim.sim_config import load_sim_config
        root = roslib.packages.get_pkg_dir("caves_tests") + "/../.."
        vet = load_config(root + "/config/vet.yaml")
        sim = load_sim_config(root + "/config/sim.yaml")
        camera = Camera(vet, sim.cameras, "asv", [])
        renderer = Renderer(camera, sim, sim.water("murky_pond"), 4)
        views = [camera.view((0.1 + 0.002 * i, 0.001 * i, 0.0, 0.0, 0.0, 0.01 * i),
                             (0.1, 0.0, -1.0, 0.0, 0.0, 0.0)) for i in range(60)]
        n = len(self.diagnostics.snapshot())
        stamps = self.paced(renderer.render(view, False) for view in views)
        messages = self.detections.snapshot()
        found = 0
        for stamp, view in zip(stamps, views):
            m = answered(messages, stamp)
            found += any(d.id == TAG and max(np.hypot(p.x - x, p.y - y) for p, (x, y) in
                                              zip(d.corners, view.corners)) < 3.0
                         for d in m.detections)
        self.assertGreaterEqual(found, 54, "the tag in %d of 60 murky frames" % found)
        deadline = rospy.get_time() + 10.0
        while not any(kv.key == "frames through the low-contrast stage" and int(kv.value) > 0
                      for d in self.diagnostics.snapshot()[n:] for st in d.status
                      for kv in st.values):
            self.pub.publish(image_msg(renderer.render(views[-1], False), rospy.Time.now()))
            self.assertLess(rospy.get_time(), deadline, "no low-contrast frames in diagnostics")
            rospy.rostime.wallsleep(0.05)

    def test_4bb_a_tag_without_a_quad_is_acquired_by_its_code(self) -> None:
        """Tag 1 at 5 grey levels of contrast, blurred by 2 px, under noise of 3 (the gtest's
        case), in one of four places in turn, so that neither the window nor the mean of frames
        holds it: libapriltag's passes find it in 33 of 40 such frames, with acquisition by the
        code 40 (measured through caves_vision.detector). Frames until the diagnostics count one
        acquired by its code."""
        rng = np.random.default_rng(5)
        places = []
        for k in range(4):
            drawn = np.full((H, W), 255, np.uint8)
            draw_tag(drawn, TAG, square(200.0 + 240.0 * (k % 2), 150.0 + 180.0 * (k // 2), 70.0,
                                        0.25))
            places.append(cv2.GaussianBlur(128.0 + (drawn.astype(float) - 128.0) * 5.0 / 255.0,
                                           (0, 0), 2.0))
        n = len(self.diagnostics.snapshot())
        deadline = rospy.get_time() + 20.0
        k = 0
        while not any(kv.key == "frames with a tag acquired by its code" and int(kv.value) > 0
                      for d in self.diagnostics.snapshot()[n:] for st in d.status
                      for kv in st.values):
            noisy = np.clip(places[k % 4] + rng.normal(0.0, 3.0, (H, W)) + 0.5, 0, 255)
            self.pub.publish(image_msg(noisy.astype(np.uint8), rospy.Time.now()))
            self.assertLess(rospy.get_time(), deadline, "no frame acquired by its code")
            k += 1
            rospy.rostime.wallsleep(0.05)

    def test_4bc_a_long_loss_searches_in_turn(self) -> None:
        """Tag-free murky frames, one after another: after low_contrast_frames of them searched
        with every full-frame search, the diagnostics count frames searched with those searches
        in turn (docs/vision.md, "Lost: the stages in turn")."""
        rng = np.random.default_rng(11)
        background = cv2.GaussianBlur(rng.normal(150.0, 6.0, (H, W)), (0, 0), 8.0)
        n = len(self.diagnostics.snapshot())
        deadline = rospy.get_time() + 30.0
        while not any(kv.key == "frames lost, the full-frame searches in turn" and int(kv.value) > 0
                      for d in self.diagnostics.snapshot()[n:] for st in d.status
                      for kv in st.values):
            noisy = np.clip(background + rng.normal(0.0, 3.0, (H, W)) + 0.5, 0, 255)
            self.pub.publish(image_msg(noisy.astype(np.uint8), rospy.Time.now()))
            self.assertLess(rospy.get_time(), deadline, "no frame searched in turn")
            rospy.rostime.wallsleep(0.05)

    def test_4c_slow_frames_leave_no_backlog(self) -> None:
        """Frames that come while one is searched wait one deep. Nine tag-free low-contrast
        frames of four times the robots' pixels (each searched whole through the low-contrast
        stage, ~80 ms here: far longer than it takes to send one), sent at once, and then one
        with the tag: the detector answers the frame it began with (two, if the second came
        before it began), then the newest. With a queue of 5 it answered five of the nine (the
        first and the last four), one by one, before the newest."""
        rng = np.random.default_rng(7)
        background = cv2.GaussianBlur(rng.normal(150.0, 6.0, (2 * H, 2 * W)), (0, 0), 8.0)
        stale = [np.clip(background + rng.normal(0.0, 3.0, background.shape), 0, 255)
                 .astype(np.uint8) for _ in range(9)]
        newest, corners = frame(30)
        first = rospy.Time.now()
        stamps = [first + rospy.Duration(0.001 * k) for k in range(10)]
        for stamp, pixels in zip(stamps, stale + [newest]):
            self.pub.publish(image_msg(pixels, stamp))
        self.assertTrue(self.detections.wait_for(
            lambda m: answered(m, stamps[-1]) is not None, 30.0), "the newest frame unanswered")
        messages = self.detections.snapshot()
        late = [s for s in stamps[:-1] if answered(messages, s) is not None]
        self.assertLessEqual(len(late), 2, "%d of 9 stale frames answered" % len(late))
        self.assertLess(self.max_corner_error(answered(messages, stamps[-1]), corners), 0.5)

    def test_5_invalid_parameter_refuses_the_load(self) -> None:
        if rospy.get_param("~standalone", False):
            # the standalone node refuses to start, naming the parameter
            node = roslib.packages.find_node("caves_vision", "tag_detector_node")[0]
            result = subprocess.run([node, "__name:=bad_detector", "_decimate:=0.5"],
                                    capture_output=True, text=True, timeout=30)
            self.assertNotEqual(result.returncode, 0)
            self.assertIn("invalid parameter ~decimate", result.stdout + result.stderr)
            return
        rosout = Collector("/rosout", Log)  # every node publishes its log here
        self.assertTrue(wait_connected_subscriber(rosout))
        result = subprocess.run(
            ["/usr/lib/nodelet/nodelet", "load", "caves_vision/TagDetector", "/vision_manager",
             "__name:=bad_detector", "_decimate:=0.5"],
            capture_output=True, text=True, timeout=30)
        self.assertNotEqual(result.returncode, 0)
        self.assertIn("Failed to load nodelet", result.stdout + result.stderr)
        # the manager says why, naming the parameter
        self.assertTrue(rosout.wait_for(lambda m: any(
            "invalid parameter ~decimate" in x.msg for x in m), 10.0))


if __name__ == "__main__":
    rostest.rosrun("caves_tests", "detector_nodelet", DetectorNodeletTest)
