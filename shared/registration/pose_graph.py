"""A small SE(2) pose graph: robots as nodes, verified pairwise registrations as edges, the root fixed.

Two robots whose maps do not overlap may both overlap a third: the graph places both in the root frame by
composing edges along a maximum-weight spanning tree from the root, checks every other edge (a cycle) for
consistency, leaves out the nodes an inconsistent cycle touches, and refines the rest by least squares.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

from shared.geometry import Pose2D, wrap_angle


@dataclass(frozen=True)
class PoseGraphSettings:
    """Consistency tolerance of a cycle (metres, degrees) and the refinement's iterations."""

    cycle_tolerance_m: float = 0.15
    cycle_tolerance_deg: float = 3.0
    refine_iterations: int = 10
    yaw_weight_m: float = 1.0  # metres one radian of yaw counts as in the least squares


@dataclass(frozen=True)
class Edge:
    """A verified registration: ``T_a_b`` places b's frame in a's; ``weight`` (e.g. inliers) ranks edges."""

    a: str
    b: str
    T_a_b: Pose2D
    weight: float = 1.0


@dataclass
class Placement:
    """Each placed node's transform into the root frame, and the edges found inconsistent."""

    poses: dict[str, Pose2D] = field(default_factory=dict)
    inconsistent: list[Edge] = field(default_factory=list)


def _residual(Ta: Pose2D, Tb: Pose2D, e: Edge) -> tuple[float, float, float]:
    """Return (dx, dy, dyaw) of edge ``e`` against node poses Ta, Tb (zero when they agree)."""
    d = Tb.inverse().compose(Ta.compose(e.T_a_b))
    return d.x, d.y, wrap_angle(d.yaw)


def _spanning_tree(root: str, edges: list[Edge]) -> tuple[dict[str, Pose2D], set[int]]:
    """Return the poses from a maximum-weight spanning tree grown from ``root`` and the tree's edge ids."""
    adj: dict[str, list[tuple[int, str, Pose2D]]] = {}
    for i, e in enumerate(edges):
        adj.setdefault(e.a, []).append((i, e.b, e.T_a_b))
        adj.setdefault(e.b, []).append((i, e.a, e.T_a_b.inverse()))
    poses, used = {root: Pose2D()}, set()
    heap = [(-edges[i].weight, i, other, T) for i, other, T in adj.get(root, [])]
    heapq.heapify(heap)
    while heap:
        _, i, node, T_from_to = heapq.heappop(heap)
        if node in poses:
            continue
        e = edges[i]
        frm = e.a if node == e.b else e.b
        poses[node] = poses[frm].compose(T_from_to)
        used.add(i)
        for j, other, T in adj.get(node, []):
            if other not in poses:
                heapq.heappush(heap, (-edges[j].weight, j, other, T))
    return poses, used


def place(root: str, edges: list[Edge], settings: PoseGraphSettings = PoseGraphSettings()) -> Placement:
    """Return the root-frame transform of every node connected to ``root`` by consistent edges."""
    s = settings
    edges = sorted(edges, key=lambda e: (-e.weight, e.a, e.b))  # deterministic order
    poses, tree = _spanning_tree(root, edges)
    out = Placement()
    doubtful: set[str] = set()
    for i, e in enumerate(edges):
        if i in tree or e.a not in poses or e.b not in poses:
            continue
        dx, dy, dyaw = _residual(poses[e.a], poses[e.b], e)
        if math.hypot(dx, dy) > s.cycle_tolerance_m or abs(math.degrees(dyaw)) > s.cycle_tolerance_deg:
            out.inconsistent.append(e)
            doubtful |= {e.a, e.b}
    doubtful.discard(root)
    kept = {n: T for n, T in poses.items() if n not in doubtful}
    good = [e for e in edges if e.a in kept and e.b in kept]
    out.poses = refine(root, kept, good, s) if len(good) > len(kept) - 1 else kept
    # A node cut off by a doubtful one is no longer connected through trusted edges.
    reach, _ = _spanning_tree(root, good)
    out.poses = {n: T for n, T in out.poses.items() if n in reach}
    return out


def refine(root: str, poses: dict[str, Pose2D], edges: list[Edge], s: PoseGraphSettings) -> dict[str, Pose2D]:
    """Return the poses refined by weighted Gauss-Newton over all edges (root fixed; numeric Jacobian)."""
    names = sorted(n for n in poses if n != root)
    if not names:
        return dict(poses)
    col = {n: 3 * k for k, n in enumerate(names)}
    x = np.array([v for n in names for v in poses[n].as_tuple()], dtype=float)

    def unpack(v: np.ndarray) -> dict[str, Pose2D]:
        out = {root: poses[root]}
        out.update({n: Pose2D(*v[col[n]:col[n] + 3]) for n in names})
        return out

    def residuals(v: np.ndarray) -> np.ndarray:
        P = unpack(v)
        r = []
        for e in edges:
            dx, dy, dyaw = _residual(P[e.a], P[e.b], e)
            w = math.sqrt(e.weight)
            r += [w * dx, w * dy, w * s.yaw_weight_m * dyaw]
        return np.array(r)

    eps = 1e-6
    for _ in range(s.refine_iterations):
        r0 = residuals(x)
        J = np.column_stack([(residuals(x + eps * np.eye(len(x))[k]) - r0) / eps for k in range(len(x))])
        dx = np.linalg.lstsq(J, -r0, rcond=None)[0]
        x = x + dx
        if np.max(np.abs(dx)) < 1e-7:
            break
    return unpack(x)
