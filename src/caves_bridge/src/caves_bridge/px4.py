"""What CAVES uses of MAVLink and PX4: frames, the setpoint type mask, PX4's custom modes."""
import hashlib
import hmac
import os
from typing import Any, Callable, Dict, Optional

from pymavlink.dialects.v20 import common as mavlink

# SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_BODY_NED: PX4 rotates vx, vy by its heading (forward,
# right) and takes vz down; yaw_rate is about NED down.
SETPOINT_FRAME = mavlink.MAV_FRAME_BODY_NED
# velocity and yaw rate only: position, acceleration and yaw ignored (= 1479)
VELOCITY_YAW_RATE_MASK = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
                          | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
                          | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
                          | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
                          | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
                          | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
                          | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE)

# PX4 custom_mode = main_mode << 16 | sub_mode << 24 (px4_custom_mode.h)
MAIN_MODES: Dict[int, str] = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO",
                              6: "OFFBOARD", 7: "STABILIZED", 8: "RATTITUDE"}
MAIN_MODE_MANUAL = 1
MAIN_MODE_OFFBOARD = 6
MAIN_MODE_AUTO = 4
SUB_MODE_AUTO_LOITER = 3


def custom_mode(main_mode: int, sub_mode: int = 0) -> int:
    return (main_mode << 16) | (sub_mode << 24)


def main_mode(custom: int) -> int:
    return (custom >> 16) & 0xFF


def mode_name(custom: int) -> str:
    main = main_mode(custom)
    if main == MAIN_MODE_AUTO and (custom >> 24) & 0xFF == SUB_MODE_AUTO_LOITER:
        return "HOLD"
    return MAIN_MODES.get(main, "UNKNOWN(%d)" % main)


def is_armed(base_mode: int) -> bool:
    return bool(base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


RESULTS: Dict[int, str] = {mavlink.MAV_RESULT_ACCEPTED: "ACCEPTED",
                           mavlink.MAV_RESULT_TEMPORARILY_REJECTED: "TEMPORARILY_REJECTED",
                           mavlink.MAV_RESULT_DENIED: "DENIED",
                           mavlink.MAV_RESULT_UNSUPPORTED: "UNSUPPORTED",
                           mavlink.MAV_RESULT_FAILED: "FAILED"}


def connect(device: str, baud: int, system_id: int, component_id: int,
            signing_key: Optional[bytes] = None, **kwargs):
    """A pymavlink connection speaking MAVLink 2 with the common dialect (PX4's); with a
    signing_key (32 bytes) every message sent is signed and unsigned or badly signed ones are
    refused (they arrive as BAD_DATA)."""
    os.environ["MAVLINK20"] = "1"   # read by pymavlink when it loads the dialect
    from pymavlink import mavutil
    conn = mavutil.mavlink_connection(device, baud=baud or 57600, source_system=system_id,
                                      source_component=component_id, dialect="common", **kwargs)
    if signing_key is not None:
        conn.setup_signing(signing_key, sign_outgoing=True, allow_unsigned_callback=None)
        conn.mav.check_signature = signature_first(conn.mav.check_signature, signing_key)
    return conn


def signature_valid(secret_key: bytes, msgbuf: bytes) -> bool:
    """MAVLink 2 signing: the packet's 6-byte signature is the first 48 bits of
    SHA-256(secret_key + the packet up to and including its 6-byte timestamp)."""
    digest = hashlib.sha256(bytes(secret_key) + bytes(msgbuf[:-6])).digest()[:6]
    return hmac.compare_digest(digest, bytes(msgbuf[-6:]))


def signature_first(check: Callable[[Any, int, int], bool],
                    secret_key: bytes) -> Callable[[Any, int, int], bool]:
    """pymavlink's check_signature (2.4.50, MAVLink.check_signature) stores a packet's timestamp
    for its stream before it checks the signature: one forged packet with the FCU's ids and a
    timestamp near 2^48 made every genuine packet after it "old" and cut the link. The MAVLink
    C library (mavlink_signature_check) verifies the signature first; so does this, and only a
    verified packet reaches pymavlink's own timestamp rules."""
    def checked(msgbuf, src_system: int, src_component: int) -> bool:
        return signature_valid(secret_key, msgbuf) and check(msgbuf, src_system, src_component)
    return checked
