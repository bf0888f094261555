"""A world made to hold a narrow passage: the only way into the east room is a gap that the planner's full
margin closes and its narrow margin opens. The robot must go through it and map the room, not drop the
room's goals as unreachable and be done early: without the narrow margin this run was done at 71.6 %, as a
fleet on clinic-unseen was at 91 % (2 robots, seed 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

WORLD = Path(__file__).parents[2] / "worlds" / "narrow-gap.yaml"
FLOOR_PERCENT = 97.0  # issue 13: no fleet is done below this
MAX_SIM_S = 600.0


@pytest.mark.slow
def test_a_robot_goes_through_a_gap_only_the_narrow_margin_opens_and_maps_the_room_beyond():
    summary = run_episode(EpisodeConfig(load_world(str(WORLD)), 1, "oens", seed=1, max_sim_s=MAX_SIM_S))
    assert summary["done_reason"] == "no_goals", summary["done_reason"]
    assert summary["explored_percent"] >= FLOOR_PERCENT, summary["explored_percent"]
    assert summary["collisions_total"] == 0
