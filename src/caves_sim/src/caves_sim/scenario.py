"""Scenario files (config/scenarios/*.yaml): public interface, validated, errors name the key.

    name, duration (s), seed, camera_mode (geometric | render), parameters (sim | tank),
    auv: {initial: [x, y, z, roll, pitch, yaw]}, asv: {initial: [x, y, yaw]},
    mission: {type: goal, goal: [x, y, yaw]} | {type: waypoints, points: [[x, y, yaw], ...]}
             | {type: lawnmower, spacing, margin},
    perturbations: [{robot, when: {time: t} | {y_above: y} | {y_below: y} | {x_above: x}
                     | {x_below: x}, force: [fx, fy, fz] (N, world), duration (s)}],
    currents: [{robot, velocity: [vx, vy, vz]}]  (m/s, world),
    dropouts: [{camera: auv | asv, start, duration} | {camera, probability}]
Optional: break_distance_m (caves_common.config.BREAK_DISTANCE_M), description, water (a
preset of config/sim.yaml by name, or a mapping with beam_attenuation_per_m and any of
caves_sim.water.OPTIONAL; the sim's default).
The work a file can ask for is bounded (limits named in the error): duration at most
MAX_DURATION_S, at most MAX_EVENTS perturbations, currents, dropouts or waypoints each, lawnmower
lanes at least MIN_LANE_SPACING_M apart.
"""
from dataclasses import dataclass
from typing import Any, Sequence, Tuple, Union

from caves_common.config import BREAK_DISTANCE_M, ROBOTS
from caves_common.validation import ConfigError, brief, load_yaml, mapping, number, vector
from caves_sim.water import Water, parse_water

TRIGGERS = ("time", "y_above", "y_below", "x_above", "x_below")
# One simulated hour: 108,000 frames, a bag of about 6 GB at the recorded 1.6 MB/s (the longest
# shipped scenario, exp3, is 240 s). Longer is a campaign of shorter runs, not one run.
MAX_DURATION_S = 3600.0
MAX_EVENTS = 1000           # per list: each is checked every frame
MAX_DESCRIPTION = 10_000    # characters
MIN_LANE_SPACING_M = 0.05   # a lawnmower's lanes: far narrower than either robot (0.34 m, 1 m)


@dataclass(frozen=True)
class Mission:
    type: str
    points: Tuple[Tuple[float, ...], ...] = ()   # goal or waypoints
    spacing: float = 0.0
    margin: float = 0.0


@dataclass(frozen=True)
class Perturbation:
    robot: str
    trigger: str          # one of TRIGGERS
    value: float
    force: Tuple[float, ...]
    duration: float


@dataclass(frozen=True)
class Current:
    robot: str
    velocity: Tuple[float, ...]


@dataclass(frozen=True)
class Dropout:
    camera: str
    start: float = 0.0
    duration: float = 0.0
    probability: float = 0.0   # per frame, for random loss


@dataclass(frozen=True)
class Scenario:
    name: str
    duration: float
    seed: int
    camera_mode: str
    parameters: str
    auv_initial: Tuple[float, ...]
    asv_initial: Tuple[float, ...]
    mission: Mission
    perturbations: Tuple[Perturbation, ...]
    currents: Tuple[Current, ...]
    dropouts: Tuple[Dropout, ...]
    break_distance_m: float = BREAK_DISTANCE_M
    description: str = ""
    water: Union[None, str, Water] = None   # None: config/sim.yaml's default (SimConfig.water)


def _choice(node, key: str, path: str, choices: Sequence[str]) -> str:
    value = node[key]
    if value not in choices:
        raise ConfigError("%s%s: expected one of %s, got %s"
                          % (path + "." if path else "", key, " | ".join(choices), brief(value)))
    return value


def _list(node, key: str) -> list:
    value = node.get(key, [])
    if value is None:
        return []
    if not isinstance(value, list):
        raise ConfigError("%s: expected a list, got %s" % (key, brief(value)))
    if len(value) > MAX_EVENTS:
        raise ConfigError("%s: %d entries, over the limit of %d" % (key, len(value), MAX_EVENTS))
    return value


def _mission(node: Any) -> Mission:
    if not isinstance(node, dict) or "type" not in node:
        raise ConfigError("mission.type: missing (goal | waypoints | lawnmower)")
    kind = _choice(node, "type", "mission", ("goal", "waypoints", "lawnmower"))
    if kind == "goal":
        node = mapping(node, "mission", ("type", "goal"))
        return Mission(kind, (vector(node, "goal", "mission", 3),))
    if kind == "waypoints":
        node = mapping(node, "mission", ("type", "points"))
        points = node["points"]
        if not isinstance(points, list) or not points:
            raise ConfigError("mission.points: expected a non-empty list of [x, y, yaw]")
        if len(points) > MAX_EVENTS:
            raise ConfigError("mission.points: %d waypoints, over the limit of %d"
                              % (len(points), MAX_EVENTS))
        return Mission(kind, tuple(vector({"p": p}, "p", "mission.points[%d]" % i, 3)
                                   for i, p in enumerate(points)))
    node = mapping(node, "mission", ("type", "spacing", "margin"))
    spacing = number(node, "spacing", "mission", positive=True)
    if spacing < MIN_LANE_SPACING_M:
        raise ConfigError("mission.spacing: %g m is under the limit of %g m (lanes narrower than "
                          "that are no survey, and a 1e-9 m spacing asked for a billion lanes)"
                          % (spacing, MIN_LANE_SPACING_M))
    return Mission(kind, (), spacing, number(node, "margin", "mission", 0.0))


def _perturbation(node: Any, path: str) -> Perturbation:
    node = mapping(node, path, ("robot", "when", "force", "duration"))
    when = node["when"]
    if not isinstance(when, dict) or len(when) != 1 or next(iter(when)) not in TRIGGERS:
        raise ConfigError("%s.when: expected exactly one of %s, got %s"
                          % (path, " | ".join(TRIGGERS), brief(when)))
    trigger = next(iter(when))
    return Perturbation(_choice(node, "robot", path, ROBOTS), trigger,
                        number(when, trigger, path + ".when"), vector(node, "force", path, 3),
                        number(node, "duration", path, positive=True))


def _dropout(node: Any, path: str) -> Dropout:
    if isinstance(node, dict) and "probability" in node:
        node = mapping(node, path, ("camera", "probability"))
        p = number(node, "probability", path, 0.0)
        if p > 1.0:
            raise ConfigError("%s.probability: must be in [0, 1], got %g" % (path, p))
        return Dropout(_choice(node, "camera", path, ROBOTS), probability=p)
    node = mapping(node, path, ("camera", "start", "duration"))
    return Dropout(_choice(node, "camera", path, ROBOTS), number(node, "start", path, 0.0),
                   number(node, "duration", path, positive=True))


def parse_scenario(tree: Any) -> Scenario:
    tree = mapping(tree, "", ("name", "duration", "seed", "camera_mode", "parameters", "auv", "asv",
                              "mission"),
                   ("perturbations", "currents", "dropouts", "break_distance_m", "description",
                    "water"))
    name = tree["name"]
    if not isinstance(name, str) or not name or len(name) > 200:
        raise ConfigError("name: expected a non-empty string of at most 200 characters")
    seed = tree["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise ConfigError("seed: expected an integer in [0, 2^32), got %s" % brief(seed))
    description = tree.get("description", "")
    if not isinstance(description, str) or len(description) > MAX_DESCRIPTION:
        raise ConfigError("description: expected text of at most %d characters, got %s"
                          % (MAX_DESCRIPTION, brief(description)))
    duration = number(tree, "duration", "", positive=True)
    if duration > MAX_DURATION_S:
        raise ConfigError("duration: %g s is over the limit of %g s (split a longer mission "
                          "into several runs)" % (duration, MAX_DURATION_S))
    auv = mapping(tree["auv"], "auv", ("initial",))
    asv = mapping(tree["asv"], "asv", ("initial",))
    auv_initial = vector(auv, "initial", "auv", 6)
    if auv_initial[2] > 0.0:
        raise ConfigError("auv.initial: z is up with the surface at 0, so it must be <= 0, got %g"
                          % auv_initial[2])
    water = tree.get("water")
    if water is not None and not isinstance(water, str):
        water = parse_water(water, "water")
    elif isinstance(water, str) and not water.isidentifier():
        raise ConfigError("water: expected a preset name or a mapping, got %s" % brief(water))
    currents = []
    for i, c in enumerate(_list(tree, "currents")):
        path = "currents[%d]" % i
        c = mapping(c, path, ("robot", "velocity"))
        currents.append(Current(_choice(c, "robot", path, ROBOTS), vector(c, "velocity", path, 3)))
    return Scenario(
        name=name, duration=duration, seed=seed,
        camera_mode=_choice(tree, "camera_mode", "", ("geometric", "render")),
        parameters=_choice(tree, "parameters", "", ("sim", "tank")),
        auv_initial=auv_initial, asv_initial=vector(asv, "initial", "asv", 3),
        mission=_mission(tree["mission"]),
        perturbations=tuple(_perturbation(p, "perturbations[%d]" % i)
                            for i, p in enumerate(_list(tree, "perturbations"))),
        currents=tuple(currents),
        dropouts=tuple(_dropout(d, "dropouts[%d]" % i)
                       for i, d in enumerate(_list(tree, "dropouts"))),
        break_distance_m=number(tree, "break_distance_m", "", positive=True)
        if "break_distance_m" in tree else BREAK_DISTANCE_M,
        description=description,
        water=water,
    )


def load_scenario(path: str) -> Scenario:
    return parse_scenario(load_yaml(path, "scenario"))


def triggered(p: Perturbation, time: float, position: Sequence[float]) -> bool:
    """Whether perturbation p's trigger holds at this time and position."""
    x, y = position[0], position[1]
    return {"time": time >= p.value, "y_above": y > p.value, "y_below": y < p.value,
            "x_above": x > p.value, "x_below": x < p.value}[p.trigger]
