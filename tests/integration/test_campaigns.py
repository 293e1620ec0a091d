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
