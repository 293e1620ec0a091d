"""The layer table of docs/architecture.md ("Layers") against the code: every caves_* import of
every Python file of a package (modules, nodes, scripts; read with ast, not run) is one the table
allows, and each package.xml declares what its package imports and nothing the table forbids."""
import ast
import re
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import Dict, Iterator, Set, Tuple

import pytest

from conftest import ROOT

SRC = ROOT / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())


def layer_table() -> Dict[str, Set[str]]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    table = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| `") and len(cells) == 2:
            table[cells[0].strip("`")] = set(re.findall(r"`([^`]+)`", cells[1]))
    return table


def python_files(package: str) -> Iterator[Path]:
    for path in sorted((SRC / package).rglob("*")):
        if not path.is_file() or "__pycache__" in path.parts:
            continue
        if path.suffix == ".py":
            yield path
        elif not path.suffix and path.read_bytes()[:64].startswith(b"#!") and \
                b"python" in path.read_bytes()[:64]:
            yield path   # nodes/ and scripts/ executables


def imports(path: Path) -> Iterator[Tuple[str, int]]:
    """The top-level caves_* packages ``path`` imports, with their line."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        for name in names:
            if name.split(".")[0].startswith("caves_"):
                yield name.split(".")[0], node.lineno


def declared(package: str) -> Set[str]:
    tree = ElementTree.parse(SRC / package / "package.xml")
    return {e.text.strip() for tag in ("depend", "exec_depend", "build_depend")
            for e in tree.getroot().iter(tag) if e.text and e.text.startswith("caves_")}


@pytest.fixture(scope="module")
def table():
    return layer_table()


def test_the_table_names_every_package(table):
    assert sorted(table) == PACKAGES


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_follow_the_layers(table, package):
    used: Set[str] = set()
    for path in python_files(package):
        for imported, line in imports(path):
            if imported == package:
                continue
            assert imported in table[package], "%s:%d imports %s, which docs/architecture.md " \
                "does not allow %s" % (path.relative_to(ROOT), line, imported, package)
            used.add(imported)
    missing = used - declared(package)
    assert not missing, "%s imports %s but its package.xml does not declare it" % (
        package, ", ".join(sorted(missing)))
    forbidden = declared(package) - table[package]
    assert not forbidden, "%s/package.xml declares %s, against the layers" % (
        package, ", ".join(sorted(forbidden)))


def test_the_checker_sees_an_import(tmp_path):
    """The test itself can fail: an import is found wherever it is written."""
    sample = tmp_path / "x.py"
    sample.write_text("import os\nfrom caves_sim.world import World\n"
                      "def f():\n    import caves_experiments.cli\n")
    assert list(imports(sample)) == [("caves_sim", 2), ("caves_experiments", 4)]
