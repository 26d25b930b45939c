"""Self-occlusion: the chaser's own arm between a camera and the markers.

The arm is a chain of capsules (cylinders of the plant's link radius with
round ends) along the segments of the shared kinematics
(units/common/arm_model.py), from the joint angles the camera receives
(``q_arm``, connected to the plant's ``q``) and the arm data of the scenario's
[system] table. The renderer draws them over the target; this module decides,
from the same capsules, which markers the detector cannot use: a marker is
hidden when the line of sight from the camera centre to any sample point of
its quiet zone passes through a capsule.

What it models: a detector that loses every marker whose quiet zone is cut by
the arm (a real one loses most such markers; one it still decodes from a cut
border would have biased corners, which is worse, so the model refuses them
rather than fitting a deformed quad). A link merely grazing the quiet zone by
less than the sampling step may go unnoticed; the step is at most the link
radius, so a link crossing the marker always hides a sample point.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.units.common import quaternion as quat


@dataclass(frozen=True)
class ArmOcclusion:
    """The chaser's 7-DoF arm as capsules for the camera's self-occlusion: the
    kinematics of units/common/arm_model.py (the plant's and the navigation's)
    with the link radius of the plant's solid cylinders. host_is_ee: the camera
    rides on the end-effector E (arm camera), else on the bus C."""

    lengths_m: np.ndarray  # [li, l1, l2, lf, lo]
    r_A0_C: np.ndarray
    q_C_A0: np.ndarray
    link_radius_m: float
    host_is_ee: bool = False

    def _arm(self):
        from proxops.units.common.arm_model import Arm
        return Arm.kinematic(self.lengths_m, self.r_A0_C, self.q_C_A0, self.link_radius_m)

    def capsules_S(self, q_rad, r_S_B, R_B_S) -> tuple:
        """The links as (p0_S, p1_S, radius_m) in the camera frame S of a
        camera mounted on the host at r_S_B with rotation R_B_S."""
        from proxops.units.common import arm_model
        frames = arm_model.joint_frames_C(self._arm(), q_rad)
        points_C = [np.asarray(self.r_A0_C, float)] + [r for r, _ in frames]
        if self.host_is_ee:  # C -> E with the same kinematics
            r_E_C, q_C_E = frames[-1]
            R_E_C = quat.dcm(q_C_E).T
            points_B = [R_E_C @ (pt - r_E_C) for pt in points_C]
        else:
            points_B = points_C
        points_S = [R_B_S.T @ (pt - r_S_B) for pt in points_B]
        return tuple((a, b, float(self.link_radius_m)) for a, b in zip(points_S[:-1], points_S[1:])
                     if np.linalg.norm(b - a) > 1e-6)


Z_NEAR_M = 0.02  # the near plane: nothing nearer the camera is imaged (renderer and occlusion)


def clip_capsule(p0_S, p1_S, radius_m: float, z_near_m: float = Z_NEAR_M):
    """The part of a capsule's axis the camera images: clipped where the
    capsule would cross the near plane (axis at z >= z_near + r); None when
    all of it is nearer (a link beside or behind the camera, e.g. the one an
    arm camera is mounted on). The renderer draws, and the occlusion test
    uses, the same part."""
    p0, p1 = np.asarray(p0_S, float), np.asarray(p1_S, float)
    z_min = z_near_m + radius_m
    if p0[2] < z_min and p1[2] < z_min:
        return None
    if p0[2] < z_min or p1[2] < z_min:  # clip the axis at the near plane
        a, b = (p0, p1) if p0[2] < z_min else (p1, p0)
        a = a + (z_min - a[2]) / (b[2] - a[2]) * (b - a)
        p0, p1 = a, b
    return p0, p1


def sight_blocked(points_S: np.ndarray, capsules_S) -> np.ndarray:
    """For points (N, 3) in S: whether the segment from the camera centre (the
    origin of S) to the point passes through a capsule (p0_S, p1_S, radius_m)
    as the renderer draws it (clip_capsule). Blocked = the distance between
    that segment and the capsule's axis is below its radius."""
    points_S = np.asarray(points_S, dtype=float).reshape(-1, 3)
    blocked = np.zeros(len(points_S), bool)
    for p0, p1, radius in capsules_S:
        axis = clip_capsule(p0, p1, radius)
        if axis is not None:
            blocked |= _segment_distances(points_S, *axis) < radius
    return blocked


def _segment_distances(ends: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances between the segments [0, ends[i]] and the segment [a, b]:
    the closest points by the closed form of Ericson, Real-Time Collision
    Detection (2005), 5.1.9, vectorised over the first segments. Written out
    because it is a dozen numpy lines for hundreds of segments at once, where a
    collision library (hpp-fcl) would be called once per pair."""
    d1 = ends  # (N, 3): first segments from the origin
    d2 = b - a
    r = -a  # origin - a
    aa = np.einsum("ij,ij->i", d1, d1)
    e = float(d2 @ d2)
    f = float(d2 @ r)
    c = d1 @ r
    bb = d1 @ d2
    denom = aa * e - bb * bb
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * aa * e, np.clip((bb * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (bb * s + f) / e
        low, high = t < 0.0, t > 1.0
        s = np.where(low, np.clip(-c / aa, 0.0, 1.0), np.where(high, np.clip((bb - c) / aa, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = d1 * s[:, None] - (a + np.outer(t, d2))
    return np.linalg.norm(gap, axis=1)


def quad_samples(corners: np.ndarray, step_m: float) -> np.ndarray:
    """Points over a planar quadrilateral (4, 3), corners in order, at most
    ``step_m`` apart along either side (bilinear grid, edges and corners
    included)."""
    corners = np.asarray(corners, dtype=float)
    side = max(np.linalg.norm(corners[1] - corners[0]), np.linalg.norm(corners[3] - corners[0]))
    n = max(2, int(np.ceil(side / step_m)) + 1)
    u = np.linspace(0.0, 1.0, n)
    uu, vv = (g.ravel()[:, None] for g in np.meshgrid(u, u))
    top = corners[0] + uu * (corners[1] - corners[0])
    bottom = corners[3] + uu * (corners[2] - corners[3])
    return top + vv * (bottom - top)


def hidden_markers(markers, to_S, capsules_S) -> frozenset:
    """Ids of the ArUco markers (markers.ArucoMarker) whose quiet zone the
    capsules cut as seen from the camera; ``to_S`` maps points (N, 3) in T
    to S. The quiet zone is sampled at most one link radius apart."""
    capsules_S = [c for c in capsules_S if c[2] > 0.0]
    if not capsules_S:
        return frozenset()
    step = min(radius for _, _, radius in capsules_S)
    hidden = set()
    for marker in markers:
        if np.any(sight_blocked(to_S(quad_samples(marker.quiet_T, step)), capsules_S)):
            hidden.add(marker.marker_id)
    return frozenset(hidden)
