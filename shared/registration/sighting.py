"""Robots seen by robots: a hypothesis for the frame of an unplaced robot (initial poses unknown, issue 15).

Map registration needs structure that is not alike elsewhere; robots that start side by side in a plain room
see the same few walls, and the match is refused as ambiguous for minutes (thesis-multi: 70-428 s) while
they cannot see each other's place and collide. But they see each other: a robot's body is a cylinder of
known radius in the depth returns. Each sighting pairs a point of one frame with a point of the other:

- robot A sees a body centred at ``q`` (A's frame) at time t: if it is B, B's own position ``b(t)`` maps to
  ``q`` (``T_A_B · b(t) = q``);
- two such pairs with distinct points fix ``T_A_B`` (x, y, yaw), as in rendezvous map merging (Zhou and
  Roumeliotis, IROS 2006, where robots measure each other's relative pose).

A sighting may be of another robot or a round obstacle, so the pairs go through RANSAC; the hypothesis only
seeds the map check (``check_seeded``): the maps must still fit, without the ambiguity test that the
sightings settle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from shared.geometry import Pose2D
from shared.registration.planar import rigid_2d, transform_xy

MAX_HYPOTHESES = 2000  # pairs of pairs tried (all of them up to 63 pairs)
MAX_DISTINCT = 4  # distinct transforms kept from one set of pairs
FIT_ITERATIONS = 10  # Gauss-Newton steps of the fixed-radius fit (it converges in 3-4 from Kasa's centre)


@dataclass(frozen=True)
class SightingSettings:
    """How a body is found in a frame and how pairs become a transform; metres, degrees."""

    body_radius_m: float = 0.18  # shared.body.RobotBody.radius_m
    radius_tolerance_m: float = 0.03  # a fitted circle this far from the body's radius is something else
    # Heights of the returns used: the body's side below the sensor mount (0.35 m) and above the floor's.
    band_lo_m: float = 0.1
    band_hi_m: float = 0.3
    cluster_gap_m: float = 0.06  # returns closer than this belong to one surface (5 px at 3 m)
    min_points: int = 8
    max_fit_rmse_m: float = 0.012  # the depth noise at 3 m is 8 mm (SensorSpec), a flat wall fits no circle
    min_arc_deg: float = 40.0  # the seen arc, from the centre: a small bump of a wall is no body
    max_extent_m: float = 0.45  # a cluster wider than the body's diameter (and slack) is not one body
    # RANSAC over the pairs
    inlier_m: float = 0.08  # a pair agrees with a transform within this (SLAM noise, the fit, the stamps)
    min_spread_m: float = 0.4  # the inliers' points must span this on both sides (a stable yaw)
    min_inliers: int = 4
    max_pairs: int = 400  # the newest are kept


@dataclass(frozen=True)
class Sighting:
    """A body seen by ``robot`` at ``stamp_s``, centred at ``xy`` in that robot's own frame."""

    robot: str
    stamp_s: float
    xy: tuple[float, float]


def detect_bodies(
    origin: np.ndarray, hits: np.ndarray, s: SightingSettings = SightingSettings()
) -> np.ndarray:
    """Return the (K, 2) centres of robot-sized cylinders in one frame's returns (same frame as ``hits``)."""
    pts = np.asarray(hits, dtype=np.float64)
    if len(pts) == 0:
        return np.zeros((0, 2))
    xy = pts[(pts[:, 2] >= s.band_lo_m) & (pts[:, 2] <= s.band_hi_m), :2]
    if len(xy) < s.min_points:
        return np.zeros((0, 2))
    pairs = cKDTree(xy).query_pairs(s.cluster_gap_m, output_type="ndarray")
    n = len(xy)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    out = []
    o = np.asarray(origin, dtype=np.float64)[:2]
    for k in np.unique(label):
        c = _body_centre(xy[label == k], o, s)
        if c is not None:
            out.append(c)
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _body_centre(xy: np.ndarray, origin: np.ndarray, s: SightingSettings) -> np.ndarray | None:
    """Return the centre of a cluster that is a body's visible arc, else None."""
    if len(xy) < s.min_points or np.ptp(xy, axis=0).max() > s.max_extent_m:
        return None
    # Kasa's algebraic circle fit: x² + y² = a x + b y + c.
    A = np.column_stack([xy, np.ones(len(xy))])
    sol, *_ = np.linalg.lstsq(A, (xy**2).sum(axis=1), rcond=None)
    centre = sol[:2] / 2.0
    r2 = sol[2] + centre @ centre
    if not r2 > 0:
        return None
    r = math.sqrt(r2)
    if abs(r - s.body_radius_m) > s.radius_tolerance_m:
        return None
    d = np.hypot(*(xy - centre).T)
    if math.sqrt(np.mean((d - r) ** 2)) > s.max_fit_rmse_m:
        return None
    if np.hypot(*(centre - origin)) <= np.hypot(*(xy - origin).T).mean():
        return None  # the sensor sees a convex body's near side: its centre lies beyond the returns
    ang = np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0])
    if math.degrees(_arc_span(ang)) < s.min_arc_deg:
        return None
    return _fixed_radius_centre(xy, centre, s.body_radius_m)


def _fixed_radius_centre(xy: np.ndarray, centre: np.ndarray, radius_m: float) -> np.ndarray:
    """Return the centre of the circle of the body's known radius that fits the arc best (Gauss-Newton on
    the radial residuals from ``centre``): a free-radius fit of a short noisy arc is biased toward the
    sensor (2 cm at 1 m on thesis-multi)."""
    c = centre.astype(np.float64)
    for _ in range(FIT_ITERATIONS):
        v = xy - c
        d = np.maximum(np.hypot(*v.T), 1e-9)
        J = -v / d[:, None]  # d(|p - c|)/dc
        step, *_ = np.linalg.lstsq(J, -(d - radius_m), rcond=None)
        c = c + step
        if np.hypot(*step) < 1e-5:
            break
    return c


def _arc_span(angles: np.ndarray) -> float:
    """Return the angle (rad) spanned by directions on a circle: 2π less the largest gap between them."""
    a = np.sort(np.mod(angles, 2 * math.pi))
    gaps = np.diff(np.concatenate([a, a[:1] + 2 * math.pi]))
    return float(2 * math.pi - gaps.max())


def transform_from_pairs(
    src: np.ndarray, dst: np.ndarray, s: SightingSettings = SightingSettings(), seed: int = 0
) -> tuple[Pose2D | None, np.ndarray]:
    """Return (T with T · src ≈ dst, the inlier mask) by RANSAC over point pairs; T is None when no
    transform has ``min_inliers`` pairs spanning ``min_spread_m`` in both frames."""
    found = transform_hypotheses(src, dst, s, seed, max_kept=1)
    if found:
        return found[0]
    return None, np.zeros(len(np.asarray(src).reshape(-1, 2)), dtype=bool)


def transform_hypotheses(
    src: np.ndarray, dst: np.ndarray, s: SightingSettings = SightingSettings(), seed: int = 0,
    max_kept: int = MAX_DISTINCT,
) -> list[tuple[Pose2D, np.ndarray]]:
    """Return up to ``max_kept`` distinct transforms (T · src ≈ dst) that the pairs support, best first,
    each with its inlier mask: ``min_inliers`` pairs spanning ``min_spread_m`` in both frames. Distinct: on
    some inlier point they land more than ``inlier_m`` apart (robots in a row seen from the middle fit both
    "the one ahead" and "the one behind")."""
    src, dst = np.asarray(src, dtype=float).reshape(-1, 2), np.asarray(dst, dtype=float).reshape(-1, 2)
    n = len(src)
    if n < 2:
        return []
    rng = np.random.default_rng(seed)
    i, j = np.triu_indices(n, 1)
    if len(i) > MAX_HYPOTHESES:
        pick = rng.choice(len(i), MAX_HYPOTHESES, replace=False)
        i, j = i[pick], j[pick]
    # A pair of pairs is a hypothesis only if it is rigid: the same distance in both frames.
    ds, dd = np.hypot(*(src[i] - src[j]).T), np.hypot(*(dst[i] - dst[j]).T)
    ok = (ds >= s.min_spread_m) & (np.abs(ds - dd) <= 2 * s.inlier_m)
    tried: list[tuple[int, np.ndarray]] = []
    for a, b in zip(i[ok], j[ok], strict=True):
        T = rigid_2d(src[[a, b]], dst[[a, b]])
        inl = np.hypot(*(transform_xy(T, src) - dst).T) <= s.inlier_m
        if inl.sum() >= s.min_inliers:
            tried.append((int(inl.sum()), inl))
    tried.sort(key=lambda t: -t[0])
    kept: list[tuple[Pose2D, np.ndarray]] = []
    for _, inl in tried:
        if min(spread_m(src[inl]), spread_m(dst[inl])) < s.min_spread_m:
            continue
        T = rigid_2d(src[inl], dst[inl])
        if any(_apart_m(T, K, src[inl | kin]) <= s.inlier_m for K, kin in kept):
            continue
        kept.append((T, inl))
        if len(kept) >= max_kept:
            break
    return kept


def _apart_m(A: Pose2D, B: Pose2D, xy: np.ndarray) -> float:
    """Return how far apart (m) two transforms put the farthest of ``xy``."""
    return float(np.hypot(*(transform_xy(A, xy) - transform_xy(B, xy)).T).max())


def spread_m(xy: np.ndarray) -> float:
    """Return the larger side of the bounding box of (N, 2) points (0 for none)."""
    return float(np.ptp(xy, axis=0).max()) if len(xy) else 0.0
