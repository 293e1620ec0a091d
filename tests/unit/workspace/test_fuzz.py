"""Fuzzing, bounded in time (hypothesis): the controllers' pure classes on random detections,
stamps and self-state; the bridge on random datagrams; the configuration and scenario loaders on
random YAML trees. The bar: no exception but the documented ones, never a NaN or more than u_max
on a command. (The detector core is fuzzed in C++: gtest Hostile.*)"""
import math
import random

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from caves_bridge.bridge import FcuBridge
from caves_bridge.bridge_config import parse_bridge_config
from caves_bridge.command_gate import CommandGate
from caves_common.config import parse_config
from caves_common.frames import image_square as square
from caves_common.validation import ConfigError
from caves_control.controller import AsvController, AuvController
from caves_control.tether import Detection, Mode
from caves_sim.scenario import parse_scenario

from conftest import ROOT

FUZZ = settings(max_examples=200, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
wild = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                 st.floats(-1e6, 1e6), st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324]))
corner = st.tuples(wild, wild)
detection = st.builds(Detection, st.integers(-3, 5), st.lists(corner, min_size=0, max_size=6))
event = st.tuples(st.sampled_from(["detections", "depth", "attitude", "pose", "path", "watchdog"]),
                  wild, wild, st.lists(detection, max_size=3), st.tuples(wild, wild, wild),
                  st.integers(-1, 2000), st.integers(-1, 2000))


def bounded(command, u_max) -> bool:
    axes = ("x", "y", "z", "roll", "pitch", "yaw")
    return all(math.isfinite(v) and abs(v) <= u_max.get(a, 0.0) + 1e-12
               for a, v in zip(axes, command))


@FUZZ
@given(st.sampled_from(["auv", "asv"]), st.sampled_from(["vet", "baseline"]),
       st.lists(event, min_size=1, max_size=40))
def test_controllers_never_raise_nor_command_nan_or_beyond_u_max(config, robot, mode, script):
    cls = AuvController if robot == "auv" else AsvController
    ctrl = cls(config, "sim", config.robot(robot).camera_mount.rotation,
               baseline=mode == "baseline")
    u_max = config.robot(robot).u_max
    for kind, stamp, received, dets, values, w, h in script:
        if kind == "detections":
            out = ctrl.on_detections(stamp, received, w, h, dets)
        elif kind == "watchdog":
            out = ctrl.on_watchdog(received)
        else:
            if robot == "auv" and kind == "depth":
                ctrl.on_depth(stamp, received, values[0])
            elif robot == "auv" and kind == "attitude":
                ctrl.on_attitude(stamp, received, *values)
            elif robot == "asv" and kind == "pose":
                ctrl.on_pose(stamp, received, *values)
            elif robot == "asv" and kind == "path":
                ctrl.set_path([values, (values[1], values[0], 0.0)])
            continue
        if out is not None:
            assert bounded(out.command, u_max), out.command


step = st.one_of(st.just(1.0 / 30.0), st.floats(-20.0, 20.0))   # a frame, or a clock jump
sighting = st.lists(st.tuples(st.floats(30.0, 610.0), st.floats(30.0, 450.0),
                              st.floats(12.0, 50.0)), max_size=3)


@FUZZ
@given(st.sampled_from(["auv", "asv"]), st.lists(st.tuples(step, sighting), min_size=1,
                                                 max_size=60))
def test_clock_jumps_and_duplicate_ids_never_hold_old_commands_nor_depend_on_order(
        config, robot, script):
    """Time that jumps either way and arrays with several detections of the partner's id: the
    first output after a jump back never HOLDs a command, and the output never depends on the
    array's order."""
    cls = AuvController if robot == "auv" else AsvController
    rotation = config.robot(robot).camera_mount.rotation
    forward, backward = cls(config, "sim", rotation), cls(config, "sim", rotation)
    tag_id = forward.tether.tag_id
    t = 100.0
    for dt, tags in script:
        t, before = t + dt, t
        dets = [Detection(tag_id, square(x, y, side)) for x, y, side in tags]
        a = forward.on_detections(t, t, 640, 480, dets)
        b = backward.on_detections(t, t, 640, 480, list(reversed(dets)))
        assert a.command == b.command and a.tether.mode == b.tether.mode
        assert bounded(a.command, config.robot(robot).u_max)
        if t < before:
            assert a.tether.mode != Mode.HOLDING


class DatagramLink:
    """A pymavlink-like connection whose input is random datagrams, parsed as pymavlink would
    (robust parsing), and whose output goes nowhere."""

    def __init__(self, datagrams):
        from pymavlink.dialects.v20 import common as mavlink
        self.mav = mavlink.MAVLink(self, srcSystem=1, srcComponent=191)
        self.mav.robust_parsing = True
        self.pending = []
        for data in datagrams:
            self.pending.extend(self.mav.parse_buffer(data) or [])

    def write(self, data: bytes) -> None:
        pass

    def recv_match(self, blocking=True, timeout=None):
        return self.pending.pop(0) if self.pending else None

    def close(self) -> None:
        pass


def mavlink_frames(rng: random.Random, n: int):
    """Random datagrams: random bytes, and well-formed frames of random messages from random
    senders with random field values (truncated or corrupted now and then)."""
    from pymavlink.dialects.v20 import common as mavlink
    out = []
    for _ in range(n):
        if rng.random() < 0.3:
            out.append(bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 300))))
            continue
        sender = mavlink.MAVLink(None, srcSystem=rng.choice([1, 1, 2, 255]),
                                 srcComponent=rng.choice([1, 1, 190]))
        f = rng.uniform
        msg = rng.choice([
            lambda: mavlink.MAVLink_heartbeat_message(rng.randint(0, 40), rng.randint(0, 20),
                                                      rng.randint(0, 255), rng.getrandbits(32),
                                                      rng.randint(0, 8), 3),
            lambda: mavlink.MAVLink_attitude_message(
                rng.getrandbits(32),
                *(f(-1e9, 1e9) if rng.random() < 0.2 else f(-4, 4) for _ in range(6))),
            lambda: mavlink.MAVLink_scaled_pressure2_message(rng.getrandbits(32), f(-1e6, 1e6),
                                                             f(-10, 10),
                                                             rng.randint(-32768, 32767)),
            lambda: mavlink.MAVLink_command_ack_message(rng.randint(0, 600), rng.randint(0, 9)),
        ])()
        frame = bytearray(msg.pack(sender))
        if rng.random() < 0.2 and frame:
            frame[rng.randrange(len(frame))] ^= 0xFF
        if rng.random() < 0.2:
            frame = frame[:rng.randint(0, len(frame))]
        out.append(bytes(frame))
    return out


@pytest.mark.parametrize("seed", range(20))
def test_the_bridge_survives_random_datagrams(seed):
    rng = random.Random(seed)
    tree = yaml.safe_load((ROOT / "config" / "bridge.yaml").read_text())
    config = parse_bridge_config(tree, "udpin:127.0.0.1:14540")
    gate = CommandGate({"x": 0.1, "y": 0.1, "z": 0.2, "yaw": 0.2}, config.cmd_vel_timeout_s)
    outputs = []
    now = [0.0]
    bridge = FcuBridge(config, gate, lambda level, text: None,
                       lambda rpy, rates: outputs.append(rpy + rates), outputs.append,
                       clock=lambda: now[0])
    bridge.conn = DatagramLink(mavlink_frames(rng, 200))
    bridge._next_open = 1e9                       # keep the fuzzed link
    for _ in range(300):
        now[0] += 0.01
        bridge.spin_once(0.0)
    level, summary, values = bridge.status()
    assert level in ("ok", "warn", "error") and summary
    assert all(math.isfinite(v) for o in outputs for v in (o if isinstance(o, tuple) else (o,)))


def trees():
    leaf = st.one_of(st.none(), st.booleans(), st.integers(-10, 10 ** 6), wild,
                     st.text(max_size=8))
    return st.recursive(leaf, lambda children: st.one_of(
        st.lists(children, max_size=6),
        st.dictionaries(st.text(max_size=10), children, max_size=6)),
        max_leaves=30)


def mutated(base, rng_tree, rng):
    """The shipped tree with one random node replaced by a random tree."""
    import copy
    tree = copy.deepcopy(base)
    node, path = tree, []
    while isinstance(node, (dict, list)) and node and rng.random() < 0.7:
        key = rng.choice(list(node.keys()) if isinstance(node, dict) else list(range(len(node))))
        path.append((node, key))
        node = node[key]
    if not path:
        return rng_tree
    parent, key = path[-1]
    parent[key] = rng_tree
    return tree


LOADERS = {
    "vet": (lambda: yaml.safe_load((ROOT / "config" / "vet.yaml").read_text()), parse_config),
    "scenario": (lambda: yaml.safe_load((ROOT / "config" / "scenarios" / "exp2_perturbation.yaml")
                                        .read_text()), parse_scenario),
    "bridge": (lambda: yaml.safe_load((ROOT / "config" / "bridge.yaml").read_text()),
               lambda t: parse_bridge_config(t, "/dev/ttyAMA0:921600")),
}


@FUZZ
@given(st.sampled_from(sorted(LOADERS)), trees(), st.randoms(use_true_random=False))
def test_loaders_refuse_random_trees_with_a_config_error_naming_a_key(name, tree, rng):
    load, parse = LOADERS[name]
    for candidate in (tree, mutated(load(), tree, rng)):
        try:
            parse(candidate)
        except ConfigError as error:
            assert str(error)               # one line that says what is wrong


@FUZZ
@given(st.lists(st.tuples(st.booleans(), st.integers(0, 2 ** 48 - 1), st.integers(0, 255),
                          st.sampled_from([(1, 1), (1, 191), (2, 1)])), min_size=1, max_size=30))
def test_forged_signed_packets_never_make_genuine_ones_refused(script):
    """Packets signed with a wrong key, any timestamp, link id and sender, among genuine ones
    whose timestamps rise: every genuine one is accepted, every forged one refused."""
    from pymavlink.dialects.v20 import common as mavlink

    from caves_bridge import px4

    key, wrong = bytes(range(32)), bytes(range(1, 33))
    receiver = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    receiver.robust_parsing = True
    receiver.signing.secret_key = key
    receiver.check_signature = px4.signature_first(receiver.check_signature, key)
    genuine_timestamp = 10 ** 6
    for forged, timestamp, link_id, (system, component) in script:
        out = []

        class Sink:
            def write(self, data):
                out.append(bytes(data))

        mav = mavlink.MAVLink(Sink(), srcSystem=1 if not forged else system,
                              srcComponent=1 if not forged else component)
        mav.signing.secret_key = wrong if forged else key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id if forged else 0
        genuine_timestamp += 1
        mav.signing.timestamp = timestamp if forged else genuine_timestamp
        mav.heartbeat_send(12, 12, 0, 0, 4)
        kinds = [m.get_type() for m in receiver.parse_buffer(out[0]) or ()]
        assert kinds == (["BAD_DATA"] if forged else ["HEARTBEAT"])


def test_a_telemetry_flood_from_the_fcu_is_republished_at_a_bounded_rate(config):
    """2,000 ATTITUDE and pressure messages from the FCU's own ids within 1 s (simulated clock):
    at most twice the asked rate of each reaches ROS."""
    from pymavlink.dialects.v20 import common as mavlink
    tree = yaml.safe_load((ROOT / "config" / "bridge.yaml").read_text())
    bridge_config = parse_bridge_config(tree, "udpin:127.0.0.1:14540")
    fcu = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    frames = [mavlink.MAVLink_heartbeat_message(12, 12, 0, 0, 4, 3).pack(fcu)]
    for k in range(1000):
        frames.append(mavlink.MAVLink_attitude_message(k, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0).pack(fcu))
        frames.append(mavlink.MAVLink_scaled_pressure2_message(k, 1013.25, 0.0, 2000).pack(fcu))
    attitudes, depths = [], []
    now = [0.0]
    bridge = FcuBridge(bridge_config, CommandGate({"x": 0.1}, 0.5), lambda level, text: None,
                       lambda rpy, rates: attitudes.append(now[0]), depths.append,
                       clock=lambda: now[0])
    bridge.conn = DatagramLink(frames)
    bridge._next_open = 1e9
    for _ in range(len(frames)):
        now[0] += 1.0 / len(frames)
        bridge.spin_once(0.0)
    assert 0 < len(attitudes) <= 2 * bridge_config.attitude_rate_hz + 1
    assert len(depths) <= 2 * bridge_config.pressure_rate_hz + 1


@FUZZ
@given(st.lists(st.integers(1, 12), min_size=1, max_size=12), st.integers(1, 9),
       st.sampled_from(["description", "seed", "duration", "perturbations", "mission"]))
def test_alias_heavy_yaml_is_refused_by_its_expanded_size_or_parsed(widths, leaves, key):
    """Levels of aliases, each level a list of `width` aliases of the one below: the loader
    refuses exactly the trees over MAX_YAML_NODES nodes expanded, whatever key holds them, and
    the scenario parser then refuses the rest with a bounded message."""
    from caves_common.validation import MAX_YAML_NODES, load_yaml_text
    lines = ["l0: &l0 [%s]" % ", ".join(["x"] * leaves)]
    size = 1 + leaves
    for i, width in enumerate(widths, start=1):
        lines.append("l%d: &l%d [%s]" % (i, i, ", ".join(["*l%d" % (i - 1)] * width)))
        size = 1 + width * size
    lines.append("%s: *l%d" % (key, len(widths)))
    text = "\n".join(lines) + "\n"
    # the mapping, its len(widths) + 2 keys, every level (each a top-level value too) and key's
    total, level = 1 + len(widths) + 2, 1 + leaves
    total += level
    for width in widths:
        level = 1 + width * level
        total += level
    total += size
    if total > MAX_YAML_NODES:
        with pytest.raises(ConfigError, match="over the limit"):
            load_yaml_text(text)
        return
    tree = load_yaml_text(text)
    with pytest.raises(ConfigError) as refused:
        parse_scenario(tree)
    assert len(str(refused.value)) < 400
