"""Shared fixtures: the shipped configuration, and detections made by projecting a real tag."""
import copy
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
for package in ("caves_common", "caves_control", "caves_sim", "caves_analysis", "caves_bridge",
                "caves_experiments"):
    sys.path.insert(0, str(ROOT / "src" / package / "src"))
CONFIG_PATH = ROOT / "config" / "vet.yaml"


@pytest.fixture(scope="session")
def config_tree():
    with open(CONFIG_PATH, encoding="utf-8") as stream:
        return yaml.safe_load(stream)


@pytest.fixture
def tree(config_tree):
    """A fresh, mutable copy of config/vet.yaml."""
    return copy.deepcopy(config_tree)


@pytest.fixture(scope="session")
def sim_config():
    from caves_sim.sim_config import load_sim_config
    return load_sim_config(str(ROOT / "config" / "sim.yaml"))


def scenario(name: str, **changes):
    """A shipped scenario, optionally with fields replaced."""
    import dataclasses

    from caves_sim.scenario import load_scenario
    loaded = load_scenario(str(ROOT / "config" / "scenarios" / (name + ".yaml")))
    return dataclasses.replace(loaded, **changes) if changes else loaded


@pytest.fixture(scope="session")
def config(config_tree):
    from caves_common.config import parse_config
    return parse_config(config_tree)


@pytest.fixture(scope="session")
def paper_config(config_tree):
    """config/vet.yaml with recovery.enabled: false (the paper's Algorithm I only)."""
    from caves_common.config import parse_config
    tree = copy.deepcopy(config_tree)
    tree["recovery"]["enabled"] = False
    return parse_config(tree)


def edit_tree(tree, dotted: str, value) -> None:
    """Set (or, with value KeyError, delete) the key at a dotted path; numbers index lists."""
    node = tree
    *path, last = dotted.split(".")
    for key in path:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if value is KeyError:
        del node[last]
    else:
        node[last] = value


def assert_refused(parse, tree, key: str, value, message: str) -> None:
    """parse(tree) with ``key`` set to ``value`` raises a ConfigError containing ``message``."""
    from caves_common.validation import ConfigError
    edit_tree(tree, key, value)
    with pytest.raises(ConfigError) as error:
        parse(tree)
    assert message in str(error.value)

