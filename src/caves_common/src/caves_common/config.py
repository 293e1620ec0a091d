"""The VET configuration (config/vet.yaml): parsed into typed objects and validated at start-up.

Every error is a ConfigError naming the offending key by its dotted path, e.g.
``parameter_sets.tank.tether.k_safe_p: K_s|p (0.9) must be below K_e|p (0.8)``.
"""
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Sequence, Tuple

from caves_common.frames import PinholeCamera, Pose
from caves_common.validation import (
    ConfigError,
    boolean,
    integer,
    load_yaml,
    mapping,
    number,
    vector,
)

ROBOTS = ("auv", "asv")
# each robot's camera and the robot whose tag it looks at
VIEWS = (("auv", "asv"), ("asv", "auv"))
AUV_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
# the simulator's ground truth and disturbances of each robot (published by the physics node,
# read by the analysis)
SIM_TRUTH_TOPIC = "/sim/%s/ground_truth"
SIM_DISTURBANCE_TOPIC = "/sim/%s/disturbance"
MAP_FRAME = "map"            # REP 105's world-fixed frame: S's SLAM map, the tank's world frame
BASE_LINK = "base_link"
CAMERA_FRAME = "camera_optical_frame"
TAG_FRAME = "tag"

ASV_AXES = ("x", "y", "yaw")
# The projected U-S distance beyond which the formation counts as broken (docs/analysis.md): the
# scenarios' default break_distance_m and the metrics'.
BREAK_DISTANCE_M = 0.6


@dataclass(frozen=True)
class TetherGains:
    k_safe_p: float      # K_s|p
    k_elastic_p: float   # K_e|p
    k_elastic_d: float   # K_e|d
    k_yaw: float         # K_psi
    u_max_x: float       # C_u_max|x, m/s
    u_max_y: float       # C_u_max|y, m/s
    u_max_yaw: float     # rad/s


@dataclass(frozen=True)
class RecoveryConfig:
    enabled: bool          # false: the paper's Algorithm I only (hold, then release)
    drift_decay_s: float   # T: the other robot's relative velocity at loss decays with this
    give_up_s: float       # after this long without the tag: hold station, with a warning


def _mounting(node: Any, path: str) -> Pose:
    node = mapping(node, path, ("xyz", "rpy"))
    return Pose.from_xyz_rpy(vector(node, "xyz", path, 3), vector(node, "rpy", path, 3))


@dataclass(frozen=True)
class Gains:
    """One of the paper's parameter sets."""
    k_safe_p: float
    k_elastic_p: float
    k_elastic_d: float
    k_yaw: float
    auv_kp: float
    auv_kd: float
    asv_kp: float
    asv_kd: float


@dataclass(frozen=True)
class TetherTiming:
    lost_grace_s: float       # hold the last tether command this long after the tag is lost
    rate_filter_tau_s: float  # low-pass time constant of c_tag_dot
    rate_max_gap_s: float     # a longer gap between detections restarts c_tag_dot at 0
    stale_timeout_s: float    # no detection message this long: safe command
    min_tag_area_px2: float   # smaller tags are degenerate and rejected


@dataclass(frozen=True)
class RobotConfig:
    """One robot's identity and limits: its namespace (topics and frames), its tag, mountings
    and u_max. The one place these are read from (launch files through scripts/launch_value)."""
    name: str                  # "auv" (U, BlueROV2) or "asv" (S, MallARD)
    namespace: str
    tag_id: int                # the tag this robot carries
    camera_mount: Pose         # base_link <- camera optical frame
    tag_mount: Pose            # base_link <- tag frame
    u_max: Dict[str, float]    # per body axis
    self_state_timeout_s: float
    self_state_rate_filter_tau_s: float   # low-pass time constant of the measured rates in E

    def frame(self, name: str) -> str:
        """REP 105 frame names, one set per robot: bluerov/base_link,
        bluerov/camera_optical_frame."""
        return "%s/%s" % (self.namespace, name)

    def check_namespace(self, namespace: str, where: str) -> None:
        """ConfigError unless ``namespace`` (a node's, or a launch's) is this robot's: its
        topics, frames and tag would be the other's or no one's. ``where``: what runs there."""
        if namespace.strip("/") != self.namespace:
            raise ConfigError("%s.namespace: %s %r but the configuration says %r (give the launch "
                              "file that namespace: namespace:=, in sim.launch %s_namespace:=)"
                              % (self.name, where, namespace.strip("/"), self.namespace,
                                 self.name))

    def topic(self, name: str) -> str:
        """A topic of this robot's stack, e.g. topic("tether_state") = /bluerov/tether_state."""
        return "/%s/%s" % (self.namespace, name)


@dataclass(frozen=True)
class AuvConfig(RobotConfig):
    setpoint: Tuple[float, ...]   # z_d (m, up), phi_d, theta_d (rad)


@dataclass(frozen=True)
class AsvConfig(RobotConfig):
    waypoint_radius_m: float
    wait_when_lost: bool


@dataclass(frozen=True)
class VetConfig:
    camera: PinholeCamera
    tag_size_m: float
    parameter_sets: Dict[str, Gains]
    tether: TetherTiming
    recovery: RecoveryConfig
    auv: AuvConfig
    asv: AsvConfig

    def robot(self, name: str) -> RobotConfig:
        if name not in ROBOTS:
            raise ConfigError("robot: expected one of %s, got %r" % (", ".join(ROBOTS), name))
        return self.auv if name == "auv" else self.asv

    def other(self, name: str) -> RobotConfig:
        return self.asv if self.robot(name) is self.auv else self.auv

    def gains(self, parameter_set: str) -> Gains:
        if parameter_set not in self.parameter_sets:
            raise ConfigError("parameter_set: %r is not one of %s"
                              % (parameter_set, ", ".join(sorted(self.parameter_sets))))
        return self.parameter_sets[parameter_set]

    def tether_gains(self, robot: str, parameter_set: str) -> TetherGains:
        g, u = self.gains(parameter_set), self.robot(robot).u_max
        return TetherGains(g.k_safe_p, g.k_elastic_p, g.k_elastic_d, g.k_yaw,
                           u["x"], u["y"], u["yaw"])


def _camera(node: Any) -> PinholeCamera:
    node = mapping(node, "camera", ("width", "height", "fx", "fy", "cx", "cy"))
    intrinsics = (number(node, k, "camera", positive=True) for k in ("fx", "fy", "cx", "cy"))
    return PinholeCamera(integer(node, "width", "camera", 1), integer(node, "height", "camera", 1),
                         *intrinsics)


def _gains(node: Any, path: str) -> Gains:
    node = mapping(node, path, ("tether", "auv", "asv"))
    t = mapping(node["tether"], path + ".tether",
                ("k_safe_p", "k_elastic_p", "k_elastic_d", "k_yaw"))
    tp = path + ".tether"
    values = {k: number(t, k, tp, positive=(k != "k_elastic_d"), minimum=0.0) for k in t}
    if not values["k_safe_p"] < values["k_elastic_p"]:
        raise ConfigError("%s.k_safe_p: K_s|p (%g) must be below K_e|p (%g), Algorithm I"
                          % (tp, values["k_safe_p"], values["k_elastic_p"]))
    sub = {}
    for robot in ROBOTS:
        rp = "%s.%s" % (path, robot)
        r = mapping(node[robot], rp, ("kp", "kd"))
        sub[robot] = (number(r, "kp", rp, minimum=0.0), number(r, "kd", rp, minimum=0.0))
    return Gains(values["k_safe_p"], values["k_elastic_p"], values["k_elastic_d"], values["k_yaw"],
                 sub["auv"][0], sub["auv"][1], sub["asv"][0], sub["asv"][1])


def _timing(node: Any) -> TetherTiming:
    keys = ("lost_grace_s", "rate_filter_tau_s", "rate_max_gap_s", "stale_timeout_s",
            "min_tag_area_px2")
    node = mapping(node, "tether", keys)
    return TetherTiming(*(number(node, k, "tether", minimum=0.0,
                                  positive=k != "rate_filter_tau_s") for k in keys))


def _recovery(node: Any) -> RecoveryConfig:
    node = mapping(node, "recovery", ("enabled", "drift_decay_s", "give_up_s"))
    return RecoveryConfig(boolean(node, "enabled", "recovery"),
                          number(node, "drift_decay_s", "recovery", positive=True),
                          number(node, "give_up_s", "recovery", positive=True))


_ROBOT_KEYS = ("namespace", "tag_id", "camera_mount", "tag_mount", "u_max", "self_state_timeout_s",
               "self_state_rate_filter_tau_s")


def _robot_common(node: Mapping[str, Any], name: str, axes: Sequence[str]) -> Dict[str, Any]:
    namespace = node["namespace"]
    if not isinstance(namespace, str) or not namespace.isidentifier():
        raise ConfigError("%s.namespace: expected a ROS name such as 'bluerov', got %r"
                          % (name, namespace))
    u_max = mapping(node["u_max"], name + ".u_max", axes)
    return dict(name=name, namespace=namespace, tag_id=integer(node, "tag_id", name),
                camera_mount=_mounting(node["camera_mount"], name + ".camera_mount"),
                tag_mount=_mounting(node["tag_mount"], name + ".tag_mount"),
                u_max={a: number(u_max, a, name + ".u_max", positive=True) for a in axes},
                self_state_timeout_s=number(node, "self_state_timeout_s", name, positive=True),
                self_state_rate_filter_tau_s=number(node, "self_state_rate_filter_tau_s", name,
                                                    0.0))


def _auv(node: Any) -> AuvConfig:
    node = mapping(node, "auv", _ROBOT_KEYS + ("setpoint",))
    sp = mapping(node["setpoint"], "auv.setpoint", ("z", "roll", "pitch"))
    setpoint = tuple(number(sp, k, "auv.setpoint") for k in ("z", "roll", "pitch"))
    if setpoint[0] > 0.0:
        raise ConfigError("auv.setpoint.z: depth is z up with the surface at 0, so it must be "
                          "<= 0, got %g" % setpoint[0])
    return AuvConfig(setpoint=setpoint, **_robot_common(node, "auv", AUV_AXES))


def _asv(node: Any) -> AsvConfig:
    node = mapping(node, "asv", _ROBOT_KEYS + ("waypoint_radius_m", "wait_when_lost"))
    return AsvConfig(waypoint_radius_m=number(node, "waypoint_radius_m", "asv", positive=True),
                     wait_when_lost=boolean(node, "wait_when_lost", "asv"),
                     **_robot_common(node, "asv", ASV_AXES))


def parse_config(node: Any) -> VetConfig:
    """Validate a configuration tree (as loaded from YAML or from rosparam)."""
    node = mapping(node, "", ("camera", "tag_size_m", "parameter_sets", "tether", "recovery", "auv",
                              "asv"))
    sets = node["parameter_sets"]
    if not isinstance(sets, Mapping) or not sets:
        raise ConfigError("parameter_sets: expected a non-empty mapping of named gain sets")
    config = VetConfig(
        camera=_camera(node["camera"]),
        tag_size_m=number(node, "tag_size_m", "", positive=True),
        parameter_sets={name: _gains(g, "parameter_sets." + str(name)) for name, g in sets.items()},
        tether=_timing(node["tether"]),
        recovery=_recovery(node["recovery"]),
        auv=_auv(node["auv"]),
        asv=_asv(node["asv"]),
    )
    for axis in ASV_AXES:   # Algorithm I: u_max^U = u_max^S (assumption 1, eq:assumption1)
        if config.auv.u_max[axis] != config.asv.u_max[axis]:
            raise ConfigError("asv.u_max.%s: must equal auv.u_max.%s (%g), the paper's u_max^U = "
                              "u_max^S, got %g" % (axis, axis, config.auv.u_max[axis],
                                                   config.asv.u_max[axis]))
    if config.auv.tag_id == config.asv.tag_id:
        raise ConfigError("asv.tag_id: must differ from auv.tag_id (%d)" % config.auv.tag_id)
    if config.auv.namespace == config.asv.namespace:
        raise ConfigError("asv.namespace: must differ from auv.namespace")
    return config


def load_config(path: str) -> VetConfig:
    return parse_config(load_yaml(path))
