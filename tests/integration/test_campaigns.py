"""Campaigns beyond one process: a real Dask scheduler with two worker processes gives the same
CSV as the local pool, and an interrupted campaign resumes from its CSV without rerunning the
finished runs."""
import csv
import os
import signal
import subprocess

import pytest
import yaml

from caves_experiments.runner import free_port

from conftest import ROOT

SCENARIOS = ROOT / "config" / "scenarios"


# the tests sharing finished_campaign run in one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group(__name__)


@pytest.fixture(scope="module")
def short_scenario(tmp_path_factory):
    tree = yaml.safe_load((SCENARIOS / "exp2_perturbation.yaml").read_text())
    tree["duration"] = 20.0
    path = tmp_path_factory.mktemp("scenario") / "short.yaml"
    path.write_text(yaml.safe_dump(tree))
    return path


def campaign(scenario, out, *extra, timeout=600):
    result = subprocess.run([str(ROOT / "caves"), "campaign", str(scenario), "--trials", "3",
                             "--seed", "5", "--out", str(out), *extra],
                            capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def rows(out):
    with open(out / "campaign.csv", newline="") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture
def dask_cluster(tmp_path):
    """dask scheduler and dask worker (two worker processes) on a free loopback port."""
    port = free_port()
    address = "tcp://127.0.0.1:%d" % port
    started = []
    try:
        for args in (["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                     ["worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"]):
            with open(tmp_path / ("dask-%s.log" % args[0]), "w") as log:
                started.append(subprocess.Popen(["dask"] + args, stdout=log,
                                                stderr=subprocess.STDOUT,
                                                start_new_session=True))
        yield address
    finally:
        for p in reversed(started):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(started):
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_a_dask_cluster_gives_the_same_csv_as_the_local_pool(short_scenario, dask_cluster,
                                                             tmp_path):
    campaign(short_scenario, tmp_path / "local", "--jobs", "2")
    out = campaign(short_scenario, tmp_path / "cluster", "--cluster", dask_cluster)
    assert "formation kept in" in out
    assert rows(tmp_path / "cluster") == rows(tmp_path / "local")
    assert len(rows(tmp_path / "local")) == 9


def test_an_interrupted_campaign_resumes_without_rerunning_finished_runs(short_scenario, tmp_path):
    whole = tmp_path / "whole"
    campaign(short_scenario, whole, "--jobs", "2")
    cut = tmp_path / "cut"
    campaign(short_scenario, cut, "--jobs", "2")
    kept = rows(cut)[:4]                                      # as if stopped after four runs
    with open(cut / "campaign.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(kept[0]))
        writer.writeheader()
        writer.writerows(kept)
    out = campaign(short_scenario, cut, "--jobs", "2")
    assert "resuming: 4 of 9 runs already in" in out
    assert out.count("] trial ") == 5                         # only the five missing ran
    assert rows(cut) == rows(whole)


def test_another_campaign_in_the_same_directory_is_refused(short_scenario, tmp_path):
    campaign(short_scenario, tmp_path / "c", "--jobs", "2")
    result = subprocess.run([str(ROOT / "caves"), "campaign", str(short_scenario), "--trials", "3",
                             "--seed", "6", "--out", str(tmp_path / "c")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1 and "holds another campaign" in result.stderr


def damaged(text: str, how: str) -> str:
    lines = text.splitlines()
    if how == "renamed column":
        lines[0] = lines[0].replace("force_n", "force")
    elif how == "missing column":
        lines = [",".join(line.split(",")[:-1]) for line in lines]
    elif how == "not a number":
        cells = lines[1].split(",")
        cells[2] = "heavy"
        lines[1] = ",".join(cells)
    elif how == "unknown controller":
        cells = lines[1].split(",")
        cells[1] = "pid"
        lines.append(",".join(cells))
    elif how == "twice":
        lines.append(lines[1])
    elif how == "nul bytes":
        lines[2] = "\x00" * 20
    elif how == "wrong seed":
        cells = lines[1].split(",")
        cells[6] = str(int(cells[6]) + 1)
        lines[1] = ",".join(cells)
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def finished_campaign(short_scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("finished") / "c"
    campaign(short_scenario, out, "--jobs", "2")
    return out


@pytest.mark.parametrize("how", ["renamed column", "missing column", "not a number",
                                 "unknown controller", "twice", "nul bytes", "wrong seed",
                                 "manifest"])
def test_a_damaged_csv_is_refused_in_one_line_and_left_as_it_is(short_scenario, capsys,
                                                                 finished_campaign, tmp_path, how):
    """Resuming from a campaign.csv that is not what the runs wrote used to raise KeyError or
    ValueError, or with an unknown controller print 'resuming: 10 of 9', rewrite the CSV with the
    junk row and crash. Now: one line naming the line and column, exit 1, the CSV untouched.
    (The command's main in this process: the refusal comes before any run.)"""
    import shutil

    from caves_experiments.campaign import main
    out = tmp_path / "c"
    shutil.copytree(finished_campaign, out)
    text = damaged((out / "campaign.csv").read_text(), how)
    (out / "campaign.csv").write_text(text)
    if how == "manifest":
        (out / "campaign.json").write_text("{not json")
    status = main([str(short_scenario), "--trials", "3", "--seed", "5", "--out", str(out)])
    printed = capsys.readouterr()
    lines = printed.err.strip().splitlines()
    assert status == 1 and len(lines) == 1, printed.out + printed.err
    assert ("campaign.json" if how == "manifest" else "campaign.csv") in lines[0]
    assert "resuming" not in printed.out
    assert (out / "campaign.csv").read_text() == text


def test_more_jobs_than_runs_start_no_more_workers_than_runs(short_scenario, tmp_path):
    """--jobs 1000 --trials 1 forked 1,000 workers (3.7 GB, 52 s) for 3 runs."""
    result = subprocess.run([str(ROOT / "caves"), "campaign", str(short_scenario), "--trials", "1",
                             "--jobs", "1000", "--out", str(tmp_path / "c")],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "--jobs 1000: 3 local workers (3 runs to do" in result.stdout
    assert len(rows(tmp_path / "c")) == 3


def test_sigterm_stops_a_campaign_whose_csv_then_resumes(short_scenario, tmp_path):
    """A second campaign on the same --out meanwhile is refused (the two would mix their CSVs);
    SIGTERM stops the workers and exits 143 in one line; the CSV it leaves is whole and the
    same command resumes from it."""
    import time
    out = tmp_path / "c"
    first = subprocess.Popen([str(ROOT / "caves"), "campaign", str(short_scenario), "--trials",
                              "40", "--jobs", "2", "--seed", "5", "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120.0
        while not (out / "campaign.csv").exists() or len(rows(out)) < 3:
            assert first.poll() is None and time.monotonic() < deadline, first.communicate()
            time.sleep(0.2)
        second = subprocess.run([str(ROOT / "caves"), "campaign", str(short_scenario),
                                 "--trials", "40", "--seed", "5", "--out", str(out)],
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == 1 and "in use by another run (pid %d)" % first.pid \
            in second.stderr, second.stderr
        first.send_signal(signal.SIGTERM)
        _, stderr = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 143 and "stopped by SIGTERM" in stderr, stderr
    assert stderr.strip().count("\n") == 0 and "Traceback" not in stderr
    finished = rows(out)
    assert 3 <= len(finished) < 120
    resumed = subprocess.run([str(ROOT / "caves"), "campaign", str(short_scenario), "--trials",
                              "2", "--seed", "5", "--out", str(out)],
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr


def test_a_rendered_campaign_in_murky_water(short_scenario, tmp_path):
    """--camera-mode render --water murky_pond: every variant renders its frames through that
    water and reads them with the robots' detector (in process); an unknown water is refused
    before anything runs."""
    out = tmp_path / "murky"
    result = subprocess.run([str(ROOT / "caves"), "campaign", str(short_scenario), "--trials", "1",
                             "--jobs", "2", "--seed", "5", "--out", str(out), "--camera-mode",
                             "render", "--water", "murky_pond"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    assert [r["status"] for r in rows(out)] == ["ok"] * 3
    variant = yaml.safe_load((out / "trials" / "trial_000" / "scenario.yaml").read_text())
    assert (variant["camera_mode"], variant["water"]) == ("render", "murky_pond")
    bad = subprocess.run([str(ROOT / "caves"), "campaign", str(short_scenario), "--trials", "1",
                          "--out", str(tmp_path / "lake"), "--water", "lake"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 1 and "unknown water 'lake'" in bad.stderr
    assert not (tmp_path / "lake" / "campaign.csv").exists()


def test_a_campaign_in_a_bisected_water(short_scenario, tmp_path, capsys):
    """The water campaign's bisected waters (caves_experiments.water_campaign.between) are
    mappings: every variant carries it, and a mapping the water model refuses stops the
    campaign before anything runs. A water past U's view's reach is warned of once, and run."""
    from caves_common.validation import ConfigError
    from caves_experiments.campaign import run_campaign
    water = {"beam_attenuation_per_m": 4.24, "backscatter_per_m": 4.24}
    found, summary = run_campaign(short_scenario, 1, 1, tmp_path / "c", 5, water=water)
    assert [r["status"] for r in found] == ["ok"] * 3 and summary["vet"]["runs"] == 1
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "U's view, 0.90 m long, is c r = 3.8" in warnings[0]
    variant = yaml.safe_load((tmp_path / "c" / "trials" / "trial_000" / "scenario.yaml")
                             .read_text())
    assert variant["water"] == water
    with pytest.raises(ConfigError, match="beam_attenuation_per_m: must be > 0"):
        run_campaign(short_scenario, 1, 1, tmp_path / "bad", 5,
                     water={"beam_attenuation_per_m": -1.0})
    assert not (tmp_path / "bad" / "campaign.csv").exists()
