"""The soak's one collision (session 17): on cluttered-hall, with 2 robots and seed 3, r2 brushed the corner
of the 0.4 m box that stands at 15° to its map's grid, at 430.85 s. Rays that grazed the box's two faces had
cleared the voxels at its corner, whose inside no ray ever reached, so the look-ahead saw known-free floor
there. The look-ahead now counts a free column beside a part-seen one (the box's inside, under its free
top) as unknown (shared/robot/safety.py, ``beside_part_seen``); this is the same episode, played to its
end."""

from __future__ import annotations

import pytest

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

FLOOR_PERCENT = 97.0  # issue 13: no fleet is done below this
MAX_SIM_S = 900.0  # the soak's limit for this case was 1,200 s; the run with the collision ended at 529 s


@pytest.mark.slow
def test_the_soak_case_that_brushed_a_rotated_box_corner_ends_without_a_collision():
    summary = run_episode(EpisodeConfig(load_world("cluttered-hall"), 2, "oens", seed=3, max_sim_s=MAX_SIM_S))
    assert summary["collisions_world_total"] == 0
    assert summary["collisions_total"] == 0
    assert summary["done_reason"] == "no_goals", summary["done_reason"]
    assert summary["explored_percent"] >= FLOOR_PERCENT, summary["explored_percent"]
