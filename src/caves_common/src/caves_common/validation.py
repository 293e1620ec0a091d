"""Validation of configuration trees (YAML or rosparam): each error names its dotted key.

Files are read with bounded work (load_yaml): a regular file of at most MAX_YAML_BYTES whose
tree, with every alias expanded, has at most MAX_YAML_NODES nodes; a YAML alias bomb (a few
hundred bytes that expand to billions of nodes) is refused before anything walks it. Values in
error messages are shown abbreviated (brief), never expanded in full.
"""
import math
import os
import reprlib
import stat
from typing import Any, Dict, Mapping, Sequence, Tuple

import yaml

MAX_YAML_BYTES = 1 << 20      # 1 MiB: the largest shipped file is under 4 KiB
MAX_YAML_NODES = 100_000      # expanded: a scenario of 1,000 perturbations has ~12,000
_BRIEF = reprlib.Repr()
_BRIEF.maxlevel, _BRIEF.maxlist, _BRIEF.maxtuple, _BRIEF.maxdict = 2, 4, 4, 4
_BRIEF.maxstring, _BRIEF.maxother, _BRIEF.maxlong = 60, 60, 40
BRIEF_CHARS = 160


class ConfigError(ValueError):
    pass


def brief(value: Any) -> str:
    """repr() bounded in size and in work, whatever the value (a shared, deeply nested tree is
    cut at two levels and four items a level, the text at BRIEF_CHARS)."""
    try:
        text = _BRIEF.repr(value)
    except ValueError:   # an integer too long to print (Python's 4,300-digit limit)
        text = "an integer of %d bits" % value.bit_length() if isinstance(value, int) \
            else "a %s" % type(value).__name__
    return text if len(text) <= BRIEF_CHARS else text[:BRIEF_CHARS - 3] + "..."


def _key(key: Any) -> str:
    return key if isinstance(key, str) and len(key) <= BRIEF_CHARS else brief(key)


def mapping(node: Any, path: str, required: Sequence[str], optional: Sequence[str] = ()
            ) -> Mapping[str, Any]:
    if not isinstance(node, Mapping):
        raise ConfigError("%s: expected a mapping, got %s" % (path or "<root>", brief(node)))
    prefix = path + "." if path else ""
    for key in node:
        if key not in required and key not in optional:
            raise ConfigError("%s%s: unknown key (allowed: %s)"
                              % (prefix, _key(key), ", ".join(list(required) + list(optional))))
    for key in required:
        if key not in node:
            raise ConfigError("%s%s: missing" % (prefix, key))
    return node


def number(node: Mapping[str, Any], key: str, path: str, minimum: float = -math.inf,
           positive: bool = False) -> float:
    value = node[key]
    where = "%s.%s" % (path, key) if path else key
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError("%s: expected a finite number, got %s" % (where, brief(value)))
    if positive and value <= 0.0:
        raise ConfigError("%s: must be > 0, got %r" % (where, value))
    if value < minimum:
        raise ConfigError("%s: must be >= %g, got %r" % (where, minimum, value))
    return float(value)


def integer(node: Mapping[str, Any], key: str, path: str, minimum: int = 0) -> int:
    value = node[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError("%s.%s: expected an integer >= %d, got %s"
                          % (path, key, minimum, brief(value)))
    return value


def vector(node: Mapping[str, Any], key: str, path: str, size: int) -> Tuple[float, ...]:
    value = node[key]
    where = "%s.%s" % (path, key)
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ConfigError("%s: expected a list of %d numbers, got %s" % (where, size, brief(value)))
    return tuple(number({str(i): v for i, v in enumerate(value)}, str(i), where)
                 for i in range(size))


def boolean(node: Mapping[str, Any], key: str, path: str) -> bool:
    value = node[key]
    if not isinstance(value, bool):
        raise ConfigError("%s.%s: expected true or false, got %s" % (path, key, brief(value)))
    return value


def load_yaml(path: str, what: str = "") -> Any:
    """The YAML tree of a file; an unreadable, invalid or too large file (not a regular file,
    over MAX_YAML_BYTES, or over MAX_YAML_NODES nodes with its aliases expanded) is a
    ConfigError saying which and naming the limit."""
    name = "%s %s" % (what, path) if what else str(path)
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise ConfigError("cannot read %s: not a regular file" % name)
        if info.st_size > MAX_YAML_BYTES:
            raise ConfigError("%s is %d bytes: over the limit of %d" % (name, info.st_size,
                                                                        MAX_YAML_BYTES))
        with open(path, encoding="utf-8") as stream:
            text = stream.read(MAX_YAML_BYTES + 1)
    except OSError as error:
        raise ConfigError("cannot read %s: %s" % (name, error)) from error
    except UnicodeDecodeError as error:
        raise ConfigError("%s is not UTF-8 text: %s" % (name, error)) from error
    if len(text.encode("utf-8")) > MAX_YAML_BYTES:
        raise ConfigError("%s is over the limit of %d bytes" % (name, MAX_YAML_BYTES))
    return load_yaml_text(text, name)


def load_yaml_text(text: str, name: str = "YAML") -> Any:
    """The tree of a YAML text, with load_yaml's limit on the expanded size."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, {}) > MAX_YAML_NODES:
            raise ConfigError("%s: its tree, aliases expanded, is over the limit of %d nodes "
                              "(a YAML alias bomb?)" % (name, MAX_YAML_NODES))
        return loader.construct_document(node)
    except yaml.YAMLError as error:
        raise ConfigError("%s is not valid YAML: %s" % (name, error)) from error
    except (ValueError, OverflowError) as error:   # e.g. an integer of over 4,300 digits
        raise ConfigError("%s holds a value that cannot be read: %s" % (name, error)) from error
    except RecursionError as error:
        raise ConfigError("%s is nested too deeply" % name) from error
    finally:
        loader.dispose()


def _expanded_size(node: yaml.Node, sizes: Dict[int, float]) -> float:
    """Nodes in the tree with every alias expanded, each shared node counted once per use
    (memoised, so linear in the file), counted up to MAX_YAML_NODES + 1; a recursive alias
    counts as over the limit."""
    key = id(node)
    if key in sizes:
        return sizes[key]
    sizes[key] = math.inf               # on the current path: reaching it again is recursion
    total = 1.0
    if isinstance(node, yaml.SequenceNode):
        for child in node.value:
            total += _expanded_size(child, sizes)
    elif isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            total += _expanded_size(k, sizes) + _expanded_size(v, sizes)
    sizes[key] = min(total, MAX_YAML_NODES + 1.0)
    return sizes[key]
