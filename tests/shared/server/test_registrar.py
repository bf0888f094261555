"""The registrar in the server core: a robot of unknown frame placed by registration (no goals before),
a wrong transform withdrawn and the merged map rebuilt from the kept frames, then registered again."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.coordination.voronoi_coordinator import VoronoiCoordinator, VoronoiSettings
from shared.geometry import Aabb, Pose2D
from shared.merging import CloudFrame
from shared.registration.planar import Registration, Verdict, fit_at, pose_distance
from shared.registration.sighting import SightingSettings
from shared.server.registrar import MergeState, PathLog, Registrar, RegistrarEvents, RegistrarSettings
from shared.server.server_core import InitialPoses, ServerConfig, ServerCore
from tests.shared.registration.scenes import corridor_scene, office_scene, twin_rooms_scene

AREA = Aabb((-4.0, -3.0, 0.0), (4.0, 3.0, 0.5))
ROOT = Pose2D(-2.0, -1.5, 0.4)  # true start poses in the fleet frame
JOINER = Pose2D(1.5, 1.0, 2.5)
TRUTH = ROOT.inverse().compose(JOINER)  # T_root_joiner
PATCH_M = 2.0  # each synthetic frame sees the walls within this distance of a point
NO_MOVE = Pose2D()


def _frames(
    robot: str, start: Pose2D, n: int, seed: int, walls: np.ndarray | None = None
) -> list[CloudFrame]:
    """Frames of a robot that knows only its own frame (started at ``start``): patches of the room's walls
    (band heights), each seen from 2 m up and 0.6 m into the room, so that no ray crosses another wall."""
    walls = office_scene() if walls is None else walls
    rng = np.random.default_rng(seed)
    own = start.inverse()
    out = []
    for k in range(n):
        c = walls[rng.integers(len(walls))]
        near = walls[np.hypot(walls[:, 0] - c[0], walls[:, 1] - c[1]) < PATCH_M]
        pick = near[rng.choice(len(near), min(len(near), 400), replace=False)]
        local = own.transform_points(np.column_stack([pick, np.zeros(len(pick))]))
        local[:, 2] = rng.uniform(0.1, 0.4, len(local))
        local[:, :2] += rng.normal(0.0, 0.01, (len(local), 2))
        inward = -c / max(float(np.hypot(c[0], c[1])), 1e-6) * 0.6  # the viewpoint: 0.6 m into the room
        cx, cy = own.transform_point(float(c[0] + inward[0]), float(c[1] + inward[1]))
        origin = np.array([cx, cy, 2.0])
        out.append(CloudFrame(robot, k, 0.2 * k, origin, local, np.zeros((0, 3)), Pose2D()))
    return out


def _server() -> ServerCore:
    # The synthetic room stops growing: try again every 3 s, grown or not.
    cfg = ServerConfig(area_fleet=AREA, root_robot="r1", initial_poses=InitialPoses.UNKNOWN,
                       registrar=RegistrarSettings(retry_anyway_s=3.0))
    return ServerCore(cfg, VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0)))


def _feed(core: ServerCore, frames_by_robot: dict[str, list[CloudFrame]], t0: float, steps: int) -> list:
    return [_feed_at(core, frames_by_robot, k, t0 + k) for k in range(steps)]


def _feed_at(core: ServerCore, frames_by_robot: dict[str, list[CloudFrame]], k: int, now: float):
    """Feed second ``k`` of each robot's frames (4 a second) and run a cycle at ``now``."""
    core.on_state("r1", ROOT, Pose2D(), now, "exploring", frame_known=True)
    core.on_state("r2", Pose2D(), Pose2D(), now, "exploring", frame_known=False)
    for frames in frames_by_robot.values():
        for f in frames[k * 4:(k + 1) * 4]:
            core.on_cloud(f)
    return core.cycle(now)


def test_unknown_robot_gets_no_goal_until_placed_then_is_placed_accurately() -> None:
    core = _server()
    frames = {"r1": _frames("r1", ROOT, 80, 1), "r2": _frames("r2", JOINER, 80, 2)}
    outs = _feed(core, frames, 0.0, 20)
    maps = core.registrar.robots["r2"]
    assert maps.state is MergeState.MERGED, core.merge_states()
    d_m, d_deg = pose_distance(maps.T_root, TRUTH)
    assert d_m <= 0.05 and d_deg <= 1.0, (d_m, d_deg)
    assert all(o is None or o.goals.get("r2") is None for o in outs[:int(maps.accepted_at_s)])
    assert core.robots["r2"].placed and core.robots["r2"].frames_merged > 0
    assert not any(o is not None and o.done for o in outs[:int(maps.accepted_at_s)])  # never done unplaced


def test_the_joiners_body_seen_before_it_was_placed_leaves_the_merged_map() -> None:
    """The root's first frames see the joiner's body at its start (nobody can cut it out: the joiner is not
    placed). Once the joiner is placed, its body is forgotten along its path; the root's walls stay."""
    from shared.mapping import OCCUPIED, UNKNOWN

    core = _server()
    a = np.linspace(-1.0, 1.0, 30)
    jx, jy = TRUTH.x, TRUTH.y  # the joiner's start, root frame
    toward = math.atan2(-jy, -jx)  # toward the root's start
    side = [jx + 0.18 * np.cos(toward + a), jy + 0.18 * np.sin(toward + a), np.full_like(a, 0.2)]
    body = np.column_stack(side)
    eye = np.array([jx + 1.5 * math.cos(toward), jy + 1.5 * math.sin(toward), 0.3])  # 1.5 m off, facing it
    seen = [CloudFrame("r1", 1000 + k, 0.05 * k, eye, body, np.zeros((0, 3)), Pose2D()) for k in range(3)]
    core.on_state("r1", ROOT, Pose2D(), 0.0, "exploring", frame_known=True)
    core.on_state("r2", Pose2D(), Pose2D(), 0.0, "exploring", frame_known=False)
    for f in seen:
        core.on_cloud(f)
    core.cycle(0.0)
    assert (core.map.states_at(body) == OCCUPIED).mean() > 0.9
    frames = {"r1": _frames("r1", ROOT, 80, 1), "r2": _frames("r2", JOINER, 80, 2)}
    _feed(core, frames, 1.0, 20)
    assert core.registrar.robots["r2"].state is MergeState.MERGED
    assert core.body_voxels_forgotten > 0
    assert (core.map.states_at(body) == UNKNOWN).all()
    walls = np.vstack([f.transformed(Pose2D()).hits for f in frames["r1"][:20]])
    assert (core.map.states_at(walls) == OCCUPIED).mean() > 0.5  # the root's walls are still walls


def test_a_late_backlog_cuts_the_others_where_they_stood_when_it_was_taken() -> None:
    """The joiner is placed late; its first frame saw the root's body where the root stood then (1.0, 0)
    while the root now stands 2 m away: that body is cut out when the backlog is merged, a wall is not."""
    from shared.mapping import OCCUPIED

    core = _server()
    empty = np.zeros((0, 3))
    core.on_state("r1", ROOT, Pose2D(), 0.0, "exploring", frame_known=True)
    core.on_state("r2", Pose2D(), Pose2D(), 0.0, "exploring", frame_known=False)
    for k in range(31):  # the root drives from (1, 0) to (4, 0) along x, a frame every 0.1 s
        x = 1.0 + 0.1 * k
        origin = np.array([x, 0.0, 0.3])
        core.on_cloud(CloudFrame("r1", k, 0.1 * k, origin, empty, empty, Pose2D(x, 0.0, 0.0)))
    a = np.linspace(-1.0, 1.0, 20)
    body = np.column_stack([1.0 - 0.18 * np.cos(a), 0.18 * np.sin(a), np.full_like(a, 0.2)])  # its west side
    wall = np.array([[-0.5, 1.0, 0.2], [-0.5, 1.05, 0.2]])
    hits = np.vstack([body, wall])
    seen = CloudFrame("r2", 0, 0.0, np.array([0.0, 0.0, 0.3]), hits, empty, Pose2D())  # joiner frame = root
    core.on_cloud(seen)
    maps, rec = core.registrar.robots["r2"], core.robots["r2"]
    maps.T_root, maps.state = Pose2D(), MergeState.MERGED  # placed as the registrar would, at the truth
    rec.T_root_robot, rec.placed = Pose2D(), True
    core.on_state("r1", ROOT, Pose2D(4.0, 0.0, 0.0), 3.0, "exploring", frame_known=True)
    core.pending.clear()
    core.merge_frame(seen)
    assert not (core.map.states_at(body) == OCCUPIED).any()
    assert (core.map.states_at(wall) == OCCUPIED).all()


def test_wrong_transform_is_withdrawn_the_map_rebuilt_and_the_robot_registered_again() -> None:
    core = _server()
    frames = {"r1": _frames("r1", ROOT, 120, 3), "r2": _frames("r2", JOINER, 120, 4)}
    _feed(core, {"r1": frames["r1"][:40], "r2": frames["r2"][:40]}, 0.0, 10)
    assert core.registrar.robots["r2"].state is MergeState.MERGED
    # Force a wrong transform in, as a bad registration would: off by 0.6 m and 12 degrees.
    wrong = Pose2D(TRUTH.x + 0.6, TRUTH.y - 0.3, TRUTH.yaw + math.radians(12))
    maps, rec = core.registrar.robots["r2"], core.robots["r2"]
    maps.T_root, maps.state, maps.last_check_s = wrong, MergeState.MERGED, -math.inf
    rec.T_root_robot, rec.placed = wrong, True
    core.pending.extend(maps.frames)
    core.merge_pending()
    polluted = core.map.count_known()
    core.register(100.0)
    assert maps.state is MergeState.WITHDRAWN and maps.withdrawn == 1 and not rec.placed
    assert core.rebuilds == 1 and core.registrar.withdrawals_total == 1
    # The rebuilt map holds only the root's kept frames.
    assert {f.robot for f in core.pending} == {"r1"}
    assert len(core.pending) == len(core.registrar.robots["r1"].frames)
    core.merge_pending()
    assert core.map.count_known() < polluted
    # As the joiner's map grows, it is registered again, rightly this time.
    _feed(core, {"r1": frames["r1"][40:], "r2": frames["r2"][40:]}, 110.0, 25)
    assert maps.state is MergeState.MERGED
    d_m, d_deg = pose_distance(maps.T_root, TRUTH)
    assert d_m <= 0.05 and d_deg <= 1.0


def test_a_robot_withdrawn_and_placed_again_in_one_step_ends_placed(monkeypatch) -> None:
    """The registrar may withdraw a transform and place the robot again in the same step (ward-unseen,
    3 robots, seed 1, 56 s): the server must end with the new placement, the robot's frames to merge."""
    core = _server()
    frames = {"r1": _frames("r1", ROOT, 40, 3), "r2": _frames("r2", JOINER, 40, 4)}
    _feed(core, frames, 0.0, 10)
    maps, rec = core.registrar.robots["r2"], core.robots["r2"]
    assert maps.state is MergeState.MERGED and rec.placed
    again = Pose2D(TRUTH.x + 0.01, TRUTH.y, TRUTH.yaw)  # the new transform the same step found
    maps.T_root = again
    monkeypatch.setattr(core.registrar, "step", lambda now_s: RegistrarEvents(["r2"], ["r2"]))
    core.register(50.0)
    assert rec.placed and rec.T_root_robot == again
    assert core.rebuilds == 1
    assert {f.robot for f in core.pending} == {"r1", "r2"}
    assert sum(f.robot == "r2" for f in core.pending) == len(maps.frames)


def test_a_map_laid_on_the_far_side_of_a_wall_is_refused_and_withdrawn() -> None:
    """The joiner's room laid 8 m west, its east wall on the root's west wall: the walls agree, and the rest
    of its map lies outside, where nobody saw anything to conflict with. Its floor beside that wall lies
    where the root saw none: refused, and withdrawn if it was placed; the right transform is neither."""
    reg = Registrar(RegistrarSettings())
    reg.add_robot("r1", Pose2D(), root=True)
    rec = reg.add_robot("r2", None)
    start = Pose2D(1.0, 0.5, 0.7)
    for a, b in zip(_frames("r1", Pose2D(), 120, 1), _frames("r2", start, 120, 2), strict=True):
        reg.on_frame(a)
        reg.on_frame(b)
    target, tfree = reg.placed_cells()[0], reg.placed_free()
    beyond = Pose2D(start.x - 8.0, start.y, start.yaw)
    assert reg.wrong_side(rec, start, target, tfree) <= 0.1
    assert reg.wrong_side(rec, beyond, target, tfree) > reg.s.withdraw_wrong_side_share
    fit = Registration(Verdict.ACCEPTED, fit_at(reg._cells(rec), target, beyond))
    assert not reg._confirmed(rec, fit, target, tfree) and rec.last_verdict == "wrong_side"
    rec.T_root, rec.state = beyond, MergeState.MERGED
    assert not reg._still_agrees(rec, 10.0)
    rec.T_root = start
    assert reg._still_agrees(rec, 10.0)


def test_registrar_waits_for_structure() -> None:
    reg = Registrar()
    reg.add_robot("r1", Pose2D(), root=True)
    reg.add_robot("r2", None)
    for f in _frames("r2", JOINER, 1, 5)[:1]:
        reg.on_frame(CloudFrame(f.robot, 0, 0.0, f.origin, f.hits[:50], f.ends, f.pose))
    assert reg.step(10.0).accepted == [] and reg.robots["r2"].attempts == 0


def _room_frames(robot: str, start: Pose2D, points: np.ndarray, t0: float, n: int, seed: int,
                 pose_own: Pose2D = NO_MOVE) -> list[CloudFrame]:
    """Frames of a robot standing at ``pose_own`` (own frame), seeing patches of ``points`` from 2 m up."""
    rng = np.random.default_rng(seed)
    own = start.inverse()
    out = []
    for k in range(n):
        c = points[rng.integers(len(points))]
        near = points[np.hypot(points[:, 0] - c[0], points[:, 1] - c[1]) < PATCH_M]
        pick = near[rng.choice(len(near), min(len(near), 400), replace=False)]
        local = own.transform_points(np.column_stack([pick, np.zeros(len(pick))]))
        local[:, 2] = rng.uniform(0.1, 0.4, len(local))
        local[:, :2] += rng.normal(0.0, 0.01, (len(local), 2))
        room_centre = np.array([np.sign(c[0]) * 3.0, 0.0])
        v = c + 0.6 * (room_centre - c) / max(float(np.hypot(*(room_centre - c))), 1e-6)
        ox, oy = own.transform_point(float(v[0]), float(v[1]))
        out.append(CloudFrame(robot, k, t0 + 0.25 * k, np.array([ox, oy, 2.0]), local, np.zeros((0, 3)),
                              pose_own))
    return out


def test_twin_rooms_never_merge_wrong_and_merge_right_once_told_apart() -> None:
    """Rooms alike under a half turn: the joiner's map of its room fits the root's room perfectly, at the
    wrong place (the root's own spot). It is refused (two robots at one place at one time), and the joiner
    is placed right only once the rooms are told apart (it sees into the root's room, with its marker)."""
    room_a, room_b = twin_rooms_scene()
    root_start, joiner_start = Pose2D(-3.0, 0.0, 0.0), Pose2D(3.0, 0.0, math.pi)
    truth = root_start.inverse().compose(joiner_start)
    cfg = ServerConfig(area_fleet=AREA, root_robot="r1", initial_poses=InitialPoses.UNKNOWN,
                       registrar=RegistrarSettings(retry_anyway_s=3.0))
    core = ServerCore(cfg, VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0)))
    first = {"r1": _room_frames("r1", root_start, room_a, 0.0, 60, 1),
             "r2": _room_frames("r2", joiner_start, room_b, 0.0, 60, 2)}
    _feed(core, first, 0.0, 15)
    maps = core.registrar.robots["r2"]
    assert maps.state is MergeState.UNMERGED and maps.attempts > 0
    assert maps.last_verdict != "accepted", core.merge_states()
    # The joiner drives to the door (own frame: 2.4 m ahead) and sees into room A, marker and all.
    door = Pose2D(2.4, 0.0, 0.0)
    later = {"r1": _room_frames("r1", root_start, room_a, 20.0, 80, 3),
             "r2": _room_frames("r2", joiner_start, room_a, 20.0, 80, 4, pose_own=door)}
    for k in range(20):
        _feed_at(core, later, k, 20.0 + k)
        if maps.placed:
            d_m, d_deg = pose_distance(maps.T_root, truth)
            assert d_m <= 0.3 and d_deg <= 5.0, ("a wrong transform was accepted", maps.T_root)
    assert maps.state is MergeState.MERGED
    d_m, d_deg = pose_distance(maps.T_root, truth)
    assert d_m <= 0.05 and d_deg <= 1.0, (d_m, d_deg)


BODY_M = 0.18  # the robots' body radius


def _body_trail_frames(robot: str, seen: list[tuple[float, float]], k0: int, t0: float) -> list[CloudFrame]:
    """Frames of ``robot`` that see another robot's body (a ring of band-height hits) at each point of
    ``seen`` (own frame): the trail a robot leaves in the others' maps while its pose is unknown to them."""
    ring = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
    out = []
    for j, (x, y) in enumerate(seen):
        pts = np.column_stack([x + BODY_M * np.cos(ring), y + BODY_M * np.sin(ring), np.full(24, 0.3)])
        origin = np.array([x - 1.0, y, 0.35])
        out.append(CloudFrame(robot, k0 + j, t0 + 0.2 * j, origin, pts, np.zeros((0, 3)), Pose2D()))
    return out


def test_a_right_transform_is_not_withdrawn_for_the_other_robots_body_in_its_map() -> None:
    """r2 saw r1 all along r1's path (unplaced robots cut nothing out of their frames): the ongoing check
    ignores cells on the placed robots' paths, so r2's right transform stays."""
    core = _server()
    frames = {"r1": _frames("r1", ROOT, 80, 1), "r2": _frames("r2", JOINER, 80, 2)}
    _feed(core, frames, 0.0, 20)
    maps = core.registrar.robots["r2"]
    assert maps.state is MergeState.MERGED
    r1_path = core.registrar.robots["r1"].views
    in_r2 = [TRUTH.inverse().transform_point(x, y) for x, y in r1_path for _ in range(3)]
    for f in _body_trail_frames("r2", in_r2, 1000, 30.0):
        core.registrar.on_frame(f)
    assert len(core.registrar._cells(maps)) > 0
    maps.last_check_s = -math.inf
    core.register(40.0)
    assert maps.state is MergeState.MERGED and maps.withdrawn == 0


def test_a_re_check_withdraws_only_past_wider_fit_limits() -> None:
    """Hysteresis: a fit with 12 % of its overlap on free space, or a 3.5 cm inlier RMSE, or a fitness of
    0.55 is refused for acceptance but kept by the re-check of an accepted transform; 18 %, 5 cm or 0.4 is
    poor for both."""
    from shared.registration.planar import Fit, Verdict, verify_fit

    reg = Registrar()
    accept, keep = reg.s.registration, reg.withdraw_settings()

    def fit(conflicts: int = 0, rmse_m: float = 0.01, fitness: float = 0.9) -> Fit:
        return Fit(Pose2D(), 1000, int(1000 * fitness), fitness, rmse_m, 0.3, conflicts)

    for borderline, poor in ((fit(conflicts=120), fit(conflicts=180)), (fit(rmse_m=0.035), fit(rmse_m=0.05)),
                             (fit(fitness=0.55), fit(fitness=0.4))):
        assert verify_fit(borderline, accept) is Verdict.POOR_FIT
        assert verify_fit(borderline, keep) is Verdict.ACCEPTED
        assert verify_fit(poor, keep) is Verdict.POOR_FIT
    assert verify_fit(fit(), accept) is Verdict.ACCEPTED


def _sighting_frames(robot: str, other_own: tuple[float, float], n: int, t0: float) -> list[CloudFrame]:
    """Frames of a robot standing at its own origin that see another robot's body at ``other_own`` (own
    frame): the near side of its cylinder, as the depth sensor returns it."""
    cx, cy = other_own
    toward = math.atan2(-cy, -cx)  # from the body's centre toward the sensor
    arc = toward + np.radians(np.linspace(-70.0, 70.0, 30))
    ring = np.column_stack([cx + BODY_M * np.cos(arc), cy + BODY_M * np.sin(arc)])
    pts = np.concatenate([np.column_stack([ring, np.full(30, z)]) for z in (0.15, 0.25)])
    return [CloudFrame(robot, 5000 + j, t0 + 0.25 * j, np.array([0.0, 0.0, 0.35]), pts, np.zeros((0, 3)),
                       Pose2D()) for j in range(n)]


@pytest.mark.parametrize("sightings", [True, False])
def test_robots_that_see_each_other_are_placed_where_the_map_alone_cannot_tell(sightings: bool) -> None:
    """A featureless corridor: the maps alone never fix the shift along it (refused, however long they
    grow); the robots' sightings of each other (2 m apart, facing each other) do, and the walls the rest."""
    root_start, joiner_start = Pose2D(-1.0, 0.1, 0.05), Pose2D(1.0, -0.1, math.pi - 0.1)
    truth = root_start.inverse().compose(joiner_start)
    settings = RegistrarSettings(retry_anyway_s=3.0, sightings=SightingSettings() if sightings else None)
    cfg = ServerConfig(area_fleet=AREA, root_robot="r1", initial_poses=InitialPoses.UNKNOWN,
                       registrar=settings)
    core = ServerCore(cfg, VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0)))
    walls = corridor_scene()
    frames = {"r1": _frames("r1", root_start, 80, 1, walls), "r2": _frames("r2", joiner_start, 80, 2, walls)}
    for n, other in (("r1", truth), ("r2", truth.inverse())):
        sights = _sighting_frames(n, (other.x, other.y), 20, 0.0)
        frames[n] = [f for pair in zip(frames[n][:20], sights, strict=True) for f in pair] + frames[n][20:]
    _feed(core, frames, 0.0, 25)
    maps = core.registrar.robots["r2"]
    if not sightings:
        assert maps.state is MergeState.UNMERGED and maps.attempts > 0, core.registrar.status()
        return
    assert maps.state is MergeState.MERGED, core.registrar.status()
    d_m, d_deg = pose_distance(maps.T_root, truth)
    assert d_m <= 0.05 and d_deg <= 1.0, (d_m, d_deg)
    assert any(a.against == "sightings" and a.verdict == "accepted" for a in core.registrar.attempts)


def _seeing(robot: str, seq: int, stamp_s: float, pose_own: Pose2D, bodies_own: list[tuple[float, float]]):
    """Return one frame of ``robot`` standing at ``pose_own`` (own frame) that sees robot bodies at
    ``bodies_own`` (own frame): the near side of each cylinder."""
    parts = []
    for cx, cy in bodies_own:
        toward = math.atan2(pose_own.y - cy, pose_own.x - cx)
        arc = toward + np.radians(np.linspace(-70.0, 70.0, 30))
        ring = np.column_stack([cx + BODY_M * np.cos(arc), cy + BODY_M * np.sin(arc)])
        parts += [np.column_stack([ring, np.full(30, z)]) for z in (0.15, 0.25)]
    origin = np.array([pose_own.x, pose_own.y, 0.35])
    return CloudFrame(robot, seq, stamp_s, origin, np.concatenate(parts), np.zeros((0, 3)), pose_own)


def test_robots_in_a_row_are_not_taken_for_each_other() -> None:
    """Three robots 1 m apart in a corridor, the root at one end: the root sees the middle robot, the far
    one sees only the middle one. Bodies are anonymous, so "the far robot stands where the middle one does"
    fits the far robot's sightings as well as the truth; but it leaves the middle robot nowhere, and the
    truth places both. At rest the far robot is placed, right. The middle one sees a body on each side, so
    "the root is behind me" and "the root is ahead" fit alike (the corridor's maps tell neither): it waits
    until it moves under the root's eyes, and is then placed right."""
    walls = corridor_scene()
    starts = {"r1": Pose2D(-1.0, 0.0, 0.0), "r2": Pose2D(0.0, 0.0, 0.0), "r3": Pose2D(1.0, 0.0, 0.0)}
    truth = {n: starts["r1"].inverse().compose(p) for n, p in starts.items()}
    reg = Registrar(RegistrarSettings(retry_anyway_s=3.0))
    reg.add_robot("r1", Pose2D(), root=True)
    reg.add_robot("r2", None)
    reg.add_robot("r3", None)
    maps = {n: _frames(n, p, 80, i + 1, walls) for i, (n, p) in enumerate(starts.items())}
    sees = {"r1": [(1.0, 0.0)], "r2": [(-1.0, 0.0), (1.0, 0.0)], "r3": [(-1.0, 0.0)]}  # own frames, at rest

    def check_placements() -> None:
        for n in ("r2", "r3"):
            if reg.robots[n].placed:
                d_m, d_deg = pose_distance(reg.robots[n].T_root, truth[n])
                assert d_m <= 0.05 and d_deg <= 1.0, (n, "placed wrong", reg.robots[n].T_root)

    for k in range(40):  # 10 s at rest
        t = 0.25 * k
        for n in starts:
            reg.on_frame(maps[n][k])
            reg.on_frame(_seeing(n, 1000 + k, t, Pose2D(), sees[n]))
        reg.step(t)
        check_placements()
    assert not reg.robots["r2"].placed and reg.robots["r3"].placed
    for k in range(20):  # the middle robot moves 0.5 m sideways; the root sees it all the way
        t, y = 10.0 + 0.25 * k, 0.025 * k
        reg.on_frame(maps["r1"][40 + k])
        reg.on_frame(_seeing("r1", 2000 + k, t, Pose2D(), [(1.0, y)]))
        reg.on_frame(_seeing("r2", 2000 + k, t, Pose2D(0.0, y, 0.0), [(-1.0, 0.0)]))
        reg.on_frame(_seeing("r3", 2000 + k, t, Pose2D(), [(-1.0, y)]))
        reg.step(t)
        check_placements()
    assert reg.robots["r2"].placed and reg.robots["r3"].placed, reg.status()


def test_a_path_log_keeps_every_position_in_order_as_it_grows() -> None:
    log = PathLog()
    assert len(log) == 0 and log.array().shape == (0, 3)
    for k in range(200):  # past the first buffer's 64 rows, twice
        log.append(0.1 * k, float(k), -float(k))
    a = log.array()
    assert len(log) == 200 and a.shape == (200, 3)
    np.testing.assert_allclose(a[:, 0], 0.1 * np.arange(200))
    np.testing.assert_allclose(a[:, 1:], np.column_stack([np.arange(200), -np.arange(200)]))
