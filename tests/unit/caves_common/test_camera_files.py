"""The robots' camera calibration files (config/cameras/, for the camera driver's camera_info) must
describe the camera config/vet.yaml's tether law and connectivity check assume."""
import pytest
import yaml

from caves_common.config import parse_config

from conftest import CONFIG_PATH, ROOT


@pytest.mark.parametrize("robot", ["bluerov", "mallard"])
def test_calibration_file_matches_the_vet_camera(robot):
    camera = parse_config(yaml.safe_load(CONFIG_PATH.read_text())).camera
    calibration = yaml.safe_load((ROOT / "config" / "cameras" / ("%s.yaml" % robot)).read_text())
    size = (calibration["image_width"], calibration["image_height"])
    assert size == (camera.width, camera.height)
    fx, _, cx, _, fy, cy, *_ = calibration["camera_matrix"]["data"]
    assert (fx, fy, cx, cy) == (camera.fx, camera.fy, camera.cx, camera.cy)
    assert calibration["projection_matrix"]["data"][0] == camera.fx
