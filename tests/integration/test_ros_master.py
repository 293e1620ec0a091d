"""caves_experiments.runner.ros_master, the roscore every ROS run and test starts: a roscore that
brings its master online and then exits (as one did, finding every package twice) is refused in
seconds, naming its log, instead of leaving the nodes to wait for it for ever."""
import os
import time

import pytest

from caves_experiments.runner import RunError, ros_master


def test_a_roscore_that_exits_after_its_master_came_up_is_refused(tmp_path):
    fake = tmp_path / "bin"
    fake.mkdir()
    # `roscore -p PORT`: the real master for a moment, no rosout, then gone
    (fake / "roscore").write_text("#!/bin/sh\nrosmaster --core -p \"$2\" &\nsleep 2\n"
                                  "kill $!\nexit 1\n")
    (fake / "roscore").chmod(0o755)
    start = time.monotonic()
    with pytest.raises(RunError, match="roscore did not start.*roscore.log"):
        with ros_master(tmp_path, {"PATH": "%s:%s" % (fake, os.environ["PATH"])}):
            pytest.fail("ros_master yielded a master whose roscore is gone")
    assert time.monotonic() - start < 25.0


def test_a_whole_roscore_is_awaited_until_its_rosout_is_up(tmp_path):
    with ros_master(tmp_path) as (_, master):
        assert master.lookupNode("/rosout")
