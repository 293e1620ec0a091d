"""Runs on the robots: the bags of launch/asv.launch (S) and, optionally, launch/auv.launch (U).

There is no ground truth in the water, so U's position is the PnP reconstruction from S's
detections and SLAM pose (pnp.py), and the projected distance is |U_pnp - S_slam| in the plane,
known only while S sees U. Both robots' clocks must agree (docs/robots.md): their tether states are
compared by stamp. Samples pair with the nearest sample of the other topic within
pairing.tolerance, never across a hole; each topic's gaps are reported (`topics` in
metrics.json, from the times the recorder wrote them) and the instants in them left out.

estimated distance   projected distance of U's reconstruction to S's SLAM position
formation_broken     both present cameras lost sight for good (metrics.lost_for_good), or the
                     last estimated distance is above the break threshold
mission_completed    S's SLAM pose came within goal_radius_m of its last waypoint, formation held
"""
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from caves_analysis.bagio import BagError, Series, read_topics, record_times
from caves_analysis.metrics import MetricParams, lost_for_good, lost_time
from caves_analysis.pairing import Coverage, coverage, nearest_sample
from caves_analysis.pnp import Reconstruction, Stamped
from caves_analysis.run_data import Tether, Topics, frame_answers, goal_of, tether_of
from caves_common.config import ROBOTS


@dataclass
class FieldRun:
    tether: Dict[str, Tether]            # the robots whose bag was given
    asv_pose: Stamped
    asv_detections: Stamped
    goal: Optional[Tuple[float, float]]
    auv_depth: Optional[Tuple[np.ndarray, np.ndarray]]   # stamps, world z
    coverage: Dict[str, Coverage]        # every topic of every bag, by the recorder's times

    @classmethod
    def load(cls, bags: Sequence[Path], topics: Topics) -> "FieldRun":
        tether: Dict[str, Tether] = {}
        found: Dict[str, Series] = {}
        cover: Dict[str, Coverage] = {}
        checked: Dict[str, Series] = {}   # by header stamp, in bag order (pairing.order)
        for bag in bags:
            for topic, times in record_times(bag).items():
                cover[topic] = coverage(topic, times)
            others = [topics.asv_detections, topics.path, topics.asv_pose, topics.auv_depth]
            s = read_topics(bag, list(topics.tether.values()) + others)
            held = [r for r in ROBOTS if s[topics.tether[r]].messages]
            if not held:
                raise BagError("%s holds neither robot's tether_state (%s)"
                               % (bag, ", ".join(topics.tether.values())))
            for r in held:
                if r in tether:
                    raise BagError("two bags hold %s" % topics.tether[r])
                checked[topics.tether[r]] = frame_answers(s[topics.tether[r]])
                tether[r] = tether_of(s[topics.tether[r]])
            for topic in others:
                if s[topic].messages:
                    found[topic] = checked[topic] = s[topic]
        # Only stamps going back: on the robots a topic stamped by its node's clock may repeat a
        # stamp (under simulated time U's bridge stamps depth with a clock that moves once a
        # frame), which nearest-stamp pairing takes in its stride; a clock gone back it cannot.
        faulty = [c for c in (coverage(name, series.stamps) for name, series in checked.items())
                  if c.order.backwards]
        if faulty:
            raise BagError("stamps going back in time, no metrics written: %s"
                           % "; ".join(c.describe() for c in faulty))
        if "asv" not in tether or topics.asv_pose not in found \
                or topics.asv_detections not in found:
            raise BagError("S's bag is needed: %s, %s and %s (see --pose-topic)"
                           % (topics.tether["asv"], topics.asv_detections, topics.asv_pose))
        pose, detections = found[topics.asv_pose], found[topics.asv_detections]
        depth = found.get(topics.auv_depth)
        return cls(tether, (pose.stamps, pose.messages), (detections.stamps, detections.messages),
                   goal_of(found[topics.path]) if topics.path in found else None,
                   (depth.stamps, np.array([m.z for m in depth.messages])) if depth else None,
                   cover)

    def asv_xy(self) -> np.ndarray:
        xy = [[m.pose.position.x, m.pose.position.y] for m in self.asv_pose[1]]
        return np.array(xy).reshape(-1, 2)


def estimated_distance(run: FieldRun, rec: Reconstruction) -> np.ndarray:
    """|U_pnp - S_slam| at each reconstructed instant, S's position the nearest SLAM pose within
    pairing.tolerance (NaN where there is none: excluded from the metrics)."""
    s = run.asv_xy()
    if not len(rec.t):
        return np.zeros(0)
    j = nearest_sample(rec.t, run.asv_pose[0])
    d = np.full(len(rec.t), np.nan)
    ok = j >= 0
    sx, sy = s[j[ok], 0], s[j[ok], 1]
    d[ok] = np.hypot(rec.position[ok, 0] - sx, rec.position[ok, 1] - sy)
    return d


def field_metrics(run: FieldRun, rec: Reconstruction,
                  params: MetricParams = MetricParams()) -> Dict:
    paired = estimated_distance(run, rec)
    d = paired[np.isfinite(paired)]
    dt = np.diff(rec.t) if len(rec.t) > 1 else np.zeros(0)
    frame = float(np.median(dt)) if len(dt) else 0.0
    for_good = [lost_for_good(tt.t, tt.los, params.lost_for_good_s) for tt in run.tether.values()]
    broken = all(for_good) or (len(d) > 0 and bool(d[-1] > params.break_distance_m))
    s = run.asv_xy()
    reached = run.goal is not None and bool(np.any(
        np.hypot(s[:, 0] - run.goal[0], s[:, 1] - run.goal[1]) < params.goal_radius_m))
    stamps = run.tether["asv"].t
    out = {
        "duration_s": float(stamps[-1] - stamps[0]) if len(stamps) else 0.0,
        "reconstructed_images": int(len(rec.t)),
        "paired_images": int(len(d)),
        "max_estimated_distance_m": float(np.max(d)) if len(d) else None,
        "final_estimated_distance_m": float(d[-1]) if len(d) else None,
        "time_above_break_s": float(np.sum(d > params.break_distance_m) * frame),
        "formation_broken": bool(broken),
        "mission_completed": reached and not broken,
        "los_lost_s": {r: lost_time(tt.t, tt.los) for r, tt in run.tether.items()},
        "break_distance_m": params.break_distance_m,
        "gaps": sum(len(c.gaps) for c in run.coverage.values()),
        "topics": {topic: c.as_dict() for topic, c in run.coverage.items()},
    }
    if run.auv_depth is not None and len(run.auv_depth[1]):
        z = run.auv_depth[1]
        out["auv_depth_m"] = {"min": float(np.min(z)), "max": float(np.max(z)),
                              "mean": float(np.mean(z))}
    return out
