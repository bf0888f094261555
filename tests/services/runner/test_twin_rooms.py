"""A world made to fool registration (issue 15): two rooms alike under a 4 m shift, each robot starting at
the same place in its own. With unknown initial poses the server must never accept a wrong transform, and
the fleet must still finish."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

WORLD = Path(__file__).parents[2] / "worlds" / "twin-rooms.yaml"
FLOOR_PERCENT = 97.0  # issue 15: the fleet finishes with at least this explored
MAX_SIM_S = 600.0


@pytest.mark.slow
def test_twin_rooms_with_unknown_poses_never_merge_wrong_and_the_fleet_finishes():
    cfg = EpisodeConfig(load_world(str(WORLD)), 2, "oens", seed=1, max_sim_s=MAX_SIM_S,
                        initial_poses="unknown")
    summary = run_episode(cfg)
    joiner = summary["merge"]["r2"]
    assert joiner["wrong_accepted"] == 0, joiner  # no transform off by > 0.3 m or 5 deg was ever accepted
    assert joiner["state"] == "merged", joiner
    assert summary["done_reason"] == "no_goals", summary["done_reason"]
    assert summary["explored_percent"] >= FLOOR_PERCENT, summary["explored_percent"]
    assert summary["collisions_total"] == 0
