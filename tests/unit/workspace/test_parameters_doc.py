"""docs/parameters.md against the shipped YAML files: every key of every file is documented in
that file's section, and every documented key names keys that exist (or is marked optional).

A documented key is a backticked dotted pattern in a table's first column: `{a,b}` gives
alternatives for a segment, `<name>` stands for any one segment, and a key covers its subtree."""
import itertools
import re
from pathlib import Path
from typing import Dict, Iterator, List, Tuple

import pytest
import yaml

from conftest import ROOT

DOC = ROOT / "docs" / "parameters.md"
SECTIONS = {   # section title -> the files it documents
    "config/vet.yaml": ["config/vet.yaml"],
    "config/detector.yaml": ["config/detector.yaml"],
    "config/bridge.yaml": ["config/bridge.yaml"],
    "config/mission.yaml": ["config/mission.yaml"],
    "config/sim.yaml": ["config/sim.yaml"],
    "Scenarios (config/scenarios/*.yaml)": sorted(
        str(p.relative_to(ROOT)) for p in (ROOT / "config" / "scenarios").glob("*.yaml")),
}


def dotted(node, prefix: Tuple[str, ...] = ()) -> Iterator[Tuple[str, ...]]:
    """Every leaf key of a YAML tree, as its path of segments (lists are leaves)."""
    if isinstance(node, dict) and node:
        for key, value in node.items():
            yield from dotted(value, prefix + (str(key),))
    elif prefix:
        yield prefix


def expand(pattern: str) -> List[Tuple[str, ...]]:
    """`a.{b,c}.<x>` -> [(a, b, <x>), (a, c, <x>)]."""
    segments = re.findall(r"\{[^}]*\}|[^.{}]+", pattern)
    choices = [s[1:-1].split(",") if s.startswith("{") else [s] for s in segments]
    return [tuple(c.strip() for c in combo) for combo in itertools.product(*choices)]


def covers(pattern: Tuple[str, ...], key: Tuple[str, ...]) -> bool:
    return len(pattern) <= len(key) and all(
        p == k or (p.startswith("<") and p.endswith(">")) for p, k in zip(pattern, key))


def sections() -> Dict[str, List[Tuple[List[Tuple[str, ...]], str]]]:
    """Per section: the rows of its key tables (a first column headed "key"), each with its key
    patterns and its meaning."""
    out: Dict[str, List[Tuple[List[Tuple[str, ...]], str]]] = {}
    title, keyed = "", False
    for line in DOC.read_text().splitlines():
        if line.startswith("## "):
            title = line[3:].strip()
            out[title] = []
        elif line.startswith("| ") and not line.startswith("| `"):
            keyed = line.split("|")[1].strip() == "key"   # a table's header
        elif line.startswith("| `") and title and keyed:
            cells = [c.strip() for c in line.strip("|").split("|")]
            patterns = [p for token in re.findall(r"`([^`]+)`", cells[0]) for p in expand(token)]
            out[title].append((patterns, cells[-1]))
    return out


@pytest.fixture(scope="module")
def documented():
    return sections()


@pytest.mark.parametrize("title", sorted(SECTIONS))
def test_every_shipped_key_is_documented(documented, title):
    assert title in documented, "docs/parameters.md has no section %r" % title
    patterns = [p for row, _ in documented[title] for p in row]
    for name in SECTIONS[title]:
        for key in dotted(yaml.safe_load((ROOT / name).read_text())):
            assert any(covers(p, key) for p in patterns), \
                "%s: %s is not in docs/parameters.md" % (name, ".".join(key))


@pytest.mark.parametrize("title", sorted(SECTIONS))
def test_every_documented_key_exists(documented, title):
    keys = [k for name in SECTIONS[title]
            for k in dotted(yaml.safe_load((ROOT / name).read_text()))]
    for patterns, meaning in documented.get(title, []):
        if meaning.startswith("optional"):
            continue
        for p in patterns:
            assert any(covers(p, k) for k in keys), \
                "docs/parameters.md, %s: %s names no key of %s" % (title, ".".join(p),
                                                                    ", ".join(SECTIONS[title]))


def test_the_checker_sees_a_missing_key(tmp_path):
    """The test itself can fail: a key absent from the page is reported."""
    assert not any(covers(p, ("tether", "not_a_key")) for row, _ in sections()["config/vet.yaml"]
                   for p in row)
    assert covers(expand("profiles.<profile>.firmware")[0],
                  ("profiles", "ardusub", "firmware", "THR_DZ"))
    assert expand("{auv,asv}.u_max.{x,y}") == [("auv", "u_max", "x"), ("auv", "u_max", "y"),
                                              ("asv", "u_max", "x"), ("asv", "u_max", "y")]
    assert list(dotted(yaml.safe_load("a: {b: 1, c: [1, 2]}"))) == [("a", "b"), ("a", "c")]
    assert Path(DOC).exists()
