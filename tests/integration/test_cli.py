"""./caves: with no command it exits 2 and prints every command's usage, from its own parser."""
import subprocess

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
