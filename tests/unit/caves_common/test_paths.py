"""caves_common.paths: the packages' shared files found in the source tree (an install space's
share/ is tested by tests/robot/test_install.py)."""
import pytest

from caves_common import paths

from conftest import ROOT


def test_the_packages_files_are_found_in_the_source_tree():
    assert paths.package_dir("caves_msgs") == ROOT / "src" / "caves_msgs"
    assert paths.config_file("scenarios", "exp1_nominal.yaml") == \
        ROOT / "src" / "caves_bringup" / "config" / "scenarios" / "exp1_nominal.yaml"
    assert paths.launch_file("auv.launch").is_file()


def test_a_package_that_is_nowhere_is_named():
    with pytest.raises(FileNotFoundError, match="caves_nothing"):
        paths.package_dir("caves_nothing")
