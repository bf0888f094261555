"""No early "done" (issue 13): on the regression world made to reproduce the unentered-room failure, oens
keeps the frontier behind the doorway and explores on; before the fix it reported no_goals at 96.9 %."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

WORLD = Path(__file__).parents[2] / "worlds" / "unentered-room.yaml"
FLOOR_PERCENT = 97.0  # issue 13: no oens, burgard or tour run ends with no_goals below this


@pytest.mark.slow
def test_oens_alone_does_not_report_done_before_the_room_behind_the_doorway_is_explored():
    summary = run_episode(EpisodeConfig(load_world(str(WORLD)), 1, "oens", seed=1, max_sim_s=300.0))
    assert summary["done_reason"] == "no_goals", summary["done_reason"]
    assert summary["explored_percent"] >= FLOOR_PERCENT, summary["explored_percent"]
    assert summary["collisions_total"] == 0
    dropped = summary["goals_dropped"]
    assert set(dropped) == {"unreachable", "observed_unexplorable", "other"}
    assert summary["per_robot"][0]["goals_dropped"] == dropped  # one robot, no server: its own counts
