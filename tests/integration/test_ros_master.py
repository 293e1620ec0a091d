"""caves_experiments.runner.ros_master, the roscore every ROS run and test starts: a roscore that
brings its master online and then exits (as one did, finding every package twice) is refused in
seconds, naming its log, instead of leaving the nodes to wait for it for ever."""
import os
import time

import pytest

from caves_experiments.runner import RunError, descendants, node_pid, ros_master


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


def test_a_node_gives_its_own_pid_and_an_unknown_one_is_refused(tmp_path):
    with ros_master(tmp_path) as (_, master):
        assert node_pid(master, "/rosout") in descendants(os.getpid())
        with pytest.raises(RunError, match="cannot ask /no_such_node for its pid"):
            node_pid(master, "/no_such_node")



@pytest.fixture(params=["another master", "a node's XML-RPC server", "a plain HTTP server"])
def taken_port(request, tmp_path):
    """A port already served: by a running roscore, by an XML-RPC server that is no master
    (every rospy node runs one on a port of its own), or by a server that speaks no XML-RPC."""
    if request.param == "another master":
        with ros_master(tmp_path) as (env, _):
            yield int(env["ROS_MASTER_URI"].rsplit(":", 1)[1])
        return
    import threading
    from http.server import BaseHTTPRequestHandler, HTTPServer
    from xmlrpc.server import SimpleXMLRPCServer
    server = (SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False)
              if request.param == "a node's XML-RPC server"
              else HTTPServer(("127.0.0.1", 0), BaseHTTPRequestHandler))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield server.server_address[1]
    finally:
        server.shutdown()
        server.server_close()


def test_a_port_served_by_another_is_left_for_a_fresh_one(taken_port, tmp_path, monkeypatch):
    """Test workers and runs start masters and nodes side by side: a port that free_port gave
    but another process bound first must not be taken for this roscore's master."""
    import caves_experiments.runner as runner
    ports = iter([taken_port])
    free = runner.free_port
    monkeypatch.setattr(runner, "free_port", lambda: next(ports, None) or free())
    (tmp_path / "mine").mkdir()
    with ros_master(tmp_path / "mine") as (env, master):
        assert env["ROS_MASTER_URI"] != "http://127.0.0.1:%d" % taken_port
        assert master.getPid() in runner.descendants(os.getpid())
        assert master.lookupNode("/rosout")
