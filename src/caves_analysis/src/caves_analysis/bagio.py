"""Reading and writing CAVES bags with rosbags: the workspace's own message types are loaded
from their .msg files (caves_msgs/msg) into a ROS 1 typestore, so no ROS install is needed.
"""
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, Iterator, List, Sequence, Tuple

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from caves_common.paths import package_dir

MSG_DIR = package_dir("caves_msgs") / "msg"


class BagError(RuntimeError):
    pass


def typestore(msg_dir: Path = MSG_DIR):
    """ROS 1 Noetic's standard types plus caves_msgs."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types: Dict = {}
    for path in sorted(Path(msg_dir).glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"),
                                        "caves_msgs/msg/%s" % path.stem))
    if not types:
        raise BagError("no message definitions under %s" % msg_dir)
    store.register(types)
    return store


def stamp_s(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


@dataclass
class Series:
    """Messages of one topic in bag order, with their header stamps (s)."""
    topic: str
    stamps: np.ndarray
    messages: List


@contextmanager
def _reader(bag: Path) -> Iterator[AnyReader]:
    """An open AnyReader; a missing, empty, truncated or foreign file is one BagError naming it."""
    bag = Path(bag)
    if not bag.exists():
        raise BagError("no bag at %s" % bag)
    try:
        with AnyReader([bag], default_typestore=typestore()) as reader:
            yield reader
    except BagError:
        raise
    except Exception as error:   # rosbags raises many kinds on damaged files: all are one answer
        raise BagError("cannot read %s as a ROS 1 bag: %s" % (bag, str(error).strip() or
                                                               type(error).__name__)) from error


def read_topics(bag: Path, topics: Sequence[str],
                required: Iterable[str] = ()) -> Dict[str, Series]:
    """Every message of ``topics``; a topic in ``required`` that the bag lacks is a BagError."""
    out: Dict[str, Tuple[list, list]] = {t: ([], []) for t in topics}
    with _reader(bag) as reader:
        present = {c.topic for c in reader.connections}
        missing = sorted(set(required) - present)
        if missing:
            raise BagError("%s lacks the topic%s %s (has: %s)" % (
                bag, "s" if len(missing) > 1 else "", ", ".join(missing),
                ", ".join(sorted(present))))
        connections = [c for c in reader.connections if c.topic in out]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            stamps, messages = out[connection.topic]
            header = getattr(msg, "header", None)
            stamps.append(stamp_s(header) if header is not None else float("nan"))
            messages.append(msg)
    return {t: Series(t, np.array(s, dtype=float), m) for t, (s, m) in out.items()}


def record_times(bag: Path) -> Dict[str, np.ndarray]:
    """Every topic of the bag with the times its messages were recorded (s, sorted): where a
    recorder lost messages, whatever their type."""
    out: Dict[str, List[int]] = {}
    with _reader(bag) as reader:
        for connection, timestamp, _ in reader.messages():
            out.setdefault(connection.topic, []).append(timestamp)
    return {t: np.sort(np.array(v, dtype=np.int64)) * 1e-9 for t, v in sorted(out.items())}
