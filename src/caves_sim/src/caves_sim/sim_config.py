"""config/sim.yaml: vehicles, tank, sensors and cameras of the stub simulator, validated."""
from dataclasses import dataclass, field
from typing import Any, Dict, Tuple

from caves_common.config import ROBOTS
from caves_common.validation import ConfigError, brief, integer, load_yaml, mapping, number, vector
from caves_sim.vehicles import Thruster, VehicleParams
from caves_sim.water import Water, parse_presets, resolve

AUV_DOF = (True,) * 6
ASV_DOF = (True, True, False, False, False, True)


@dataclass(frozen=True)
class Tank:
    x: Tuple[float, float]
    y: Tuple[float, float]
    depth: float
    wall_margin: float
    water_density_kg_m3: float   # the tank's water: the vehicles' buoyancy


@dataclass(frozen=True)
class SensorNoise:
    depth_noise_m: float
    attitude_noise_rad: float
    pose_noise_m: float
    pose_noise_rad: float


SCENE_KEYS = ("background_grey", "texture_grey", "tag_white_grey", "tag_black_grey", "veil_grey")


@dataclass(frozen=True)
class Scene:
    """What one robot's camera looks at, in grey levels before the water (docs/simulation.md)."""
    background_grey: float   # the surface over U, the floor under S
    texture_grey: float      # its smooth texture, standard deviation
    tag_white_grey: float    # the other robot's tag as lit where it is
    tag_black_grey: float
    veil_grey: float         # B_inf: the water at infinite range in this direction


@dataclass(frozen=True)
class RenderParams:
    lens_blur_px: float      # Gaussian sigma of the lens
    read_noise_grey: float   # sensor noise: variance = read^2 + shot_noise_gain * grey
    shot_noise_gain: float
    exposure_s: float        # motion blur: the image moves this long during a frame
    jpeg_quality: int        # MJPEG of the USB cameras, 1..100 (0: uncompressed)
    scene: Dict[str, Scene]  # per robot (its camera)


@dataclass(frozen=True)
class CameraParams:
    corner_noise_px: float
    min_side_px: float
    border_px: float
    render: RenderParams
    # per robot's camera: ((c r, detection rate), ...) rising in c r (caves_sim.detection_curve)
    water_detection: Dict[str, Tuple[Tuple[float, float], ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class SimConfig:
    step_s: float
    camera_rate_hz: float
    tank: Tank
    auv: VehicleParams
    asv: VehicleParams
    sensors: SensorNoise
    cameras: CameraParams
    waters: Dict[str, Water]
    default_water: str

    def water(self, choice: Any = None) -> Water:
        """A preset name, a mapping (caves_sim.water.parse_water) or None: the default."""
        return resolve(self.default_water if choice is None else choice, self.waters)

    @property
    def steps_per_frame(self) -> int:
        return max(1, round(1.0 / (self.camera_rate_hz * self.step_s)))


def _interval(node, key: str, path: str) -> Tuple[float, float]:
    lo, hi = vector(node, key, path, 2)
    if not lo < hi:
        raise ConfigError("%s.%s: expected [low, high] with low < high, got %r"
                          % (path, key, [lo, hi]))
    return lo, hi


def _vehicle(node: Any, path: str, dof: Tuple[bool, ...]) -> VehicleParams:
    keys = ("mass", "inertia", "added_mass", "linear_damping", "quadratic_damping", "volume",
            "buoyancy_centre", "lambda_k", "thrusters")
    node = mapping(node, path, keys)
    thrusters = node["thrusters"]
    if not isinstance(thrusters, list) or not thrusters:
        raise ConfigError("%s.thrusters: expected a non-empty list" % path)
    parsed = []
    for i, t in enumerate(thrusters):
        tp = "%s.thrusters[%d]" % (path, i)
        t = mapping(t, tp, ("position", "direction", "max_force"))
        direction = vector(t, "direction", tp, 3)
        norm = sum(v * v for v in direction) ** 0.5
        if abs(norm - 1.0) > 1e-3:
            raise ConfigError("%s.direction: must be a unit vector, has norm %.4f" % (tp, norm))
        parsed.append(Thruster(vector(t, "position", tp, 3), direction,
                               number(t, "max_force", tp, positive=True)))
    non_negative = {k: vector(node, k, path, 6) for k in
                    ("added_mass", "linear_damping", "quadratic_damping", "lambda_k")}
    for key, values in non_negative.items():
        if any(v < 0.0 for v in values):
            raise ConfigError("%s.%s: positive magnitudes expected (Fossen's signs are in the "
                              "model), got %r" % (path, key, list(values)))
    inertia = vector(node, "inertia", path, 3)
    if any(v <= 0.0 for v in inertia):
        raise ConfigError("%s.inertia: must be > 0, got %r" % (path, list(inertia)))
    return VehicleParams(number(node, "mass", path, positive=True), inertia,
                         non_negative["added_mass"], non_negative["linear_damping"],
                         non_negative["quadratic_damping"], number(node, "volume", path, 0.0),
                         vector(node, "buoyancy_centre", path, 3), tuple(parsed),
                         non_negative["lambda_k"], dof)


def _curves(node: Any) -> Dict[str, Tuple[Tuple[float, float], ...]]:
    path = "cameras.water_detection"
    node = mapping(node, path, ROBOTS)
    curves = {}
    for robot in ROBOTS:
        points = node[robot]
        if not isinstance(points, list) or len(points) < 2:
            raise ConfigError("%s.%s: expected a list of at least 2 [c r, rate]" % (path, robot))
        pairs = []
        for i, point in enumerate(points):
            depth, rate = vector({"p": point}, "p", "%s.%s[%d]" % (path, robot, i), 2)
            pairs.append((depth, rate))
        depths = [d for d, _ in pairs]
        if depths != sorted(set(depths)) or depths[0] < 0.0 or not all(
                0.0 <= rate <= 1.0 for _, rate in pairs):
            raise ConfigError("%s.%s: c r must rise from >= 0 and rates lie in [0, 1], got %s"
                              % (path, robot, brief(points)))
        curves[robot] = tuple(pairs)
    return curves


def _render(node: Any) -> RenderParams:
    path = "cameras.render"
    node = mapping(node, path, ("lens_blur_px", "read_noise_grey", "shot_noise_gain", "exposure_s",
                                "jpeg_quality", "scene"))
    scene_node = mapping(node["scene"], path + ".scene", ROBOTS)
    scenes = {}
    for robot in ROBOTS:
        sp = "%s.scene.%s" % (path, robot)
        s = mapping(scene_node[robot], sp, SCENE_KEYS)
        values = [number(s, k, sp, 0.0) for k in SCENE_KEYS]
        if any(v > 255.0 for v in values):
            raise ConfigError("%s: grey levels are in [0, 255], got %r" % (sp, values))
        if values[2] <= values[3]:
            raise ConfigError("%s: tag_white_grey must exceed tag_black_grey" % sp)
        scenes[robot] = Scene(*values)
    quality = integer(node, "jpeg_quality", path, 0)
    if quality > 100:
        raise ConfigError("%s.jpeg_quality: must be in [0, 100], got %d" % (path, quality))
    exposure = number(node, "exposure_s", path, 0.0)
    if exposure > 1.0:
        raise ConfigError("%s.exposure_s: must be in [0, 1] s, got %g" % (path, exposure))
    return RenderParams(number(node, "lens_blur_px", path, 0.0),
                        number(node, "read_noise_grey", path, 0.0),
                        number(node, "shot_noise_gain", path, 0.0), exposure, quality, scenes)


def parse_sim_config(tree: Any) -> SimConfig:
    tree = mapping(tree, "", ("step_s", "camera_rate_hz", "tank", "auv", "asv", "sensors",
                              "cameras", "water"))
    tank = mapping(tree["tank"], "tank", ("x", "y", "depth", "wall_margin", "water_density_kg_m3"))
    sensors = mapping(tree["sensors"], "sensors",
                      ("depth_noise_m", "attitude_noise_rad", "pose_noise_m", "pose_noise_rad"))
    cams = mapping(tree["cameras"], "cameras",
                   ("corner_noise_px", "min_side_px", "border_px", "render", "water_detection"))
    water = mapping(tree["water"], "water", ("default", "presets"))
    waters = parse_presets(water["presets"], "water.presets")
    config = SimConfig(
        step_s=number(tree, "step_s", "", positive=True),
        camera_rate_hz=number(tree, "camera_rate_hz", "", positive=True),
        tank=Tank(_interval(tank, "x", "tank"), _interval(tank, "y", "tank"),
                  number(tank, "depth", "tank", positive=True),
                  number(tank, "wall_margin", "tank", 0.0),
                  number(tank, "water_density_kg_m3", "tank", positive=True)),
        auv=_vehicle(tree["auv"], "auv", AUV_DOF),
        asv=_vehicle(tree["asv"], "asv", ASV_DOF),
        sensors=SensorNoise(*(number(sensors, k, "sensors", 0.0) for k in
                              ("depth_noise_m", "attitude_noise_rad", "pose_noise_m",
                               "pose_noise_rad"))),
        cameras=CameraParams(
            number(cams, "corner_noise_px", "cameras", 0.0),
            number(cams, "min_side_px", "cameras", 1.0),
            number(cams, "border_px", "cameras", 0.0),
            _render(cams["render"]), _curves(cams["water_detection"])),
        waters=waters,
        default_water=water["default"],
    )
    resolve(config.default_water, waters, "water.default")
    if config.step_s * config.camera_rate_hz > 1.0:
        raise ConfigError("step_s: must not exceed one camera frame (%g s)"
                          % (1.0 / config.camera_rate_hz))
    margin = 2 * config.tank.wall_margin
    x, y = config.tank.x, config.tank.y
    if x[1] - x[0] <= margin or y[1] - y[0] <= margin:
        raise ConfigError("tank.wall_margin: leaves no room in the tank")
    return config


def load_sim_config(path: str) -> SimConfig:
    return parse_sim_config(load_yaml(path, "simulator configuration"))
