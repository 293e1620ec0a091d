"""rviz markers of the simulated world (/sim/markers): the tank, both robots, their tags, and
the tether between them coloured by the worse of the two robots' zones, with each robot's zone
and line of sight as text. Built only while somebody subscribes."""
from typing import Dict, List, Optional, Sequence

from geometry_msgs.msg import Point, Pose
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from caves_common.config import MAP_FRAME, ROBOTS
from caves_common.frames import Pose as RigidPose
from caves_common.frames import quaternion_from_rotation
from caves_common.tether_state import Zone
from caves_msgs.msg import TetherState
from caves_sim.cameras import body_pose
from caves_sim.sim_config import Tank

ZONE_COLOURS = {TetherState.SAFE: (0.1, 0.8, 0.1), TetherState.ELASTIC: (1.0, 0.6, 0.0),
                TetherState.DANGER: (0.9, 0.1, 0.1), TetherState.LOST: (0.5, 0.5, 0.5)}
ZONE_NAMES = {z.value: z.name.lower() for z in Zone}
BODY = {"auv": ((0.46, 0.58, 0.25), (0.1, 0.3, 0.9)), "asv": ((0.9, 0.6, 0.2), (0.95, 0.8, 0.1))}


def _pose(p: RigidPose) -> Pose:
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in p.translation)
    q = msg.orientation
    q.x, q.y, q.z, q.w = quaternion_from_rotation(p.rotation)
    return msg


def _marker(stamp, ident: int, kind: int, rgb: Sequence[float], alpha: float = 1.0) -> Marker:
    m = Marker()
    m.header.stamp, m.header.frame_id = stamp, MAP_FRAME
    m.ns, m.id, m.type, m.action = "caves_sim", ident, kind, Marker.ADD
    m.color = ColorRGBA(rgb[0], rgb[1], rgb[2], alpha)
    m.pose.orientation.w = 1.0
    return m


def tank_marker(stamp, tank: Tank) -> Marker:
    m = _marker(stamp, 0, Marker.LINE_LIST, (0.6, 0.8, 1.0))
    m.scale.x = 0.02
    (x0, x1), (y0, y1), z0 = tank.x, tank.y, -tank.depth
    corners = [(x, y, z) for z in (z0, 0.0) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7)]
    m.points = [Point(*corners[i]) for edge in edges for i in edge]
    return m


def world_markers(stamp, tank: Tank, etas: Dict[str, Sequence[float]],
                  tag_mounts: Dict[str, RigidPose], tag_size: float,
                  states: Dict[str, Optional[TetherState]]) -> MarkerArray:
    out: List[Marker] = [tank_marker(stamp, tank)]
    for i, robot in enumerate(ROBOTS):
        size, rgb = BODY[robot]
        body = _marker(stamp, 1 + i, Marker.CUBE, rgb, 0.8)
        body.pose = _pose(body_pose(etas[robot]))
        body.scale.x, body.scale.y, body.scale.z = size
        tag = _marker(stamp, 3 + i, Marker.CUBE, (1.0, 1.0, 1.0))
        tag.pose = _pose(body_pose(etas[robot]).compose(tag_mounts[robot]))
        tag.scale.x = tag.scale.y = tag_size
        tag.scale.z = 0.005
        state = states.get(robot)
        text = _marker(stamp, 5 + i, Marker.TEXT_VIEW_FACING, (1.0, 1.0, 1.0))
        text.pose.position.x, text.pose.position.y = etas[robot][0], etas[robot][1]
        text.pose.position.z = etas[robot][2] + 0.35
        text.scale.z = 0.12
        text.text = "%s: %s%s" % ("U" if robot == "auv" else "S",
                                  ZONE_NAMES[state.zone] if state else "no state",
                                  "" if state is None or state.line_of_sight else ", no LoS")
        out += [body, tag, text]
    zones = [s.zone for s in states.values() if s is not None]
    tether = _marker(stamp, 7, Marker.LINE_STRIP,
                     ZONE_COLOURS[max(zones) if zones else TetherState.LOST])
    tether.scale.x = 0.03
    tether.points = [Point(*etas[r][:3]) for r in ROBOTS]
    out.append(tether)
    return MarkerArray(markers=out)
