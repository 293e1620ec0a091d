"""The bridge's configuration (config/bridge.yaml plus the launch's FCU URL and autopilot),
validated at start."""
import re
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional

from caves_bridge.profiles import PROFILES
from caves_common.limits import MAX_PRESSURE_HPA, MIN_PRESSURE_HPA
from caves_common.validation import ConfigError, integer, mapping, number

PRESSURE_MESSAGES = ("SCALED_PRESSURE", "SCALED_PRESSURE2")
KEYS = ("setpoint_rate_hz", "heartbeat_rate_hz", "cmd_vel_timeout_s", "fcu_timeout_s",
        "reconnect_period_s", "offboard_stream_s", "command_timeout_s", "pressure_message",
        "attitude_rate_hz", "pressure_rate_hz",
        "water_density_kg_m3", "surface_pressure_hpa", "surface_samples", "system_id",
        "component_id", "fcu_system_id", "fcu_component_id", "signing_key", "autopilot",
        "profiles", "thrust_per_velocity")
PROFILE_KEYS = ("system_id", "component_id", "fcu_system_id", "fcu_component_id", "firmware")
ROBOT_AXES = {"auv": ("x", "y", "z", "yaw"), "asv": ("x", "y", "yaw")}
_NETWORK = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):[^:]+:(\d+)$")
_SERIAL = re.compile(r"^(/dev/[^:,]+)(?:[:,](\d+))?$")


@dataclass(frozen=True)
class BridgeConfig:
    fcu_url: str               # as pymavlink takes it: udpin:0.0.0.0:14540, /dev/ttyAMA0, ...
    baud: int                  # serial only
    setpoint_rate_hz: float
    heartbeat_rate_hz: float
    cmd_vel_timeout_s: float
    fcu_timeout_s: float
    reconnect_period_s: float
    offboard_stream_s: float
    command_timeout_s: float
    pressure_message: str
    attitude_rate_hz: float    # requested of the FCU with SET_MESSAGE_INTERVAL
    pressure_rate_hz: float
    water_density_kg_m3: float
    surface_pressure_hpa: Optional[float]   # None: calibrate at start
    surface_samples: int
    system_id: int
    component_id: int
    fcu_system_id: int         # the only system and component whose MAVLink is used
    fcu_component_id: int
    signing_key: Optional[bytes]   # MAVLink 2 signing key, None: unsigned
    autopilot: str = "px4_velocity"   # the profile (caves_bridge.profiles)
    firmware: Dict[str, float] = field(default_factory=dict)   # the FCU parameters it assumes
    thrust_per_velocity: Dict[str, float] = field(default_factory=dict)   # this robot's


def parse_fcu_url(url: Any, baud: Any) -> tuple:
    """(pymavlink device, baud) from 'udpin:HOST:PORT', 'udpout:..', 'tcp:..', '/dev/ttyX' or
    '/dev/ttyX:BAUD'; anything else is refused (pymavlink would open it as a log file)."""
    if not isinstance(url, str):
        raise ConfigError("~fcu_url: expected a string such as udpin:0.0.0.0:14540 or "
                          "/dev/ttyAMA0:921600, got %r" % (url,))
    network = _NETWORK.match(url)
    if network:
        if not 0 < int(network.group(2)) < 65536:
            raise ConfigError("~fcu_url: port out of range in %r" % url)
        return url, 0
    serial = _SERIAL.match(url)
    if not serial:
        raise ConfigError("~fcu_url: expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or "
                          "a serial device /dev/...[:BAUD], got %r" % url)
    rate = int(serial.group(2)) if serial.group(2) else baud
    if isinstance(rate, bool) or not isinstance(rate, int) or rate <= 0:
        raise ConfigError("~baud: expected a positive integer for serial %s, got %r" % (url, rate))
    return serial.group(1), rate


def _profile(node: Mapping[str, Any], autopilot: Any, robot: str) -> Dict[str, Any]:
    """The chosen profile's block, checked: known, for this robot, only known keys."""
    name = node["autopilot"] if autopilot in (None, "") else autopilot
    if not isinstance(name, str) or name not in PROFILES:
        raise ConfigError("autopilot: expected one of %s, got %r"
                          % (", ".join(sorted(PROFILES)), name))
    if robot and robot not in PROFILES[name].robots:
        raise ConfigError("autopilot: %s flies %s, not the %s robot (choose one of %s)"
                          % (name, " and ".join(PROFILES[name].robots), robot,
                             ", ".join(sorted(p for p, c in PROFILES.items()
                                              if robot in c.robots))))
    profiles = mapping(node["profiles"], "bridge.profiles", (), tuple(PROFILES))
    block = profiles.get(name) or {}
    block = mapping(block, "bridge.profiles.%s" % name, (), PROFILE_KEYS)
    firmware = block.get("firmware", {})
    if not isinstance(firmware, dict) or not all(
            isinstance(k, str) and isinstance(v, (int, float)) and not isinstance(v, bool)
            for k, v in firmware.items()):
        raise ConfigError("bridge.profiles.%s.firmware: expected a mapping of parameter names "
                          "to numbers, got %r" % (name, firmware))
    missing = [k for k in PROFILES[name].firmware_keys if k not in firmware]
    if missing:
        raise ConfigError("bridge.profiles.%s.firmware: missing %s (the FCU parameters the "
                          "profile's mapping uses)" % (name, ", ".join(missing)))
    return dict(block, autopilot=name, firmware=dict(firmware))


def _thrust_per_velocity(node: Any, robot: str) -> Dict[str, float]:
    tree = mapping(node, "bridge.thrust_per_velocity", (), tuple(ROBOT_AXES))
    if not robot:
        return {}
    values = mapping(tree.get(robot, {}), "bridge.thrust_per_velocity.%s" % robot,
                     ROBOT_AXES[robot])
    return {axis: number(values, axis, "bridge.thrust_per_velocity.%s" % robot, minimum=0.0)
            for axis in ROBOT_AXES[robot]}


def parse_bridge_config(node: Mapping[str, Any], fcu_url: Any, baud: Any = 921600,
                        autopilot: Any = None, robot: str = "") -> BridgeConfig:
    """config/bridge.yaml for one robot ("" when not known) and the launch's autopilot (None or
    "": the file's); the profile's own keys override the top-level ones."""
    node = mapping(node, "bridge", KEYS)
    profile = _profile(node, autopilot, robot)
    node = dict(node, **{k: v for k, v in profile.items() if k in PROFILE_KEYS[:4]})
    device, rate = parse_fcu_url(fcu_url, baud)
    values = {k: number(node, k, "bridge", positive=True) for k in
              ("heartbeat_rate_hz", "cmd_vel_timeout_s", "fcu_timeout_s", "reconnect_period_s",
               "offboard_stream_s", "command_timeout_s", "water_density_kg_m3",
               "attitude_rate_hz", "pressure_rate_hz")}
    values["setpoint_rate_hz"] = number(node, "setpoint_rate_hz", "bridge", minimum=10.0)
    surface = number(node, "surface_pressure_hpa", "bridge", minimum=0.0)
    if surface and not MIN_PRESSURE_HPA <= surface <= MAX_PRESSURE_HPA:
        raise ConfigError("bridge.surface_pressure_hpa: expected 0 (calibrate) or a pressure in "
                          "[%g, %g] hPa, got %g" % (MIN_PRESSURE_HPA, MAX_PRESSURE_HPA, surface))
    if node["pressure_message"] not in PRESSURE_MESSAGES:
        raise ConfigError("bridge.pressure_message: expected one of %s, got %r"
                          % (", ".join(PRESSURE_MESSAGES), node["pressure_message"]))
    ids: Dict[str, int] = {}
    for key in ("system_id", "component_id", "fcu_system_id", "fcu_component_id"):
        ids[key] = integer(node, key, "bridge", minimum=1)
        if ids[key] > 255:
            raise ConfigError("bridge.%s: must be in [1, 255], got %d" % (key, ids[key]))
    if (ids["system_id"], ids["component_id"]) == (ids["fcu_system_id"], ids["fcu_component_id"]):
        raise ConfigError("bridge.component_id: the bridge cannot have the FCU's ids")
    key = node["signing_key"]
    if not isinstance(key, str) or (key and not re.fullmatch(r"[0-9a-fA-F]{64}", key)):
        raise ConfigError("bridge.signing_key: expected 64 hex digits (a 32-byte key) or \"\", "
                          "got %s" % ("a string of %d characters" % len(key)
                                      if isinstance(key, str) else repr(key)))
    fields: Dict[str, Any] = {**ids, **values}
    return BridgeConfig(fcu_url=device, baud=rate, pressure_message=node["pressure_message"],
                        autopilot=profile["autopilot"], firmware=profile["firmware"],
                        thrust_per_velocity=_thrust_per_velocity(node["thrust_per_velocity"],
                                                                 robot),
                        signing_key=bytes.fromhex(key) if key else None,
                        surface_pressure_hpa=surface or None,
                        surface_samples=integer(node, "surface_samples", "bridge", minimum=1),
                        **fields)
