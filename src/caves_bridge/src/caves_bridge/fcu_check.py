"""caves fcu-check URL [--autopilot P]: the pre-dive check of one robot's flight controller.

Identifies the autopilot and its firmware (HEARTBEAT, AUTOPILOT_VERSION), reads the parameters
the chosen profile depends on, and watches the telemetry the controllers need (attitude and, for
U, depth), printing one line per item: fine, or what to change and how. It never arms and never
changes a mode or a parameter. Exit status: 0 all fine, 1 something to change, 2 no FCU.
"""
import argparse
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Sequence, Tuple

import yaml
from pymavlink.dialects.v20 import common as mavlink

from caves_bridge import px4
from caves_bridge.bridge import autopilot_name
from caves_bridge.bridge_config import BridgeConfig, parse_bridge_config
from caves_bridge.depth import DepthFromPressure
from caves_bridge.fake_fcu import version_text
from caves_bridge.profiles import PROFILES
from caves_common.paths import config_file
from caves_common.validation import ConfigError

INT_TYPES = {mavlink.MAV_PARAM_TYPE_INT8, mavlink.MAV_PARAM_TYPE_INT16,
             mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_UINT8,
             mavlink.MAV_PARAM_TYPE_UINT16, mavlink.MAV_PARAM_TYPE_UINT32}


@dataclass(frozen=True)
class Item:
    ok: bool
    what: str
    advice: str = ""

    def line(self) -> str:
        return "%-4s %s%s" % ("ok" if self.ok else "FIX", self.what,
                              ": " + self.advice if self.advice else "")


# A parameter check: names (newest first: ArduPilot 4.7 renamed SYSID_MYGCS to MAV_GCS_SYSID),
# a rule on its value giving "" (fine) or the advice, and whether the advice is a fix (False: a
# note, printed with the value but not failing the check).
Rule = Callable[[float], str]
Check = Tuple[Sequence[str], Rule, bool]


def equal(wanted: float, why: str) -> Rule:
    def rule(value: float) -> str:
        return "" if abs(value - wanted) <= 1e-4 * max(1.0, abs(wanted)) else \
            "is %g, the bridge assumes %g (%s): set it to %g" % (value, wanted, why, wanted)
    return rule


def firmware_rule(name: str, wanted: float, profile: str) -> Rule:
    def rule(value: float) -> str:
        return "" if abs(value - wanted) <= 1e-4 * max(1.0, abs(wanted)) else \
            "is %g, the bridge's mapping assumes %g: set %s=%g on the FCU, or write %g in " \
            "config/bridge.yaml profiles.%s.firmware.%s" % (value, wanted, name, wanted, value,
                                                            profile, name)
    return rule


def loss_action(profile: str) -> Rule:
    """COM_OBL_RC_ACT: without a position (px4_uuv) only Altitude or Disarm can run."""
    def rule(value: float) -> str:
        return "" if profile == "px4_velocity" or value in (1, 7) else \
            "is %g (it needs a position U does not have; PX4 falls down its cascade): set 1 " \
            "(Altitude: hold depth) or 7 (Disarm)" % value
    return rule


def checks(config: BridgeConfig, robot: str) -> List[Check]:
    """The parameters the profile relies on (docs/robots.md: the firmware file of each)."""
    name = config.autopilot
    found: List[Tuple[Sequence[str], Rule]] = []
    for key, wanted in sorted(config.firmware.items()):
        found.append(((key,), firmware_rule(key, wanted, name)))
    if name in ("ardusub", "ardurover"):
        found += [(("MAV_GCS_SYSID", "SYSID_MYGCS"),
                   equal(config.system_id, "pilot input is taken only from this system id, "
                                           "the bridge's")),
                  (("MAV_SYSID", "SYSID_THISMAV"),
                   equal(config.fcu_system_id, "the FCU the bridge obeys and commands"))]
    if name == "ardusub":
        found += [(("FS_PILOT_INPUT",), lambda v: "" if v == 2 else
                   "is %g: with the bridge gone the last sticks would stay in effect; set "
                   "FS_PILOT_INPUT=2 (disarm after FS_PILOT_TIMEOUT)" % v),
                  (("FS_PILOT_TIMEOUT",), lambda v: "" if 0.5 <= v <= 3.0 else
                   "is %g s: set 0.5-3 s (the bridge streams at %.0f Hz)"
                   % (v, config.setpoint_rate_hz)),
                  (("FS_GCS_ENABLE",), lambda v: "" if v in (2, 3) else
                   "is %g: set 2 (disarm) or 3 (depth hold) so a lost bridge heartbeat stops U"
                   % v)]
    if name == "ardurover":
        found += [(("FRAME_CLASS",), equal(2, "a boat")),
                  (("FRAME_TYPE",), equal(3, "OmniPlus: two thrusters along x, two along y")),
                  (("FS_THR_ENABLE",), lambda v: "" if v else
                   "is 0: with the bridge gone the last overrides stay in effect; set 1"),
                  (("RC_OVERRIDE_TIME",), lambda v: "" if v > 0 else
                   "is %g: %s; set 3 (the default)" % (v, "overrides are disabled" if v == 0
                                                      else "overrides never time out")),
                  (("MANUAL_STR_EXPO",), equal(0.0, "a linear steering stick"))]
    if name.startswith("px4"):
        found += [(("MAV_SYS_ID",), equal(config.fcu_system_id, "the FCU the bridge obeys")),
                  (("COM_OF_LOSS_T",), lambda v: "" if 2.0 / config.setpoint_rate_hz < v <= 1.0
                   else "is %g s: set 0.2-1 s, so a dead bridge is noticed quickly" % v),
                  (("COM_OBL_RC_ACT",), loss_action(name))]
    listed: List[Check] = [(names, rule, True) for names, rule in found]
    if name == "px4_velocity" and robot == "auv":
        listed.append((("UUV_STAB_MODE",), lambda v: "note: stock uuv_pos_control never reads "
                       "velocity setpoints (UUV_STAB_MODE 1: depth only, x/y values as thrust); "
                       "px4_velocity moves U only on a PX4 that flies them (the paper's), "
                       "otherwise use autopilot:=px4_uuv", False))
    return listed


class Link:
    """The check's MAVLink link, as the bridge's identity (so the FCU answers as it would)."""

    def __init__(self, config: BridgeConfig) -> None:
        self.conn = px4.connect(config.fcu_url, config.baud, config.system_id,
                                config.component_id, config.signing_key)
        self.target = (config.fcu_system_id, config.fcu_component_id)

    def recv(self, kinds: Sequence[str], until: float, match=lambda m: True):
        while time.monotonic() < until:
            msg = self.conn.recv_match(type=list(kinds), blocking=True,
                                       timeout=max(0.0, until - time.monotonic()))
            if msg is not None and (msg.get_srcSystem(), msg.get_srcComponent()) == self.target \
                    and match(msg):
                return msg
        return None

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                     mavlink.MAV_STATE_ACTIVE)

    def params(self, names: Sequence[str], autopilot: int, timeout_s: float
               ) -> Dict[str, float]:
        """The values of those of ``names`` the FCU has, asked all at once (a firmware ignores a
        name it does not know, so each missing one would otherwise cost the whole timeout):
        up to 3 rounds, each re-asking the unanswered, a third of ``timeout_s`` each."""
        values: Dict[str, float] = {}
        for _ in range(3):
            missing = [n for n in names if n not in values]
            if not missing:
                break
            self.heartbeat()
            for name in missing:
                self.conn.mav.param_request_read_send(self.target[0], self.target[1],
                                                      name.encode(), -1)
            until = time.monotonic() + timeout_s / 3
            while len(values) < len(names):
                msg = self.recv(["PARAM_VALUE"], until, lambda m: _text(m.param_id) in missing)
                if msg is None:
                    break
                if msg.param_type in INT_TYPES and autopilot == mavlink.MAV_AUTOPILOT_PX4:
                    # PX4 sends integers bytewise in the float (mavlink_parameters.cpp)
                    values[_text(msg.param_id)] = float(
                        struct.unpack("<i", struct.pack("<f", msg.param_value))[0])
                else:
                    values[_text(msg.param_id)] = float(msg.param_value)
        return values

    def close(self) -> None:
        self.conn.close()


def _text(value) -> str:
    return (value if isinstance(value, str) else value.decode(errors="replace")).rstrip("\x00")


def run_checks(config: BridgeConfig, robot: str, timeout_s: float = 5.0,
               out: Callable[[str], None] = print) -> int:
    profile = PROFILES[config.autopilot]
    url = config.fcu_url
    link = Link(config)
    items: List[Item] = []
    try:
        link.heartbeat()
        beat = link.recv(["HEARTBEAT"], time.monotonic() + timeout_s,
                         lambda m: m.autopilot != mavlink.MAV_AUTOPILOT_INVALID)
        if beat is None:
            out("FIX  no HEARTBEAT from system %d component %d on %s within %.0f s: check the "
                "link, the baud rate and fcu_system_id" % (*link.target, url, timeout_s))
            return 2
        kind = {mavlink.MAV_TYPE_SUBMARINE: "submarine",
                mavlink.MAV_TYPE_SURFACE_BOAT: "surface boat"}.get(beat.type,
                                                                   "MAV_TYPE %d" % beat.type)
        wanted_type = mavlink.MAV_TYPE_SUBMARINE if robot == "auv" else \
            mavlink.MAV_TYPE_SURFACE_BOAT
        items.append(Item(beat.autopilot == profile.autopilot,
                          "autopilot %s (%s), armed %s"
                          % (autopilot_name(beat.autopilot), kind,
                             bool(beat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)),
                          "" if beat.autopilot == profile.autopilot else
                          "autopilot:=%s flies %s: choose the profile of this firmware"
                          % (profile.name, autopilot_name(profile.autopilot))))
        items.append(Item(beat.type == wanted_type, "vehicle type %s" % kind,
                          "" if beat.type == wanted_type else
                          "the %s robot's FCU should report MAV_TYPE %d" % (robot, wanted_type)))
        link.conn.mav.command_long_send(link.target[0], link.target[1],
                                        mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        version = link.recv(["AUTOPILOT_VERSION"], time.monotonic() + timeout_s)
        items.append(Item(version is not None, "firmware %s" % (
            version_text(version.flight_sw_version) if version else "unknown"),
            "" if version else "no AUTOPILOT_VERSION answer (MAV_CMD_REQUEST_MESSAGE)"))
        if version is not None and config.autopilot == "px4_uuv" and \
                (version.flight_sw_version >> 16) < 0x0110:
            items.append(Item(False, "PX4 %s's uuv_att_control" % version_text(
                version.flight_sw_version), "passes thrust x only (sway and heave dropped) "
                "before the 2025 rewrite: update to PX4 1.16 or newer"))
        wanted = checks(config, robot)
        values = link.params([n for names, _, _ in wanted for n in names], beat.autopilot,
                             timeout_s)
        for names, rule, fatal in wanted:
            used = next((n for n in names if n in values), names[0])
            value = values.get(used)
            if value is None:
                items.append(Item(False, "/".join(names), "not answered: is this the %s "
                                  "firmware (autopilot:=%s)?" % (profile.name, profile.name)))
            else:
                advice = rule(value)
                items.append(Item(not (advice and fatal), "%s = %g" % (used, value), advice))
        items += telemetry(link, config, robot)
    finally:
        link.close()
    for item in items:
        out(item.line())
    return 0 if all(i.ok for i in items) else 1


def stream_rate_hz(stamps_ms: List[int], window_s: float) -> float:
    """Messages per second of the FCU's own clock (their time_boot_ms): what the link delivers,
    whatever this process's own scheduling (a starved check reads late, and would count fewer
    within its window). Fewer than two, or one instant: the count over the window."""
    span_s = (max(stamps_ms) - min(stamps_ms)) / 1000.0 if len(stamps_ms) >= 2 else 0.0
    return (len(stamps_ms) - 1) / span_s if span_s > 0.0 else len(stamps_ms) / window_s


def telemetry(link: Link, config: BridgeConfig, robot: str, window_s: float = 2.0) -> List[Item]:
    """ATTITUDE (and U's pressure message) at the rates the bridge will ask for."""
    wanted: Dict[str, float] = {"ATTITUDE": config.attitude_rate_hz}
    if robot == "auv":
        wanted[config.pressure_message] = config.pressure_rate_hz
    for message, rate in wanted.items():
        link.conn.mav.command_long_send(link.target[0], link.target[1],
                                        mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                        getattr(mavlink, "MAVLINK_MSG_ID_" + message),
                                        1e6 / rate, 0, 0, 0, 0, 0)
    start = time.monotonic() + 0.5            # the new rates take a moment to apply
    link.recv(["NONE"], start)
    stamps: Dict[str, List[int]] = {m: [] for m in wanted}
    pressures: List[float] = []
    while time.monotonic() < start + window_s:
        msg = link.recv(list(wanted), start + window_s)
        if msg is None:
            break
        stamps[msg.get_type()].append(msg.time_boot_ms)
        if msg.get_type() == config.pressure_message:
            pressures.append(msg.press_abs)
    items = []
    for message, rate in wanted.items():
        got = stream_rate_hz(stamps[message], window_s)
        items.append(Item(got >= 0.8 * rate, "%s at %.1f Hz" % (message, got),
                          "" if got >= 0.8 * rate else "the controllers need %.0f Hz: check "
                          "the link's rate (SET_MESSAGE_INTERVAL refused?)" % rate))
    if robot == "auv" and pressures:
        depth = DepthFromPressure(config.water_density_kg_m3, pressures[0])
        plausible = depth.depth(pressures[-1]) is not None
        items.append(Item(plausible, "%s reads %.1f hPa" % (config.pressure_message,
                                                             pressures[-1]),
                          "" if plausible else "not a pressure a depth sensor in a pond reads"))
    return items


def parser() -> argparse.ArgumentParser:
    cli = argparse.ArgumentParser(prog="caves fcu-check", description=__doc__.split("\n\n")[0])
    cli.add_argument("url", help="the FCU link: /dev/ttyAMA0:921600, udpin:0.0.0.0:14540, ...")
    cli.add_argument("--autopilot", default="", help="the profile (default: bridge.yaml's)")
    cli.add_argument("--robot", choices=("auv", "asv"), default="auv")
    cli.add_argument("--bridge-config", type=Path, default=config_file("bridge.yaml"))
    cli.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer")
    return cli


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        with open(args.bridge_config, encoding="utf-8") as stream:
            tree = yaml.safe_load(stream)
        config = parse_bridge_config(tree, args.url, autopilot=args.autopilot, robot=args.robot)
    except (OSError, yaml.YAMLError, ConfigError) as error:
        print("caves fcu-check: %s" % error, file=sys.stderr)
        return 2
    print("fcu-check: %s on %s as autopilot:=%s (never arms, changes nothing)"
          % (args.robot, args.url, config.autopilot))
    return run_checks(config, args.robot, args.timeout)


if __name__ == "__main__":
    sys.exit(main())
