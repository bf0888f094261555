"""ServerCore: frames and goals across robot frames, joining, the unreachable set, leaving, manual goals,
done, and a merged map free of robot-shaped obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.body import RobotBody
from shared.coordination.coordinator import Coordinator
from shared.coordination.merged_map_planning import ROUTE_SEEN_MARGIN_M, ROUTE_SNAP_M
from shared.coordination.voronoi_coordinator import VoronoiCoordinator, VoronoiSettings
from shared.exploration.goal_set import ReportReason
from shared.exploration.viewpoints import DONE_CHECK_MIN_GAIN_VOXELS
from shared.geometry import Aabb, Pose2D
from shared.mapping import OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import VoxelMap
from shared.merging import CloudFrame, relative_transform
from shared.server.server_core import ServerConfig, ServerCore

RES = 0.05
AREA = Aabb((-2.0, -2.0, 0.0), (2.0, 2.0, 0.5))
P1 = Pose2D(-1.0, -1.0, math.radians(40))  # initial poses in the fleet frame
P2 = Pose2D(1.2, 0.8, math.radians(-135))
P3 = Pose2D(-1.3, 1.4, math.radians(90))


def _server(coordinator: Coordinator | None = None, root: str | None = "r1") -> ServerCore:
    coordinator = coordinator or VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0))
    return ServerCore(ServerConfig(area_fleet=AREA, root_robot=root), coordinator)


def _fleet(out_goal, initial: Pose2D) -> tuple[float, float]:
    """Return a goal given in a robot's own frame as fleet-frame (x, y)."""
    return initial.transform_point(out_goal[0], out_goal[1])


def _frame(robot: str, seq: int, origin, hits=(), ends=()) -> CloudFrame:
    return CloudFrame(
        robot,
        seq,
        0.0,
        np.asarray(origin, dtype=float),
        np.asarray(hits, dtype=float).reshape(-1, 3),
        np.asarray(ends, dtype=float).reshape(-1, 3),
        Pose2D(),
    )


def _ring_frame(robot: str = "r1", radius_m: float = 1.2) -> CloudFrame:
    """A frame of max-range rays all round the robot's start: known free space with a frontier around it (a
    wholly unknown map has no frontier, hence no goal)."""
    a = np.linspace(0.0, 2.0 * math.pi, 72, endpoint=False)
    ends = [[radius_m * math.cos(t), radius_m * math.sin(t), z] for t in a for z in (0.05, 0.15, 0.25, 0.35)]
    return _frame(robot, 1, [0.0, 0.0, 0.35], ends=ends)


def _centres(lo: float, hi: float) -> np.ndarray:
    i0, i1 = math.floor(lo / RES + 1e-9), math.ceil(hi / RES - 1e-9)
    return (np.arange(i0, i1) + 0.5) * RES


def _known_area_frames(robot: str, hole: tuple[float, float, float, float] | None = None) -> list[CloudFrame]:
    """Frames (in a robot frame equal to the fleet frame) that make the area known free, except a hole
    (x0, y0, y1: rows with y in [y0, y1) stop at x0; x1 unused)."""
    frames = []
    for y in _centres(-2.2, 2.2):
        for z in _centres(0.0, 0.55):
            end_x = 2.3
            if hole is not None and hole[1] <= y < hole[2]:
                end_x = hole[0]
            frames.append(_frame(robot, len(frames) + 1, [-2.3, y, z], ends=[[end_x, y, z]]))
    return frames


def _merge_all(server: ServerCore, frames: list[CloudFrame]) -> None:
    for f in frames:
        assert server.on_cloud(f)
    while server.pending:
        server.merge_pending()


class FixedCoordinator(Coordinator):
    """Gives each robot the goal 1 m ahead (+x) of its root-frame position; records what it was given."""

    name = "fixed-test"

    def __init__(self) -> None:
        self.seen: dict[str, tuple[float, float]] = {}

    def assign(self, goals, robots):
        self.seen = dict(robots)
        return {n: np.array([x + 1.0, y, 0.2]) for n, (x, y) in robots.items()}


# ---- frames ------------------------------------------------------------------------------------------


def test_frame_round_trip_robot_to_root_and_back():
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_state("r2", P2, Pose2D(), 0.0)
    T = s.robots["r2"].T_root_robot
    assert T.as_tuple() == pytest.approx(relative_transform(P1, P2).as_tuple())
    p_r2 = np.array([[0.7, -0.3, 0.25], [2.0, 1.0, 0.1]])
    f = _frame("r2", 1, [0.05, 0.0, 0.35], hits=p_r2)
    root = f.transformed(T)
    # eq. 4.1: the same physical point, seen from the fleet frame either way.
    np.testing.assert_allclose(P1.transform_points(root.hits), P2.transform_points(p_r2), atol=1e-12)
    back = root.transformed(T.inverse())  # eq. 4.2 inverted
    np.testing.assert_allclose(back.hits, p_r2, atol=1e-12)
    np.testing.assert_allclose(back.origin, f.origin, atol=1e-12)


def test_a_robot_that_reports_before_the_root_is_re_anchored():
    s = _server(root="r1")
    s.on_state("r2", P2, Pose2D(), 0.0)
    assert s.boundary() is None
    assert s.cycle(0.0) is None  # no root yet: no goals
    s.on_state("r1", P1, Pose2D(), 0.1)
    assert s.robots["r2"].T_root_robot.as_tuple() == pytest.approx(relative_transform(P1, P2).as_tuple())
    assert s.robots["r1"].T_root_robot.as_tuple() == pytest.approx((0.0, 0.0, 0.0))


def test_first_robot_becomes_root_when_none_is_configured():
    s = _server(root=None)
    s.on_state("r7", P3, Pose2D(), 0.0)
    s.on_state("r1", P1, Pose2D(), 0.0)
    assert s.root_name == "r7"
    assert s.robots["r1"].T_root_robot.as_tuple() == pytest.approx(relative_transform(P3, P1).as_tuple())


def test_cloud_from_an_unknown_robot_is_dropped():
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    assert not s.on_cloud(_frame("ghost", 1, [0, 0, 0.35], ends=[[1, 0, 0.35]]))
    assert not s.pending


def _stamped(robot: str, seq: int, stamp_s: float) -> CloudFrame:
    f = _frame(robot, seq, [0, 0, 0.35], ends=[[1, 0, 0.35]])
    return CloudFrame(f.robot, f.seq, stamp_s, f.origin, f.hits, f.ends, f.pose)


def test_a_backlog_keeps_each_robots_newest_frames_and_counts_the_shed():
    s = _server()
    lag, hz, n = s.cfg.max_backlog_s, 5.0, int(5.0 * (s.cfg.max_backlog_s + 5.0))  # 5 s more than the lag
    newest = (n - 1) / hz
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_state("r2", P2, Pose2D(), 0.0)
    for seq in range(n):  # no cycle in between: r1 lags; r2 sends only its last `lag` seconds
        t = seq / hz
        assert s.on_cloud(_stamped("r1", seq, t))
        if not t < newest - lag:
            s.on_cloud(_stamped("r2", seq, t))
    kept = [f.stamp_s for f in s.pending if f.robot == "r1"]
    within = sum(not seq / hz < newest - lag for seq in range(n))  # the stamps within the lag, as the rule
    assert min(kept) >= newest - lag and max(kept) == newest and len(kept) == within  # r1's newest `lag` s
    assert s.frames_shed == n - within
    assert len([f for f in s.pending if f.robot == "r2"]) == within  # nothing of r2's shed
    assert s.merge_pending() == 2 * within and not s.pending
    s.on_cloud(_stamped("r1", 999, newest + 0.2))  # merged frames left the backlog
    assert s.frames_shed == n - within and len(s.pending) == 1


def test_frames_re_sent_after_a_loss_are_never_shed():
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_cloud(_stamped("r1", 200, 40.0))  # live, after the restart
    for seq in range(100, 200):  # the robot's resync: 20 s of older frames, after the newer one
        s.on_cloud(_stamped("r1", seq, 20.0 + (seq - 100) / 5.0))
    s.on_cloud(_stamped("r1", 201, 40.2))
    assert s.frames_shed == 0 and len(s.pending) == 102


def test_frames_never_received_and_re_sent_behind_the_robots_state_are_never_shed():
    """After a partition: frames the server never had (seq above the last seen) come again, 30 s behind the
    robot's state messages, which kept coming: they fill the hole, so none is shed."""
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0, stamp_s=10.0)
    s.on_cloud(_stamped("r1", 50, 10.0))
    assert s.merge_pending() == 1  # merged before the cut
    s.on_state("r1", P1, Pose2D(), 0.0, stamp_s=45.0)
    for seq in range(51, 226):  # the resync: 35 s of frames after the cut (more than the lag), in order
        s.on_cloud(_stamped("r1", seq, 10.0 + (seq - 50) / 5.0))
    assert s.frames_shed == 0 and len(s.pending) == 175


def test_frames_flagged_resent_are_never_shed_even_before_the_robots_state_catches_up():
    """The resync's frames come before any new state (no stamp says they are behind) and above the last
    seq: only the wire flag tells them from live frames. Unflagged, the same frames are shed."""
    for flagged in (True, False):
        s = _server()
        s.on_state("r1", P1, Pose2D(), 0.0, stamp_s=10.0)
        s.on_cloud(_stamped("r1", 50, 10.0))
        s.merge_pending()
        for seq in range(51, 226):  # 35 s of frames, in order, more than the lag
            s.on_cloud(_stamped("r1", seq, 10.0 + (seq - 50) / 5.0), resent=flagged)
        assert (s.frames_shed == 0) is flagged and (len(s.pending) == 175) is flagged


# ---- goals -----------------------------------------------------------------------------------------


def test_goals_come_back_in_each_robots_own_frame():
    coord = FixedCoordinator()
    s = _server(coord)
    s.on_state("r1", P1, Pose2D(0.5, 0.0, 0.0), 0.0)
    s.on_state("r2", P2, Pose2D(0.3, -0.2, 1.0), 0.0)
    out = s.cycle(1.0)
    assert set(out.goals) == {"r1", "r2"}
    # The coordinator works in the root frame.
    r2_root = relative_transform(P1, P2).transform_point(0.3, -0.2)
    assert coord.seen["r2"] == pytest.approx(r2_root)
    assert coord.seen["r1"] == pytest.approx((0.5, 0.0))
    # Robot k receives the root-frame goal expressed in its own frame.
    for name, initial in (("r1", P1), ("r2", P2)):
        x, y = coord.seen[name]
        expected_fleet = P1.transform_point(x + 1.0, y)
        assert _fleet(out.goals[name], initial) == pytest.approx(expected_fleet)
        assert out.goals[name][2] == pytest.approx(0.2)


def test_voronoi_goals_in_own_frames_lie_in_the_area():
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_state("r2", P2, Pose2D(), 0.0)
    s.on_cloud(_ring_frame())
    out = s.cycle(1.0)
    assert out.candidates > 0
    for name, initial in (("r1", P1), ("r2", P2)):
        assert out.goals[name] is not None
        gx, gy = _fleet(out.goals[name], initial)
        assert AREA.contains(gx, gy, margin_m=1e-6)
    assert out.goals["r1"] != pytest.approx(out.goals["r2"])


def test_a_robot_joining_mid_run_gets_goals():
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_cloud(_ring_frame())
    for k in range(3):
        out = s.cycle(k * 0.5)
        assert set(out.goals) == {"r1"}
    s.on_state("r3", P3, Pose2D(), 2.0)
    out = s.cycle(2.0)
    assert set(out.goals) == {"r1", "r3"}
    assert out.goals["r3"] is not None
    gx, gy = _fleet(out.goals["r3"], P3)
    assert AREA.contains(gx, gy, margin_m=1e-6)
    # Its frames are accepted and merged in the root frame.
    assert s.on_cloud(_frame("r3", 1, [0.05, 0.0, 0.35], ends=[[1.0, 0.0, 0.35]]))
    s.cycle(2.5)
    x, y = relative_transform(P1, P3).transform_point(0.5, 0.0)
    assert s.map.states_at(np.array([[x, y, 0.35]]))[0] != UNKNOWN


def test_unreachable_goals_are_never_handed_out_again_to_anyone():
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_state("r2", P2, Pose2D(), 0.0)
    s.on_cloud(_ring_frame())
    g_own = np.asarray(s.cycle(0.0).goals["r2"])
    g_fleet = _fleet(g_own, P2)
    assert s.on_unreachable("r2", g_own)
    assert not s.on_unreachable("ghost", g_own)
    tol = s.cfg.unreachable_tolerance_m
    # Put every robot right on top of the reported goal, in turn: nobody is given it again.
    for k, name in enumerate(("r1", "r2", "r1")):
        initial = P1 if name == "r1" else P2
        own = initial.inverse().transform_point(*g_fleet)
        s.on_state(name, initial, Pose2D(own[0], own[1], 0.0), 1.0 + k)
        out = s.cycle(1.0 + k)
        for other, other_initial in (("r1", P1), ("r2", P2)):
            g = out.goals[other]
            assert g is not None
            assert math.dist(_fleet(g, other_initial), g_fleet) > tol
    g_root = P1.inverse().transform_point(*g_fleet)
    cands = s.candidate_goals(s.boundary(), 5.0)
    assert len(cands) > 0
    assert np.hypot(cands[:, 0] - g_root[0], cands[:, 1] - g_root[1]).min() > tol



def test_a_reached_goal_is_offered_no_more_but_counts_as_no_drop():
    """A robot's report of a goal it reached and looked from takes the goal out like an unreachable one,
    but goals_dropped counts only the goals given up, each under its reason."""
    s = _server()
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_state("r2", P2, Pose2D(), 0.0)
    s.on_cloud(_ring_frame())
    out = s.cycle(0.0)
    g1, g2 = np.asarray(out.goals["r1"]), np.asarray(out.goals["r2"])
    assert s.on_unreachable("r1", g1, ReportReason.REACHED)
    assert s.on_unreachable("r2", g2, ReportReason.OTHER)
    assert len(s.unreachable) == 2
    assert s.unreachable.dropped_counts() == {"unreachable": 0, "observed_unexplorable": 0, "other": 1}
    for g, initial in ((g1, P1), (g2, P2)):
        root = P1.inverse().transform_point(*_fleet(g, initial))
        cands = s.candidate_goals(s.boundary(), 5.0)
        assert np.hypot(cands[:, 0] - root[0], cands[:, 1] - root[1]).min() > s.cfg.unreachable_tolerance_m



class _SeesItsFirstGoalUnexplorable(VoronoiCoordinator):
    """Voronoi's assignment, reporting the first goal it is given as seen from up close and unexplorable."""

    def plan(self, goals, robots, context):
        out = super().plan(goals, robots, context)
        out.observed = [np.asarray(goals[0], dtype=float)]
        return out


def test_goals_a_coordinator_saw_stay_unexplorable_count_as_observed_unexplorable():
    s = _server(_SeesItsFirstGoalUnexplorable(VoronoiSettings(min_goal_distance_m=0.0)))
    s.on_state("r1", P1, Pose2D(), 0.0)
    s.on_state("r2", P2, Pose2D(), 0.0)
    s.on_cloud(_ring_frame())
    s.cycle(0.0)
    assert s.unreachable.dropped_counts() == {"unreachable": 0, "observed_unexplorable": 1, "other": 0}


STARTS = {"r1": Pose2D(-1.5, -1.5, 0.0), "r2": Pose2D(1.5, 1.5, 0.0), "r3": Pose2D(-1.5, 1.5, 0.0)}
HOLE = (1.0, 1.0, 1.5, 0.0)  # fleet frame: x >= 1, 1 <= y < 1.5 stays unknown, next to r2's start


def _patch_server(coordinator: Coordinator) -> ServerCore:
    """Three robots; everything known but a patch near r2 (frames sent by r1, in its own frame)."""
    s = ServerCore(ServerConfig(area_fleet=AREA, root_robot="r1"), coordinator)
    for name, start in STARTS.items():
        s.on_state(name, start, Pose2D(), 0.0)
    to_own = STARTS["r1"].inverse()
    _merge_all(s, [f.transformed(to_own) for f in _known_area_frames("r1", HOLE)])
    return s


def _in_patch(g: tuple[float, float]) -> bool:
    return g[0] >= 1.0 - 0.25 and 1.0 - 0.25 <= g[1] <= 1.5 + 0.25


def test_remove_robot_hands_its_region_to_the_others():
    s = _patch_server(VoronoiCoordinator(VoronoiSettings(0.0, fill_empty_cells=False)))
    out = s.cycle(1.0)
    assert out.candidates > 0
    assert out.goals["r1"] is None and out.goals["r3"] is None
    assert _in_patch(_fleet(out.goals["r2"], STARTS["r2"]))
    known_before = s.map.count_known()
    s.remove_robot("r2")
    out = s.cycle(2.0)
    assert set(out.goals) == {"r1", "r3"}
    assert not out.done
    # r3 is nearer to the patch than r1: it is in r3's Voronoi cell now.
    assert out.goals["r1"] is None
    assert out.goals["r3"] is not None
    assert _in_patch(_fleet(out.goals["r3"], STARTS["r3"]))
    assert s.map.count_known() == known_before  # what it mapped stays
    assert not s.on_cloud(_frame("r2", 99, [0, 0, 0.35], ends=[[1, 0, 0.35]]))


def test_manual_goal_outranks_the_coordinator():
    s = _patch_server(VoronoiCoordinator(VoronoiSettings(0.0)))
    goal_root = np.array([0.5, 2.0, 0.0])  # root frame (r1's)
    assert s.on_manual_goal("r2", goal_root)
    assert not s.on_manual_goal("ghost", goal_root)
    out = s.cycle(1.0)
    assert out.manual == ["r2"]
    expected = STARTS["r1"].transform_point(0.5, 2.0)
    assert _fleet(out.goals["r2"], STARTS["r2"]) == pytest.approx(expected)
    # The patch goals go to the others instead.
    assert out.goals["r3"] is not None and _in_patch(_fleet(out.goals["r3"], STARTS["r3"]))
    # Reaching it (reported back in r2's frame) clears it; it does not enter the unreachable set.
    assert s.on_unreachable("r2", np.asarray(out.goals["r2"]))
    assert len(s.unreachable) == 0
    assert s.cycle(2.0).manual == []


def test_done_when_no_candidate_is_left():
    s = _server()
    s.on_state("r1", Pose2D(), Pose2D(), 0.0)
    s.on_state("r2", Pose2D(1.0, 0.0, 0.0), Pose2D(), 0.0)
    assert not s.cycle(0.0).done  # all unknown
    _merge_all(s, _known_area_frames("r1"))
    outs = [s.cycle(1.0 + k) for k in range(2)]
    assert outs[-1].candidates == 0
    assert outs[-1].done
    assert outs[-1].goals == {"r1": None, "r2": None}
    # A manual goal keeps the fleet busy.
    s.on_manual_goal("r2", np.array([0.0, 0.0, 0.0]))
    assert not s.cycle(5.0).done


def test_cycle_timings_are_kept():
    ticks = iter(range(100))
    s = ServerCore(ServerConfig(area_fleet=AREA, root_robot="r1"), VoronoiCoordinator(),
                   stopwatch=lambda: 0.001 * next(ticks))  # each reading 1 ms after the last
    s.on_state("r1", P1, Pose2D(), 0.0)
    for k in range(3):
        s.cycle(float(k))
    stats = s.timing_stats()
    assert stats["cycles"] == 3
    assert stats["median_ms"] == pytest.approx(3.0) and stats["p95_ms"] == pytest.approx(3.0)
    assert stats["last"]["merge_ms"] == pytest.approx(1.0)
    assert set(stats["last"]) == {"merge_ms", "evaluate_ms", "assign_ms", "frames", "goals"}


# ---- the merged map and other robots ---------------------------------------------------------------

B_INITIAL = Pose2D(3.0, 1.0, math.pi / 2)
B_POSE_OWN = Pose2D(-1.0, 1.5, 0.0)  # puts B at (1.5, 0.0) in the fleet (= root) frame
B_XY = (1.5, 0.0)


def _frames_seeing_b_and_a_wall(n: int = 3) -> list[CloudFrame]:
    """Robot A (the root, at the origin) sees robot B's body (its near face at x = 1.32) and a static
    wall at y = 1.0, in the same frames."""
    origin = [0.05, 0.0, 0.35]
    body = [[B_XY[0] - 0.18 + 0.005, y, z] for y in _centres(-0.12, 0.12) for z in _centres(0.05, 0.45)]
    wall = [[x, 1.0 + 0.025, z] for x in _centres(0.8, 2.2) for z in _centres(0.05, 0.45)]
    return [_frame("a", k + 1, origin, hits=body + wall) for k in range(n)]


def _merged(with_b: bool) -> ServerCore:
    s = ServerCore(ServerConfig(area_fleet=AREA, root_robot="a"), VoronoiCoordinator())
    s.on_state("a", Pose2D(), Pose2D(), 0.0)
    if with_b:
        s.on_state("b", B_INITIAL, B_POSE_OWN, 0.0)
        assert (s.robots["b"].pose_root.x, s.robots["b"].pose_root.y) == pytest.approx(B_XY)
    _merge_all(s, _frames_seeing_b_and_a_wall())
    return s


def _body_voxels() -> np.ndarray:
    return np.array(
        [
            [x, y, z]
            for x in _centres(B_XY[0] - 0.25, B_XY[0] + 0.25)
            for y in _centres(-0.25, 0.25)
            for z in _centres(0.0, 0.5)
            if math.hypot(x - B_XY[0], y - B_XY[1]) <= 0.25
        ]
    )


def _wall_voxels() -> np.ndarray:
    return np.array([[x, 1.025, z] for x in _centres(0.8, 2.2) for z in _centres(0.05, 0.45)])


def test_merged_map_has_no_robot_shaped_obstacle_where_a_robot_stood():
    s = _merged(with_b=True)
    assert not np.any(s.map.states_at(_body_voxels()) == OCCUPIED)
    assert np.all(s.map.states_at(_wall_voxels()) == OCCUPIED)
    # The rays towards B still cleared the space in front of it.
    front = np.array([[1.0, 0.0, 0.35], [0.8, 0.05, 0.3]])
    assert np.all(s.map.states_at(front) != UNKNOWN)


def test_without_b_reported_the_same_returns_would_be_an_obstacle():
    s = _merged(with_b=False)
    assert np.count_nonzero(s.map.states_at(_body_voxels()) == OCCUPIED) > 20
    assert np.all(s.map.states_at(_wall_voxels()) == OCCUPIED)


# ---- the fleet's done check ---------------------------------------------------------------------------


def _server_with_a_half_seen_room(done_check) -> ServerCore:
    """A server whose root robot (at the origin of a 5 x 5 m room) looked east only, and whose Algorithm 1
    goals were all given up: only the done check can still see the unseen west half."""
    from tests.shared.exploration.scan_world import scan

    s = ServerCore(ServerConfig(area_fleet=Aabb((-2.5, -2.5, 0.0), (2.5, 2.5, 0.5)), root_robot="r1",
                                done_check_min_gain_voxels=done_check),
                   VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0)))
    s.on_state("r1", Pose2D(), Pose2D(0.0, 0.0, 0.0), 0.0)
    for yaw in (-0.5, 0.0, 0.5):
        scan(s.map, 0.0, 0.0, yaw)
    s.robots["r1"].frames_merged = s.cfg.min_frames_before_done
    for g in s.clusters.goals(s.map, s.boundary(), s.unreachable):
        s.unreachable.add(g)
    return s


def test_the_fleet_is_not_done_while_a_reachable_viewpoint_would_see_the_unseen():
    s = _server_with_a_half_seen_room(DONE_CHECK_MIN_GAIN_VOXELS)
    with_check = s.cycle(1.0)
    assert not with_check.done and with_check.goals["r1"] is not None
    vps = s.merged_planning.viewpoints  # the goal is a viewpoint that sees enough of the unseen
    k = int(np.argmin(np.hypot(*(vps.xyz[:, :2] - np.asarray(with_check.goals["r1"][:2])).T)))
    assert np.allclose(vps.xyz[k, :2], with_check.goals["r1"][:2])
    assert vps.gain[k] >= DONE_CHECK_MIN_GAIN_VOXELS
    without = _server_with_a_half_seen_room(None).cycle(1.0)
    assert without.done and without.goals["r1"] is None  # the thesis's rule: no cluster, done


# ---- one ray per end voxel ---------------------------------------------------------------------------------


def _dense_wall_frame() -> CloudFrame:
    """A wall 1 m ahead of r1's sensor, hit by many rays per voxel (as a depth frame near a wall is)."""
    ys, zs = np.linspace(-0.5, 0.5, 81), np.linspace(0.05, 0.45, 33)
    hits = [[1.01, y, z] for y in ys for z in zs]
    return _frame("r1", 1, [0.0, 0.0, 0.35], hits=hits)


@pytest.mark.parametrize("dedupe", [False, True])
def test_the_merge_walks_one_ray_per_end_voxel_only_when_configured(dedupe):
    config = ServerConfig(area_fleet=AREA, root_robot="r1", dedupe_end_voxels=dedupe)
    server = ServerCore(config, VoronoiCoordinator(VoronoiSettings()))
    server.on_state("r1", P1, Pose2D(), 0.0, "server")
    frame = _dense_wall_frame()
    _merge_all(server, [frame])
    f = frame.transformed(server.robots["r1"].T_root_robot)
    full = VoxelMap(RES)
    full.insert_scan(f.origin, f.hits, f.ends)
    lo, hi = full.extent()
    box = (tuple((np.array(lo) + 0.5) * RES), tuple((np.array(hi) - 0.5) * RES))
    merged, _ = server.map.states_box(*box)
    want, _ = full.states_box(*box)
    assert np.array_equal(merged[want == OCCUPIED], want[want == OCCUPIED])  # every hit voxel, either way
    lost = np.count_nonzero((want != UNKNOWN) & (merged == UNKNOWN))
    # One dense frame loses a tenth of its free voxels near the wall; overlapping frames win them back
    # (0.6 % over a wandering fleet's 40 s: docs/cost-at-scale.md).
    assert (lost > 0) == dedupe and lost < 0.2 * np.count_nonzero(want != UNKNOWN)


def test_viewpoint_goals_go_out_with_their_way_on_the_merged_map_in_each_robot_s_frame():
    from shared.coordination.routing_coordinator import RoutingCoordinator

    s = _patch_server(RoutingCoordinator())
    out = s.cycle(1.0)
    with_goal = [n for n, g in out.goals.items() if g is not None]
    assert with_goal and set(out.routes) == set(with_goal)
    for n in with_goal:
        way = out.routes[n]
        start, goal = STARTS[n], out.goals[n]
        assert way.shape[1] == 2 and len(way) >= 2
        assert way[0] == pytest.approx((0.0, 0.0), abs=1e-6)  # from where the robot stands (own frame)
        assert math.dist(way[-1], goal[:2]) <= ROUTE_SNAP_M + RES  # toward its goal, over known floor
        # In the fleet frame, off the robot's start, the way keeps its distance from the unknown patch.
        fleet = np.array([start.transform_point(*p) for p in _sampled(way)])
        reach_m = RobotBody().radius_m + ROUTE_SEEN_MARGIN_M
        off_start = np.hypot(*(fleet - (start.x, start.y)).T) > reach_m + RES
        assert not any(_within_of_patch(p, reach_m - RES) for p in fleet[off_start])
    assert out.narrow_routes == []  # planned at the full margin
    planned = s.goal_routes.planned
    s.cycle(2.0)  # the same goals: their ways are kept, not planned again
    assert s.goal_routes.planned == planned


def _sampled(way: np.ndarray, step_m: float = 0.02) -> list[tuple[float, float]]:
    """Points every ``step_m`` along the polyline ``way``."""
    pts = []
    for a, b in zip(way[:-1], way[1:], strict=True):
        n = max(1, int(math.dist(a, b) / step_m))
        pts += [tuple(a + (b - a) * k / n) for k in range(n + 1)]
    return pts


def _within_of_patch(p, d_m: float) -> bool:
    """Return True when ``p`` (fleet frame) is within ``d_m`` of the unknown HOLE (x >= 1, 1 <= y < 1.5)."""
    dx = max(HOLE[0] - p[0], 0.0)
    dy = max(HOLE[1] - p[1], p[1] - HOLE[2], 0.0)
    return math.hypot(dx, dy) < d_m


def test_cluster_goals_and_a_server_told_not_to_go_without_a_way():
    from shared.coordination.routing_coordinator import RoutingCoordinator

    assert _patch_server(VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0))).cycle(1.0).routes == {}
    s = ServerCore(ServerConfig(area_fleet=AREA, root_robot="r1", goal_routes=False), RoutingCoordinator())
    for name, start in STARTS.items():
        s.on_state(name, start, Pose2D(), 0.0)
    _merge_all(s, [f.transformed(STARTS["r1"].inverse()) for f in _known_area_frames("r1", HOLE)])
    out = s.cycle(1.0)
    assert any(g is not None for g in out.goals.values()) and out.routes == {}
