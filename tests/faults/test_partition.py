"""Partition (reliability fault 4), on the in-memory bus with the real services stepped by the sim clock
(services.dashboard.harness.LocalFleet). Robot r2 is cut off from the server, the other robot and the
dashboard for 30 sim s; its link to the sim (its body) stays, and so does the evaluator's (an observer).
Meanwhile r2 explores alone (mode "local") and the server drops it. After the heal r2 rejoins, re-sends the
frames it published while cut off (services/robot/service.py), and the server's merged map has no hole
where it went: every voxel those frames observe is known in the merged map."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from services.dashboard.harness import LocalFleet
from shared.bus.keys import Keys
from shared.geometry import Pose2D
from shared.mapping import UNKNOWN
from shared.mapping.voxel_map import VoxelMap
from shared.merging import CloudFrame
from shared.messages import CloudMsg

CUT_OFF = "r2"
PEERS = {"server", "r1", "dashboard"}
PARTITION_S = 30.0


def _cut(src: str, dst: str, key: str) -> bool:
    """The link filter: nothing between r2 and the server, r1 or the dashboard."""
    ends = {src, dst}
    return not (CUT_OFF in ends and ends & PEERS)


@pytest.fixture
def fleet() -> Iterator[LocalFleet]:
    f = LocalFleet(robots=2, world="thesis-multi")
    yield f
    f.close()


def _known_centres(m: VoxelMap) -> np.ndarray:
    """Return the centres (m) of the voxels a map knows."""
    idx = np.argwhere(~np.isnan(m._logodds)) + m._lo
    return (idx + 0.5) * m.resolution_m


def _covered(server_map: VoxelMap, centres: np.ndarray) -> float:
    """Return the share of ``centres`` the server's map knows."""
    return float(np.mean(server_map.states_at(centres) != UNKNOWN)) if len(centres) else 1.0


def test_a_robot_cut_off_for_30_s_explores_alone_and_resyncs_its_frames(fleet: LocalFleet, figures) -> None:
    ep, keys = fleet.ep, Keys(fleet.fleet)
    r2 = ep.robots[1]
    server = ep.server
    sent: list[CloudMsg] = []
    observer = ep.sim.shell.bus.network.endpoint("observer")  # on both sides of the cut
    observer.subscribe(keys.robot_cloud(CUT_OFF), lambda s: sent.append(CloudMsg.decode(s.payload)))
    fleet.step_for(15.0)
    assert r2.state_msg(fleet.sim_s).mode == "server"
    explored_before = ep.evaluator.refresh()
    T_root_r2 = server.core.robots[CUT_OFF].T_root_robot

    ep.sim.shell.bus.network.set_link_filter(_cut)
    t_cut, frames_cut, seen_at_cut = fleet.sim_s, r2.system.frames_integrated, len(sent)
    modes = []
    while fleet.sim_s < t_cut + PARTITION_S:
        fleet.step_for(1.0)
        modes.append(r2.state_msg(fleet.sim_s).mode)
    assert CUT_OFF not in server.core.robots and CUT_OFF not in server.last_goals.goals
    assert modes[-1] == "local" and modes.count("local") >= PARTITION_S - 8, modes
    assert r2.system.frames_integrated - frames_cut >= 5 * PARTITION_S * 0.9  # 5 Hz depth, still exploring
    during = [m for m in sent[seen_at_cut:] if m.seq > 0]
    reference = VoxelMap(resolution_m=server.core.map.resolution_m)
    for m in during:  # what r2 saw while cut off, in the root frame, as the server would merge it
        f = CloudFrame(m.robot, m.seq, m.stamp_s, np.asarray(m.origin), m.hits, m.ends, Pose2D(*m.pose))
        w = f.transformed(T_root_r2)
        reference.insert_scan(w.origin, w.hits, w.ends)
    centres = _known_centres(reference)
    covered_cut = _covered(server.core.map, centres)

    ep.sim.shell.bus.network.heal()
    t_heal = fleet.sim_s
    while fleet.sim_s < t_heal + 20.0 and _covered(server.core.map, centres) < 0.999:
        fleet.step_for(0.5)
    t_resynced = fleet.sim_s
    covered_healed = _covered(server.core.map, centres)
    fleet.step_for(3.0)
    assert CUT_OFF in server.core.robots and server.last_goals.goals.get(CUT_OFF) is not None
    assert r2.state_msg(fleet.sim_s).mode in ("server", "done")
    assert r2.resynced_frames >= len(during)
    assert covered_healed >= 0.999, f"the merged map misses {100 * (1 - covered_healed):.2f} % of r2's voxels"
    assert ep.evaluator.refresh() >= explored_before
    assert not ep.sim.shell.bus.network.callback_errors
    figures(frames_while_cut=len(during), resynced_frames=r2.resynced_frames,
            voxels_seen_while_cut=len(centres),
            merged_share_before_heal=round(covered_cut, 4), merged_share_after_heal=round(covered_healed, 6),
            resync_sim_s=round(t_resynced - t_heal, 2))
