"""The tighter bound for seeing all of the volume (docs/lower-bound.md, "The tour over disjoint seeing sets").

A voxel can be seen only while some robot stands in its *seeing set*: the floor places from which the sensor
could see a point of it. ``SeeingSets`` over-approximates that set with the same generous rules as the
earliest-see times (any yaw, the full range plus a slack, only certain occlusion, the sampling's reach), so
the true set lies inside it. If the sets of some voxels are pairwise disjoint, a fleet that sees all of them
has visited every one of those sets, one after another along its robots' paths, and each step between two
sets (or from a start) is at least the least floor distance between them (``FloorGraph.distance_lb_m``).
``longest_path_lb_m`` turns that into a bound on the longest robot path with spanning trees, and driving it
from rest takes at least its ramp time."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage
from scipy.sparse.csgraph import minimum_spanning_tree

from shared.lower_bound import FloorGraph, Layers, Motion, Prism, pack_prisms, ramp_time_s, sector_blocks


@dataclass(frozen=True)
class TourBoundSettings:
    """Which voxels the bound tries, and how many sets it keeps; metres."""

    candidate_spacing_m: float = 0.25  # voxel columns tried, one per lattice step
    max_sets: int = 120  # disjoint sets kept at most (each costs one floor distance field)

    def __post_init__(self) -> None:
        if self.candidate_spacing_m <= 0 or self.max_sets < 1:
            raise ValueError(f"bad tour-bound settings: {self}")


@dataclass(frozen=True)
class TourBound:
    """The bound (s) on seeing all of the volume; the voxels (x, y, z of their centres) it used, their
    seeing sets (floor cells), the spanning tree's length over them and the starts (m)."""

    time_s: float
    voxels_xyz: np.ndarray
    spanning_tree_m: float
    sets: list[np.ndarray]
    longest_path_m: float  # the bound on the longest robot path that the time is the ramp of


@dataclass(frozen=True)
class FloorFrame:
    """The floor the bound's robots stand on: a wide free mask, its cell [0,0]'s lower corner, cell (m)."""

    free: np.ndarray
    corner_xy: np.ndarray
    cell_m: float

    def cells_of(self, xy: np.ndarray) -> np.ndarray:
        """Return the (N, 2) cells of metre points."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.floor((xy - self.corner_xy) / self.cell_m).astype(int)


@numba.njit(cache=True, nogil=True)
def _seeing_samples(px, py, k, block, reach_lo, reach_hi, sectors, step, n_samples):
    """Return the (M, 2) sample points from which layer k of the column at (px, py) could be seen: on each
    sector's middle ray, between the layer's reach and the sector's hiding distance (as in the kernel of
    ``earliest_see_s``, whose nearest-sample rounding this shares)."""
    alpha = 2.0 * math.pi / sectors
    out = np.empty((sectors * n_samples, 2))
    m = 0
    for e in range(sectors):
        hi = min(reach_hi[k], block[k, e])
        if hi < reach_lo[k]:
            continue
        th = (e + 0.5) * alpha
        ux, uy = math.cos(th), math.sin(th)
        j1 = int(math.floor(reach_lo[k] / step + 0.5))
        j2 = min(int(math.floor(hi / step + 0.5)), n_samples - 1)
        for j in range(j1, j2 + 1):
            out[m, 0] = px + j * step * ux
            out[m, 1] = py + j * step * uy
            m += 1
    return out[:m]


class SeeingSets:
    """Over-approximated seeing sets of voxels: floor cells within ``reach_m`` (centre to centre) of a
    sample that could see the voxel, the reach of ``earliest_see_s``'s sampling argument."""

    def __init__(
        self, layers: Layers, prisms: list[Prism], floor: FloorFrame, reach_m: float, sectors: int,
        step_m: float,
    ) -> None:
        self.layers, self.floor, self.sectors, self.step_m = layers, floor, sectors, step_m
        self.verts, self.offsets, self.z = pack_prisms(prisms)
        self.reach_max_m = float(np.max(layers.reach_hi_m, initial=0.0))
        self.n_samples = int(math.ceil(self.reach_max_m / step_m)) + 2
        r = int(math.ceil(reach_m / floor.cell_m))
        ii, jj = np.mgrid[-r : r + 1, -r : r + 1]
        self.footprint = np.hypot(ii, jj) * floor.cell_m <= reach_m + 1e-9

    def samples(self, x: float, y: float) -> list[np.ndarray]:
        """Return per layer the sample points of the column at (x, y) that could see that layer."""
        lay = self.layers
        block = sector_blocks(
            x, y, lay.cover_lo, lay.cover_hi, self.verts, self.offsets, self.z, self.sectors, self.reach_max_m
        )
        return [
            _seeing_samples(x, y, k, block, lay.reach_lo_m, lay.reach_hi_m, self.sectors, self.step_m,
                            self.n_samples)
            for k in range(len(lay.cover_lo))
        ]

    def cells(self, samples: np.ndarray) -> np.ndarray:
        """Return the (K, 2) floor cells of the set that ``samples`` stand for."""
        f = self.floor
        nx, ny = f.free.shape
        c = f.cells_of(samples)
        c = c[(c[:, 0] >= 0) & (c[:, 0] < nx) & (c[:, 1] >= 0) & (c[:, 1] < ny)]
        if len(c) == 0:
            return np.zeros((0, 2), dtype=int)
        lo = np.maximum(c.min(axis=0) - self.footprint.shape[0], 0)
        hi = np.minimum(c.max(axis=0) + self.footprint.shape[0] + 1, (nx, ny))
        window = np.zeros(tuple(hi - lo), dtype=bool)
        window[c[:, 0] - lo[0], c[:, 1] - lo[1]] = True
        grown = ndimage.binary_dilation(window, structure=self.footprint)
        return np.argwhere(grown & f.free[lo[0] : hi[0], lo[1] : hi[1]]) + lo


@dataclass(frozen=True)
class Candidate:
    """A voxel the bound may use: its column (x, y), its layer, and the samples that could see it."""

    x_m: float
    y_m: float
    layer: int
    samples: np.ndarray


def candidates(sets: SeeingSets, columns_xy: np.ndarray, layer_masks: np.ndarray) -> list[Candidate]:
    """Return one candidate per column (N, 2): of its explorable layers (``layer_masks`` (N, Z) bool) the one
    the fewest samples could see; a column none of whose layers any sample sees is skipped."""
    out = []
    for (x, y), layers in zip(columns_xy, layer_masks, strict=True):
        per_layer = sets.samples(float(x), float(y))
        best = None
        for k in np.flatnonzero(layers):
            n = len(per_layer[k])
            if n and (best is None or n < len(per_layer[best])):
                best = int(k)
        if best is not None:
            out.append(Candidate(float(x), float(y), best, per_layer[best]))
    return out


def disjoint_sets(
    sets: SeeingSets, found: list[Candidate], max_sets: int
) -> tuple[list[np.ndarray], list[int]]:
    """Return pairwise disjoint seeing sets (cells) of some of the candidates, taken smallest first (the
    fewest samples), and their indices in ``found``."""
    order = sorted(range(len(found)), key=lambda v: (len(found[v].samples), v))
    taken = np.zeros_like(sets.floor.free)
    out, used = [], []
    for v in order:
        cells = sets.cells(found[v].samples)
        if len(cells) == 0 or taken[cells[:, 0], cells[:, 1]].any():
            continue
        taken[cells[:, 0], cells[:, 1]] = True
        out.append(cells)
        used.append(v)
        if len(out) >= max_sets:
            break
    return out, used


def set_distances(graph: FloorGraph, sets: list[np.ndarray], start_cells: np.ndarray) -> np.ndarray:
    """Return the (n + 1, n + 1) floor distance bounds (m) between the starts (node 0, as one) and the n
    sets: the least over a set's cells of the other's distance field; inf where one cannot reach the other."""
    n = len(sets)
    d = np.zeros((n + 1, n + 1))
    fields = [graph.distance_lb_m(start_cells)] + [graph.distance_lb_m(c) for c in sets[:-1]]
    for i, field in enumerate(fields):
        for j in range(i + 1, n + 1):
            c = sets[j - 1]
            d[i, j] = d[j, i] = float(np.min(field[c[:, 0], c[:, 1]]))
    return d


def tree_edges_m(d: np.ndarray) -> np.ndarray:
    """Return the edge lengths (m, ascending) of the minimum spanning tree over the distance matrix."""
    if len(d) < 2:
        return np.zeros(0)
    # csgraph reads a zero as "no edge": sets that touch get a tiny length instead
    tree = minimum_spanning_tree(np.where(d > 0.0, d, 1e-12) * (1.0 - np.eye(len(d))))
    edges = np.sort(tree.data)
    return np.where(edges > 1e-9, edges, 0.0)


def spanning_tree_m(graph: FloorGraph, sets: list[np.ndarray], start_cells: np.ndarray) -> float:
    """Return the minimum spanning tree's length (m) over the sets and the starts (one node), each edge the
    floor distance bound between the two; inf when some set cannot be reached."""
    return _tree_m(set_distances(graph, sets, start_cells)) if sets else 0.0


def _tree_m(d: np.ndarray) -> float:
    """Return the spanning tree's length (m) over the distance matrix; inf when a node cannot be reached."""
    return float(tree_edges_m(d).sum()) if np.isfinite(d).all() else math.inf


def longest_path_lb_m(d: np.ndarray, robots: int) -> float:
    """Return a lower bound (m) on the longest robot path of a fleet of ``robots`` that visits every set of
    ``d`` (``set_distances``; node 0 the starts).

    Two bounds, the larger is kept. (1) The paths joined at the starts span all nodes: total >= the tree
    over all, and the longest >= total / robots. (2) If k robots move, each first drives at least the least
    start-to-set distance, and their visits form k paths over the sets, a spanning forest of k trees,
    which weighs at least the sets' own tree less its k - 1 longest edges; the longest path is at least a
    k-th of the sum. k is not known, so the least over k = 1..robots counts."""
    n = len(d) - 1
    if n <= 0:
        return 0.0
    if not np.isfinite(d).all():
        return math.inf
    joined = float(tree_edges_m(d).sum()) / robots
    own = tree_edges_m(d[1:, 1:])[::-1]  # the sets' own tree, longest edge first
    first_m = float(d[0, 1:].min())
    total = float(own.sum())
    by_k = [(total - float(own[: k - 1].sum()) + k * first_m) / k for k in range(1, robots + 1)]
    return max(joined, min(by_k))


def tour_bound(
    sets: SeeingSets,
    found: list[Candidate],
    z_of_layer: np.ndarray,
    graph: FloorGraph,
    start_cells: list[tuple[int, int]],
    robots: int,
    motion: Motion,
    s: TourBoundSettings = TourBoundSettings(),
) -> TourBound:
    """Return the bound on the time to see all of the ``found`` voxels with ``robots`` robots from their
    ``start_cells``; ``graph`` is the floor's (``sets`` stand on the part of it the starts reach)."""
    chosen, used = disjoint_sets(sets, found, s.max_sets)
    d = set_distances(graph, chosen, np.asarray(start_cells).reshape(-1, 2))
    path_m = longest_path_lb_m(d, max(robots, 1))
    xyz = np.array([(found[v].x_m, found[v].y_m, z_of_layer[found[v].layer]) for v in used]).reshape(-1, 3)
    t = ramp_time_s(path_m, motion.max_speed_mps, motion.max_accel_mps2)
    return TourBound(t, xyz, _tree_m(d), chosen, path_m)
