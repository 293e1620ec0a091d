"""./caves: with no command it exits 2 and prints every command's usage, from its own parser;
every path ends with one clear line and stops everything it started (issue 19)."""
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from caves_analysis.cli import parser as analyze
from caves_experiments.campaign import parser as campaign
from caves_experiments.runner import parser as run

from conftest import ROOT


def test_usage_names_every_option_of_every_command():
    done = subprocess.run([str(ROOT / "caves")], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "no command given" in done.stderr
    usage = done.stderr
    assert "usage: caves detect" in usage and "--refine-edges" in usage
    for name, make in (("run", run), ("analyze", analyze), ("campaign", campaign)):
        assert "usage: caves %s" % name in usage
        options = [o for action in make()._actions for o in action.option_strings
                   if o.startswith("--") and o != "--help"]
        assert options
        missing = [o for o in options if o not in usage]
        assert not missing, "%s: %s not in the usage" % (name, missing)
    assert "Traceback" not in usage


def test_an_unknown_command_exits_2_with_the_usage():
    done = subprocess.run([str(ROOT / "caves"), "fly"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "unknown command 'fly'" in done.stderr
    assert "usage: caves campaign" in done.stderr


@pytest.mark.parametrize("command", ["run", "campaign"])
def test_help_prints_the_usage(command):
    """The arguments reached catkin's setup script: 'usage:: command not found' instead."""
    done = subprocess.run([str(ROOT / "caves"), command, "--help"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.startswith("usage: caves %s" % command)
    assert "command not found" not in done.stdout + done.stderr


def caves(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([str(ROOT / "caves")] + list(args), capture_output=True, text=True,
                          timeout=timeout)


def one_line_refusal(done: subprocess.CompletedProcess, *words: str) -> None:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1 and len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr and all(w in lines[0] for w in words), lines[0]


def test_an_out_that_is_a_file_or_cannot_be_made_is_one_line(tmp_path, capsys):
    """(The commands' mains in this process: the refusal comes before anything starts.)"""
    from caves_experiments.campaign import main as campaign
    from caves_experiments.runner import main as run
    scenario = str(ROOT / "config" / "scenarios" / "exp1_nominal.yaml")
    afile = tmp_path / "afile"
    afile.write_text("x")
    for main, args, words in (
            (run, ["--out", str(afile)], "is a file"),
            (run, ["--out", str(afile / "sub")], "cannot be created"),
            (run, ["--out", "/proc/caves_out"], "cannot be created"),
            (campaign, ["--trials", "1", "--out", str(afile)], "is a file")):
        status = main([scenario] + args)
        one_line_refusal(subprocess.CompletedProcess([], status, "", capsys.readouterr().err),
                         words)


def test_an_alias_bomb_scenario_is_refused_in_one_line(tmp_path):
    from hostile import BOMB
    path = tmp_path / "bomb.yaml"
    path.write_text(BOMB + (ROOT / "config" / "scenarios" / "exp1_nominal.yaml").read_text()
                    .replace("seed:", "old_seed:") + "seed: *h\n")
    one_line_refusal(caves("run", str(path), "--out", str(tmp_path / "o"), timeout=60),
                     "alias bomb", "100000")


def long_scenario(tmp_path: Path) -> Path:
    """exp1 for 20 minutes of simulated time: still running when the test signals it."""
    tree = yaml.safe_load((ROOT / "config" / "scenarios" / "exp1_nominal.yaml").read_text())
    tree["duration"] = 1200.0
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(tree))
    return path


def started_run(tmp_path: Path, out: Path) -> subprocess.Popen:
    """./caves run on a long scenario, once its physics node is stepping frames."""
    # SIGINT as a terminal delivers it: a suite started in a shell's background job would hand
    # its children SIGINT ignored, and Python keeps an inherited SIG_IGN
    run = subprocess.Popen([str(ROOT / "caves"), "run", str(long_scenario(tmp_path)), "--out",
                            str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    launch_log = out / "logs" / "launch.log"
    deadline = time.monotonic() + 120.0
    while not (launch_log.exists() and " frames" in launch_log.read_text()):
        assert run.poll() is None, run.communicate()
        assert time.monotonic() < deadline, "the run did not start stepping"
        time.sleep(0.2)
    return run


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_everything_and_leaves_a_closed_partial_bag(tmp_path, sig):
    """SIGTERM (what timeout and CI send) used to leave roscore, roslaunch and every node
    running; SIGINT took 12.6 s and left run.bag unindexed. Now: every process stopped, exit
    128 + signal, one line, the bag closed and named partial, no metrics. A second run on the
    same --out meanwhile is refused, naming the first one."""
    from caves_experiments.runner import _proc_stat, descendants
    out = tmp_path / "out"
    run = started_run(tmp_path, out)
    try:
        if sig == signal.SIGTERM:
            one_line_refusal(caves("run", str(long_scenario(tmp_path)), "--out", str(out)),
                             "in use by another run", "pid %d" % run.pid)
        below = descendants(run.pid)
        assert len(below) >= 5, below          # roscore, rosmaster, rosout, roslaunch, nodes...
        run.send_signal(sig)
        _, stderr = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 128 + sig, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "stopped by %s" % signal.Signals(sig).name in lines[0], stderr
    alive = [p for p, start in below.items() if (_proc_stat(p) or (0, ""))[1] == start]
    assert not alive, "still running: %s" % alive
    assert not (out / "run.bag").exists() and not (out / "metrics.json").exists()
    analysed = caves("analyze", str(out / "run.partial.bag"), "--out", str(tmp_path / "a"))
    assert analysed.returncode == 0, analysed.stderr
