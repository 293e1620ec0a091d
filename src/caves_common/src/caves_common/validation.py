"""Validation of configuration trees (YAML or rosparam): each error names its dotted key."""
import math
from typing import Any, Mapping, Sequence, Tuple

import yaml


class ConfigError(ValueError):
    pass


def mapping(node: Any, path: str, required: Sequence[str], optional: Sequence[str] = ()
            ) -> Mapping[str, Any]:
    if not isinstance(node, Mapping):
        raise ConfigError("%s: expected a mapping, got %r" % (path or "<root>", node))
    prefix = path + "." if path else ""
    for key in node:
        if key not in required and key not in optional:
            raise ConfigError("%s%s: unknown key (allowed: %s)"
                              % (prefix, key, ", ".join(list(required) + list(optional))))
    for key in required:
        if key not in node:
            raise ConfigError("%s%s: missing" % (prefix, key))
    return node


def number(node: Mapping[str, Any], key: str, path: str, minimum: float = -math.inf,
           positive: bool = False) -> float:
    value = node[key]
    where = "%s.%s" % (path, key) if path else key
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError("%s: expected a finite number, got %r" % (where, value))
    if positive and value <= 0.0:
        raise ConfigError("%s: must be > 0, got %r" % (where, value))
    if value < minimum:
        raise ConfigError("%s: must be >= %g, got %r" % (where, minimum, value))
    return float(value)


def integer(node: Mapping[str, Any], key: str, path: str, minimum: int = 0) -> int:
    value = node[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError("%s.%s: expected an integer >= %d, got %r" % (path, key, minimum, value))
    return value


def vector(node: Mapping[str, Any], key: str, path: str, size: int) -> Tuple[float, ...]:
    value = node[key]
    where = "%s.%s" % (path, key)
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ConfigError("%s: expected a list of %d numbers, got %r" % (where, size, value))
    return tuple(number({str(i): v for i, v in enumerate(value)}, str(i), where)
                 for i in range(size))


def boolean(node: Mapping[str, Any], key: str, path: str) -> bool:
    value = node[key]
    if not isinstance(value, bool):
        raise ConfigError("%s.%s: expected true or false, got %r" % (path, key, value))
    return value


def load_yaml(path: str, what: str = "") -> Any:
    """The YAML tree of a file; an unreadable or invalid file is a ConfigError saying which."""
    name = "%s %s" % (what, path) if what else str(path)
    try:
        with open(path, encoding="utf-8") as stream:
            return yaml.safe_load(stream)
    except OSError as error:
        raise ConfigError("cannot read %s: %s" % (name, error)) from error
    except yaml.YAMLError as error:
        raise ConfigError("%s is not valid YAML: %s" % (name, error)) from error
