#!/usr/bin/env python3
"""rostest node: vet_controller refuses a bad configuration at start-up, saying why, exit 1."""
import copy
import os
import signal
import subprocess
import unittest

import rosgraph
import roslib.packages
import rospy
import rostest
import yaml

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CONFIG = os.path.join(ROOT, "config", "vet.yaml")
LAUNCH = os.path.join(ROOT, "launch", "controller.launch")


class ConfigRefusalTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("config_refusal_test")
        with open(CONFIG, encoding="utf-8") as stream:
            cls.tree = yaml.safe_load(stream)
        # the devel-space relay comes first (it runs /usr/bin/python3)
        cls.executable = roslib.packages.find_node("caves_control", "vet_controller")[0]

    def start(self, tree, robot="asv", namespace="/mallard") -> subprocess.CompletedProcess:
        name = "refused_%d" % abs(hash(yaml.safe_dump(tree)) % 100000)
        base = "%s/%s" % (namespace, name)
        rospy.set_param(base + "/vet", tree)
        rospy.set_param(base + "/robot", robot)
        env = dict(os.environ, ROS_MASTER_URI=rosgraph.get_master_uri())
        return subprocess.run([self.executable, "__name:=" + name, "__ns:=" + namespace],
                              capture_output=True, text=True, timeout=30, env=env)

    def assert_refused(self, result: subprocess.CompletedProcess, *phrases: str) -> None:
        output = result.stdout + result.stderr
        self.assertEqual(result.returncode, 1, output)
        self.assertIn("configuration refused", output)
        for phrase in phrases:
            self.assertIn(phrase, output)

    def test_unequal_u_max_is_refused(self) -> None:
        tree = copy.deepcopy(self.tree)
        tree["asv"]["u_max"]["x"] = 0.2
        self.assert_refused(self.start(tree), "asv.u_max.x: must equal auv.u_max.x")

    def test_broken_connectivity_is_refused(self) -> None:
        tree = copy.deepcopy(self.tree)
        tree["asv"]["tag_mount"]["rpy"] = [0.0, 0.0, -1.5707963267948966]
        self.assert_refused(self.start(tree), "eq:connectivity_1", "yaw command")

    def test_wrong_namespace_is_refused(self) -> None:
        self.assert_refused(self.start(copy.deepcopy(self.tree), namespace="/bluerov"),
                            "asv.namespace")

    def test_unknown_robot_is_refused(self) -> None:
        self.assert_refused(self.start(copy.deepcopy(self.tree), robot="rov"), "robot")

    def test_physics_refuses_a_camera_the_render_mode_cannot_draw(self) -> None:
        """The render mode's crops are whole 8x8 JPEG blocks: a 642 px wide camera is refused at
        start-up, naming the size, not a traceback."""
        tree = copy.deepcopy(self.tree)
        tree["camera"]["width"] = 642
        name = "/physics_refused"
        for key, value in (("vet", tree), ("camera_mode", "render"),
                           ("sim_config", os.path.join(ROOT, "config", "sim.yaml")),
                           ("scenario", os.path.join(ROOT, "config", "scenarios",
                                                     "exp2_perturbation.yaml"))):
            rospy.set_param("%s/%s" % (name, key), value)
        env = dict(os.environ, ROS_MASTER_URI=rosgraph.get_master_uri())
        result = subprocess.run([roslib.packages.find_node("caves_sim", "physics")[0],
                                 "__name:=" + name.lstrip("/")],
                                capture_output=True, text=True, timeout=60, env=env)
        self.assert_refused(result, "multiples of 8", "642x480")
        self.assertNotIn("Traceback", result.stdout + result.stderr)

    def launch(self, config_tree, what: str) -> str:
        """roslaunch launch/controller.launch for U with this configuration on the test's master,
        until it is refused (the launch ends) or comes up (then it is stopped): its output."""
        path = "/tmp/caves_config_%d_%s.yaml" % (os.getpid(), what)
        with open(path, "w", encoding="utf-8") as stream:
            yaml.safe_dump(config_tree, stream)
        env = dict(os.environ, ROS_MASTER_URI=rosgraph.get_master_uri())
        launch = subprocess.Popen(["roslaunch", LAUNCH, "robot:=auv", "namespace:=bluerov",
                                   "config:=" + path],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  env=env, start_new_session=True)
        output = []
        try:
            for line in launch.stdout:            # ends when the launch does
                output.append(line)
                if "ready" in line and "vet_controller for auv" in line:
                    break
        finally:
            if launch.poll() is None:
                os.killpg(launch.pid, signal.SIGINT)
            launch.wait(30)
            os.unlink(path)
        return "".join(output)

    def test_each_launch_validates_exactly_the_file_it_was_given(self) -> None:
        """No leftover parameters: a refused launch does not poison the next one, and a key
        missing from a file is not filled in from an earlier launch."""
        unknown = copy.deepcopy(self.tree)
        unknown["tether"]["surprise"] = 1.0
        self.assertIn("tether.surprise: unknown key", self.launch(unknown, "unknown"))
        self.assertIn("vet_controller for auv", self.launch(copy.deepcopy(self.tree), "shipped"))
        missing = copy.deepcopy(self.tree)
        del missing["tether"]["lost_grace_s"]
        self.assertIn("tether.lost_grace_s: missing", self.launch(missing, "missing"))


if __name__ == "__main__":
    rostest.rosrun("caves_tests", "config_refusal", ConfigRefusalTest)
