"""What CAVES uses of MAVLink and PX4: frames, the setpoint type masks, PX4's custom modes, and
SET_ATTITUDE_TARGET's thrust_body extension (PX4's way to give a UUV a 3-D thrust)."""
import hashlib
import hmac
import math
import os
import struct
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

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
MAIN_MODE_ALTCTL = 2
MAIN_MODE_POSCTL = 3
MAIN_MODE_AUTO = 4
MAIN_MODE_OFFBOARD = 6
MAIN_MODE_STABILIZED = 7
SUB_MODE_AUTO_LOITER = 3
SUB_MODE_AUTO_RTL = 5
SUB_MODE_AUTO_LAND = 6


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


# SET_ATTITUDE_TARGET for a UUV (mavlink_receiver.cpp handle_message_set_attitude_target):
# attitude q and thrust_body copied as given when bit 32 (THRUST_BODY_SET) is set; the roll and
# pitch rates must be ignored, or PX4 flies rates only and drops thrust_body.
THRUST_BODY_SET = 32
ATTITUDE_THRUST_MASK = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                        | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                        | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
                        | THRUST_BODY_SET)


class SetAttitudeTargetThrust(mavlink.MAVLink_set_attitude_target_message):
    """SET_ATTITUDE_TARGET with its MAVLink 2 extension thrust_body[3] (common.xml), which the
    pymavlink release we use does not generate. An extension does not change crc_extra; a
    message without it decodes with thrust_body zero (MAVLink 2 zero-fills a short payload)."""
    fieldnames = mavlink.MAVLink_set_attitude_target_message.fieldnames + ["thrust_body"]
    ordered_fieldnames = mavlink.MAVLink_set_attitude_target_message.ordered_fieldnames + \
        ["thrust_body"]
    fieldtypes = mavlink.MAVLink_set_attitude_target_message.fieldtypes + ["float"]
    native_format = bytearray(b"<IfffffBBBf")
    orders = [0, 6, 7, 8, 1, 2, 3, 4, 5, 9]
    lengths = [1, 4, 1, 1, 1, 1, 1, 1, 1, 3]
    array_lengths = [0, 4, 0, 0, 0, 0, 0, 0, 0, 3]
    unpacker = struct.Struct("<I4fffffBBB3f")

    def __init__(self, time_boot_ms: int, target_system: int, target_component: int,
                 type_mask: int, q: Sequence[float], body_roll_rate: float,
                 body_pitch_rate: float, body_yaw_rate: float, thrust: float,
                 thrust_body: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        super().__init__(time_boot_ms, target_system, target_component, type_mask, q,
                         body_roll_rate, body_pitch_rate, body_yaw_rate, thrust)
        self._fieldnames = SetAttitudeTargetThrust.fieldnames
        self.thrust_body = list(thrust_body)

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.time_boot_ms, *self.q, self.body_roll_rate, self.body_pitch_rate,
            self.body_yaw_rate, self.thrust, self.target_system, self.target_component,
            self.type_mask, *self.thrust_body), force_mavlink1=force_mavlink1)


mavlink.mavlink_map[mavlink.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET] = SetAttitudeTargetThrust


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> Tuple[float, ...]:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll), MAVLink's order."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def euler_from_quaternion(q: Sequence[float]) -> Tuple[float, float, float]:
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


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
