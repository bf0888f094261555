"""Planar map registration (x, y, yaw): where one robot's map sits in another map, verified before it is
trusted.

The pipeline: keep the returns in a height band (walls and obstacles, not the floor), project them to a
2D grid, describe each cell with Open3D's FPFH feature (normals in the plane, oriented toward the sensor
that saw them), match features, run a seeded two-point SE(2) RANSAC on the matches, refine the best
distinct hypotheses with a point-to-line ICP, and verify.

Open3D's own RANSAC is multi-threaded and not reproducible even with ``o3d.utility.random.seed``
(isl-org/Open3D#7475, #6225), and shared/ must be deterministic: so the RANSAC and the ICP here are numpy
and scipy (single-threaded, seeded); Open3D computes the features (per point, order-independent).

Verification (``Verdict``): enough overlap (source cells near the target), enough fitness (of those, the
fraction within ``inlier_m``), a low inlier RMSE, a well-constrained ICP (a long corridor leaves the
translation along it free), no second distinct hypothesis nearly as good (symmetric rooms), and agreement
between independent attempts (other seeds and other feature subsets). Any doubt refuses.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from scipy.spatial import cKDTree

from shared.geometry import Pose2D, wrap_angle

WALL_SIDE_M = 0.3  # the free floor this close to an agreeing wall tells the side it was seen from
FREE_MATCH_CELLS = 2.0  # a free cell within this many cells of the other map's free floor is seen by both


@dataclass(frozen=True)
class RegistrationSettings:
    """Thresholds of the planar registration; lengths in metres, angles in degrees."""

    band_lo_m: float = 0.08  # heights kept: above the floor's returns ...
    band_hi_m: float = 0.45  # ... and within the robots' sensor band (walls and obstacles)
    cell_m: float = 0.05  # the grid the ICP and the verification work on
    feature_cell_m: float = 0.10  # the coarser grid the features are computed on
    normal_neighbours: int = 8  # cells in the PCA that gives each cell its normal
    feature_radius_m: float = 0.6  # FPFH support radius
    feature_max_nn: int = 120
    min_source_cells: int = 250  # "enough structure": fewer cells (12.5 m of wall at 5 cm) are not tried
    min_target_cells: int = 250
    ransac_iterations: int = 3000
    ransac_inlier_m: float = 0.2  # a match agrees with a hypothesis within this distance
    ransac_min_pair_m: float = 0.4  # the two sampled matches must be this far apart (a stable yaw)
    ransac_edge_tolerance: float = 0.1  # relative length difference of the sampled pair, source vs target
    top_modes: int = 5  # distinct RANSAC hypotheses refined by ICP
    mode_separation_m: float = 0.5  # two hypotheses farther apart than this (or the angle) are distinct
    mode_separation_deg: float = 10.0
    icp_schedule_m: tuple[float, ...] = (0.4, 0.2, 0.1, 0.1, 0.06)  # max correspondence per stage
    icp_iterations_per_stage: int = 6
    inlier_m: float = 0.06  # a source cell agrees with the target within this distance
    overlap_m: float = 0.5  # a source cell within this distance of the target is in the overlap
    min_overlap_cells: int = 300  # 15 m of wall at 5 cm
    min_fitness: float = 0.6  # inliers / overlap cells
    max_rmse_m: float = 0.03  # inlier point-to-point RMSE
    min_constraint: float = 0.1  # weakest translation direction's share of the normals (corridor: ~0)
    ambiguity_ratio: float = 0.9  # a distinct runner-up with this share of the best's score: refused ...
    min_margin_cells: int = 50  # ... or less than this many cells (2.5 m of wall) behind it
    max_conflict_share: float = 0.05  # source walls on the target's free space, per overlap cell
    attempts: int = 3  # independent attempts (seeds and feature subsets) that must agree
    attempt_subset: float = 0.8  # share of the source feature cells each attempt uses
    agree_m: float = 0.08  # attempts agree within this translation ...
    agree_deg: float = 1.5  # ... and this yaw


class Verdict(StrEnum):
    """The outcome of a registration; only ACCEPTED carries a trusted transform."""

    ACCEPTED = "accepted"
    TOO_LITTLE_STRUCTURE = "too_little_structure"
    NO_HYPOTHESIS = "no_hypothesis"
    SMALL_OVERLAP = "small_overlap"
    POOR_FIT = "poor_fit"
    DEGENERATE = "degenerate"
    AMBIGUOUS = "ambiguous"
    DISAGREE = "disagree"
    WRONG_SIDE = "wrong_side"  # the source saw the walls it matches from their far side


@dataclass(frozen=True)
class Fit:
    """How well a transform lays the source grid on the target grid."""

    transform: Pose2D
    overlap_cells: int
    inliers: int
    fitness: float  # inliers / overlap cells
    rmse_m: float
    constraint: float  # weakest translation direction's share of the normals (1/2 at best)
    conflicts: int = 0  # source cells on the target's free space, away from its walls (evidence against)

    @property
    def score(self) -> int:
        """Return the evidence for the transform: cells that agree minus cells that contradict."""
        return self.inliers - self.conflicts


@dataclass(frozen=True)
class Registration:
    """A registration's verdict, its best fit (None when nothing was fitted) and the runner-up's share."""

    verdict: Verdict
    fit: Fit | None = None
    runner_up_ratio: float = 0.0
    detail: str = ""

    @property
    def accepted(self) -> bool:
        """Return True when the transform is verified."""
        return self.verdict is Verdict.ACCEPTED


# --- clouds -> grids -------------------------------------------------------------------------------------


def band_cells(points: np.ndarray, cell_m: float, lo_m: float, hi_m: float) -> np.ndarray:
    """Return the (K, 2) centres of the 2D cells holding returns between heights ``lo_m`` and ``hi_m``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    keep = (pts[:, 2] >= lo_m) & (pts[:, 2] <= hi_m)
    return grid_cells(pts[keep, :2], cell_m)


def grid_cells(xy: np.ndarray, cell_m: float) -> np.ndarray:
    """Return the sorted unique (K, 2) cell centres of 2D points on a grid of ``cell_m``."""
    if len(xy) == 0:
        return np.zeros((0, 2))
    keys = np.unique(np.floor(np.asarray(xy, dtype=float) / cell_m).astype(np.int64), axis=0)
    return (keys + 0.5) * cell_m


def transform_xy(T: Pose2D, xy: np.ndarray) -> np.ndarray:
    """Return (N, 2) points moved by the planar transform T."""
    c, s = math.cos(T.yaw), math.sin(T.yaw)
    return np.column_stack([c * xy[:, 0] - s * xy[:, 1] + T.x, s * xy[:, 0] + c * xy[:, 1] + T.y])


def cell_normals(xy: np.ndarray, views: np.ndarray | None, k: int) -> np.ndarray:
    """Return unit 2D normals by PCA over ``k`` neighbours, each turned toward its nearest viewpoint (a
    wall is seen from one side; FPFH needs consistent signs)."""
    n = len(xy)
    if n < 3:
        return np.tile([1.0, 0.0], (n, 1))
    _, idx = cKDTree(xy).query(xy, k=min(k, n))
    nb = xy[idx] - xy[idx].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb)
    _, vecs = np.linalg.eigh(cov)
    normals = vecs[:, :, 0]  # the smallest eigenvalue's vector: across the wall
    if views is not None and len(views):
        _, vi = cKDTree(np.asarray(views, dtype=float)).query(xy)
        towards = np.asarray(views, dtype=float)[vi] - xy
    else:
        towards = xy.mean(axis=0) - xy
    flip = np.einsum("ni,ni->n", normals, towards) < 0
    normals[flip] *= -1.0
    return normals


def fpfh_features(xy: np.ndarray, normals: np.ndarray, s: RegistrationSettings) -> np.ndarray:
    """Return the (K, 33) FPFH features of planar cells (Open3D; the cloud lies in the plane z = 0)."""
    import open3d as o3d  # imported here: the rest of shared/ never needs it

    pc = o3d.geometry.PointCloud()
    pc.points = o3d.utility.Vector3dVector(np.column_stack([xy, np.zeros(len(xy))]))
    pc.normals = o3d.utility.Vector3dVector(np.column_stack([normals, np.zeros(len(xy))]))
    param = o3d.geometry.KDTreeSearchParamHybrid(radius=s.feature_radius_m, max_nn=s.feature_max_nn)
    return np.asarray(o3d.pipelines.registration.compute_fpfh_feature(pc, param).data).T.copy()


# --- RANSAC ------------------------------------------------------------------------------------------------


def rigid_2d(src: np.ndarray, dst: np.ndarray) -> Pose2D:
    """Return the least-squares planar transform taking ``src`` (N, 2) onto ``dst`` (N, 2)."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    yaw = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])), float(np.sum(a * b)))
    c, s = math.cos(yaw), math.sin(yaw)
    t = cd - np.array([c * cs[0] - s * cs[1], s * cs[0] + c * cs[1]])
    return Pose2D(float(t[0]), float(t[1]), yaw)


def ransac_hypotheses(
    src: np.ndarray, dst: np.ndarray, s: RegistrationSettings, rng: np.random.Generator
) -> list[tuple[int, Pose2D]]:
    """Return distinct (inlier count, transform) hypotheses, best first, from matched pairs src[i]->dst[i]
    by two-point SE(2) RANSAC (vectorised; the sample is the seeded ``rng``'s)."""
    n = len(src)
    if n < 3:
        return []
    i = rng.integers(0, n, s.ransac_iterations)
    j = rng.integers(0, n, s.ransac_iterations)
    ds, dd = src[j] - src[i], dst[j] - dst[i]
    ls, ld = np.hypot(ds[:, 0], ds[:, 1]), np.hypot(dd[:, 0], dd[:, 1])
    ok = (ls >= s.ransac_min_pair_m) & (np.abs(ls - ld) <= s.ransac_edge_tolerance * ls)
    i, j, ds, dd = i[ok], j[ok], ds[ok], dd[ok]
    if len(i) == 0:
        return []
    yaw = np.arctan2(dd[:, 1], dd[:, 0]) - np.arctan2(ds[:, 1], ds[:, 0])
    c, sn = np.cos(yaw), np.sin(yaw)
    mid_s, mid_d = (src[i] + src[j]) / 2, (dst[i] + dst[j]) / 2
    tx = mid_d[:, 0] - (c * mid_s[:, 0] - sn * mid_s[:, 1])
    ty = mid_d[:, 1] - (sn * mid_s[:, 0] + c * mid_s[:, 1])
    # Inliers of every hypothesis at once: (H, N) residuals.
    px = c[:, None] * src[None, :, 0] - sn[:, None] * src[None, :, 1] + tx[:, None]
    py = sn[:, None] * src[None, :, 0] + c[:, None] * src[None, :, 1] + ty[:, None]
    inl = (px - dst[None, :, 0]) ** 2 + (py - dst[None, :, 1]) ** 2 <= s.ransac_inlier_m**2
    counts = inl.sum(axis=1)
    order = np.argsort(-counts, kind="stable")
    modes: list[tuple[int, Pose2D]] = []
    for h in order:
        if counts[h] < 3 or len(modes) >= s.top_modes:
            break
        m = inl[h]
        T = rigid_2d(src[m], dst[m])  # re-fit on the hypothesis' inliers
        if all(not _same_mode(T, other, s.mode_separation_m, s.mode_separation_deg) for _, other in modes):
            modes.append((int(counts[h]), T))
    return modes


def _same_mode(a: Pose2D, b: Pose2D, sep_m: float, sep_deg: float) -> bool:
    """Return True when two transforms are within ``sep_m`` and ``sep_deg`` of each other."""
    d_m, d_deg = pose_distance(a, b)
    return d_m <= sep_m and d_deg <= sep_deg


def pose_distance(a: Pose2D, b: Pose2D) -> tuple[float, float]:
    """Return (translation m, |yaw| deg) between two planar transforms."""
    return math.hypot(a.x - b.x, a.y - b.y), abs(math.degrees(wrap_angle(a.yaw - b.yaw)))


# --- ICP and the fit ---------------------------------------------------------------------------------------


@dataclass
class TargetGrid:
    """The target's cells, their normals and a KD-tree over them (built once, used by every attempt)."""

    xy: np.ndarray
    normals: np.ndarray
    tree: cKDTree
    free_tree: cKDTree | None = None  # the target's free cells (seen through), when known

    @classmethod
    def build(cls, xy: np.ndarray, views: np.ndarray | None, k: int,
              free: np.ndarray | None = None) -> TargetGrid:
        """Return the grid with normals and trees."""
        ft = cKDTree(free) if free is not None and len(free) else None
        return cls(xy, cell_normals(xy, views, k), cKDTree(xy), ft)


def icp_planar(src: np.ndarray, target: TargetGrid, T0: Pose2D, s: RegistrationSettings) -> Pose2D:
    """Return T refined by point-to-line ICP over the distance schedule (Gauss-Newton on x, y, yaw)."""
    T = T0
    for max_d in s.icp_schedule_m:
        for _ in range(s.icp_iterations_per_stage):
            p = transform_xy(T, src)
            d, idx = target.tree.query(p, distance_upper_bound=max_d)
            m = np.isfinite(d)
            if m.sum() < 10:
                return T
            p, q, n = p[m], target.xy[idx[m]], target.normals[idx[m]]
            r = np.einsum("ni,ni->n", n, p - q)
            J = np.column_stack([n[:, 0], n[:, 1], -n[:, 0] * p[:, 1] + n[:, 1] * p[:, 0]])
            H = J.T @ J + 1e-6 * np.eye(3)
            dx, dy, dth = np.linalg.solve(H, -J.T @ r)
            # The increment acts in the target frame: T <- (rotation dth about the origin, then dx, dy) T.
            T = Pose2D(float(dx), float(dy), float(dth)).compose(T)
            if abs(dth) < 1e-5 and math.hypot(dx, dy) < 1e-4:
                break
    return T


def evaluate_fit(src: np.ndarray, target: TargetGrid, T: Pose2D, s: RegistrationSettings) -> Fit:
    """Return the overlap, inliers, fitness, RMSE and constraint of ``src`` laid on the target by T."""
    p = transform_xy(T, src)
    d, idx = target.tree.query(p, distance_upper_bound=s.overlap_m)
    overlap = np.isfinite(d)
    inl = d <= s.inlier_m
    n_ov, n_in = int(overlap.sum()), int(inl.sum())
    rmse = float(np.sqrt(np.mean(d[inl] ** 2))) if n_in else math.inf
    constraint = 0.0
    if n_in >= 3:
        nrm = target.normals[idx[inl]]
        constraint = float(np.linalg.eigvalsh(nrm.T @ nrm / n_in)[0])
    conflicts = 0
    if target.free_tree is not None:
        off_walls = p[d > s.inlier_m]
        if len(off_walls):
            df, _ = target.free_tree.query(off_walls, distance_upper_bound=s.cell_m * 0.75)
            conflicts = int(np.isfinite(df).sum())
    return Fit(T, n_ov, n_in, n_in / n_ov if n_ov else 0.0, rmse, constraint, conflicts)


def wrong_side_share(
    source_cells: np.ndarray,
    source_free: np.ndarray,
    target_cells: np.ndarray,
    target_free: np.ndarray,
    T: Pose2D,
    s: RegistrationSettings = RegistrationSettings(),
) -> tuple[float, int]:
    """Return (the share of the source's free cells beside the walls it agrees on that lie where the
    target saw no free floor, their count). A wall is seen from its free side: a map laid on the far side of
    a wall has its free floor behind the target's wall (an arena's east wall laid on its west wall puts the
    robot's map outside, 10 m off, on thesis-multi), which no overlap or fitness test refuses, since
    outside nobody saw anything to conflict with. Laid right, the floor in front of a shared wall is
    mostly seen by both."""
    src = np.asarray(source_cells, dtype=float).reshape(-1, 2)
    tgt = np.asarray(target_cells, dtype=float).reshape(-1, 2)
    sf = np.asarray(source_free, dtype=float).reshape(-1, 2)
    tf = np.asarray(target_free, dtype=float).reshape(-1, 2)
    if len(src) < 3 or len(tgt) < 3 or not len(sf) or not len(tf):
        return 0.0, 0
    p = transform_xy(T, src)
    d, _ = cKDTree(tgt).query(p, distance_upper_bound=s.inlier_m)
    agree = p[np.isfinite(d)]
    if not len(agree):
        return 0.0, 0
    q = transform_xy(T, sf)
    near, _ = cKDTree(agree).query(q, distance_upper_bound=WALL_SIDE_M)
    q = q[np.isfinite(near)]
    if not len(q):
        return 0.0, 0
    seen, _ = cKDTree(tf).query(q, distance_upper_bound=FREE_MATCH_CELLS * s.cell_m)
    wrong = ~np.isfinite(seen)
    return float(wrong.mean()), int(wrong.sum())


# --- the registration --------------------------------------------------------------------------------------


@dataclass
class PreparedCloud:
    """A cloud's cells (fine grid), feature cells (coarse grid) and their features."""

    cells: np.ndarray
    feature_xy: np.ndarray
    features: np.ndarray


def prepare(cells: np.ndarray, views: np.ndarray | None, s: RegistrationSettings) -> PreparedCloud:
    """Return the cloud's fine cells with coarse feature cells and their FPFH features."""
    fxy = grid_cells(cells, s.feature_cell_m)
    if len(fxy) < 3:
        return PreparedCloud(cells, fxy, np.zeros((len(fxy), 33)))
    return PreparedCloud(cells, fxy, fpfh_features(fxy, cell_normals(fxy, views, s.normal_neighbours), s))


def register_planar(
    source_cells: np.ndarray,
    target_cells: np.ndarray,
    settings: RegistrationSettings = RegistrationSettings(),
    seed: int = 0,
    source_views: np.ndarray | None = None,
    target_views: np.ndarray | None = None,
    target_free: np.ndarray | None = None,
    possible: Callable[[Pose2D], bool] | None = None,
) -> Registration:
    """Return T_target_source (verified or refused) for two 2D cell sets (``band_cells``); ``*_views`` are
    the (K, 2) sensor positions that saw each set (normal orientation); ``target_free`` the target's free
    cells (a wall laid on them is evidence against a transform); ``possible`` rules hypotheses out before
    they are ranked (e.g. one that puts two robots in one place at one time is no hypothesis)."""
    s = settings
    if len(source_cells) < s.min_source_cells or len(target_cells) < s.min_target_cells:
        return Registration(Verdict.TOO_LITTLE_STRUCTURE, detail=f"{len(source_cells)}/{len(target_cells)}")
    src = prepare(np.asarray(source_cells, dtype=float), source_views, s)
    tgt = prepare(np.asarray(target_cells, dtype=float), target_views, s)
    grid = TargetGrid.build(tgt.cells, target_views, s.normal_neighbours, target_free)
    ftree = cKDTree(tgt.features)
    rng = np.random.default_rng(seed)
    results: list[Registration] = []
    for attempt in range(s.attempts):
        if attempt == 0:
            subset = np.arange(len(src.feature_xy))
        else:
            subset = np.sort(rng.choice(len(src.feature_xy), int(s.attempt_subset * len(src.feature_xy)),
                                        replace=False))
        _, match = ftree.query(src.features[subset])
        modes = ransac_hypotheses(src.feature_xy[subset], tgt.feature_xy[match], s, rng)
        results.append(_judge(src.cells, grid, modes, s, possible))
        if not results[-1].accepted:
            return results[-1]
    best = results[0]
    for other in results[1:]:
        a, b = best.fit.transform, other.fit.transform
        if not _same_mode(a, b, s.agree_m, s.agree_deg):
            return Registration(Verdict.DISAGREE, best.fit, best.runner_up_ratio,
                                f"attempts {a.as_tuple()} vs {b.as_tuple()}")
    return best


def _judge(src: np.ndarray, grid: TargetGrid, modes: list[tuple[int, Pose2D]],
           s: RegistrationSettings, possible: Callable[[Pose2D], bool] | None = None) -> Registration:
    """Refine each distinct hypothesis, keep the distinct possible refined fits, verify the best of them."""
    fits: list[Fit] = []
    for _, T0 in modes:
        f = evaluate_fit(src, grid, icp_planar(src, grid, T0, s), s)
        if possible is not None and not possible(f.transform):
            continue
        same = [i for i, g in enumerate(fits)
                if _same_mode(f.transform, g.transform, s.mode_separation_m, s.mode_separation_deg)]
        if not same:
            fits.append(f)
        elif f.score > fits[same[0]].score:
            fits[same[0]] = f
    if not fits:
        return Registration(Verdict.NO_HYPOTHESIS)
    fits.sort(key=lambda f: -f.score)
    best = fits[0]
    if len(fits) < 2 or best.score <= 0:
        return Registration(verify_fit(best, s), best, 0.0)
    runner = fits[1]
    ratio = max(runner.score, 0) / best.score
    if ratio >= s.ambiguity_ratio or best.score - runner.score < s.min_margin_cells:
        return Registration(Verdict.AMBIGUOUS, best, ratio,
                            f"runner-up {runner.transform.as_tuple()} scores {runner.score} vs {best.score}")
    return Registration(verify_fit(best, s), best, ratio)


def verify_fit(f: Fit, s: RegistrationSettings) -> Verdict:
    """Return ACCEPTED when a fit has the overlap, fitness, RMSE and constraint asked for, else why not."""
    if f.overlap_cells < s.min_overlap_cells:
        return Verdict.SMALL_OVERLAP
    if f.fitness < s.min_fitness or f.rmse_m > s.max_rmse_m:
        return Verdict.POOR_FIT
    if f.constraint < s.min_constraint:
        return Verdict.DEGENERATE
    if f.conflicts > s.max_conflict_share * f.overlap_cells:
        return Verdict.POOR_FIT
    return Verdict.ACCEPTED


def check_transform(
    source_cells: np.ndarray,
    target_cells: np.ndarray,
    T: Pose2D,
    settings: RegistrationSettings = RegistrationSettings(),
    target_views: np.ndarray | None = None,
    target_free: np.ndarray | None = None,
) -> Fit:
    """Return the fit of an accepted transform re-refined locally on the current maps (the ongoing check)."""
    src, grid = _source_and_grid(source_cells, target_cells, settings, target_views, target_free)
    return evaluate_fit(src, grid, icp_planar(src, grid, T, settings), settings)


def _source_and_grid(
    source_cells: np.ndarray,
    target_cells: np.ndarray,
    settings: RegistrationSettings,
    target_views: np.ndarray | None,
    target_free: np.ndarray | None,
) -> tuple[np.ndarray, TargetGrid]:
    """Return the source cells as floats and the target's grid (normals, views, free cells) for a check."""
    grid = TargetGrid.build(np.asarray(target_cells, dtype=float), target_views, settings.normal_neighbours,
                            target_free)
    return np.asarray(source_cells, dtype=float), grid


def check_seeded(
    source_cells: np.ndarray,
    target_cells: np.ndarray,
    T0: Pose2D,
    settings: RegistrationSettings = RegistrationSettings(),
    target_views: np.ndarray | None = None,
    target_free: np.ndarray | None = None,
) -> Fit:
    """Return the fit of a transform that other evidence gives (robots' sightings of each other), refined by
    ICP only as far as the maps constrain it: along a direction the walls leave free (a corridor, one wall),
    the source's centroid keeps where T0 puts it, and the ICP's yaw and its other direction are kept."""
    src, grid = _source_and_grid(source_cells, target_cells, settings, target_views, target_free)
    T = icp_planar(src, grid, T0, settings)
    fit = evaluate_fit(src, grid, T, settings)
    if fit.constraint >= settings.min_constraint or fit.inliers < 3:
        return fit
    d, idx = grid.tree.query(transform_xy(T, src), distance_upper_bound=settings.inlier_m)
    nrm = grid.normals[idx[np.isfinite(d)]]
    weak = np.linalg.eigh(nrm.T @ nrm)[1][:, 0]  # the translation the walls do not fix
    c = src.mean(axis=0)
    at_icp, at_seed = transform_xy(T, c[None])[0], transform_xy(T0, c[None])[0]
    slide = at_icp - at_seed
    want = at_seed + slide - weak * float(slide @ weak)
    rotated = transform_xy(Pose2D(0.0, 0.0, T.yaw), c[None])[0]
    T2 = Pose2D(float(want[0] - rotated[0]), float(want[1] - rotated[1]), T.yaw)
    return evaluate_fit(src, grid, T2, settings)


def fit_at(
    source_cells: np.ndarray,
    target_cells: np.ndarray,
    T: Pose2D,
    settings: RegistrationSettings = RegistrationSettings(),
    target_views: np.ndarray | None = None,
    target_free: np.ndarray | None = None,
) -> Fit:
    """Return the fit of ``T`` as it is, not refined."""
    src, grid = _source_and_grid(source_cells, target_cells, settings, target_views, target_free)
    return evaluate_fit(src, grid, T, settings)
