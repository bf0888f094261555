"""The lower bound is below the oracle, and the oracle below every strategy, on a small hand-made world:
episodes run in-process, the bound computed from the same truth."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.bench.plots import time_to_reach
from services.runner.episode import EpisodeConfig, run_episode
from shared.geometry import Aabb
from shared.world import Arena, Box, World
from sim.lower_bound import BoundInputs, cached_lower_bound
from sim.truth import TruthSettings

STRATEGIES = ("oens", "explore-lite")
MAX_SIM_S = 300.0


def _room_with_a_box() -> World:
    """A 4 x 4 m room with one box off centre, one start in a corner."""
    return World(
        name="room-with-a-box",
        description="",
        arena=Arena((0.0, 0.0), (4.0, 4.0)),
        evaluation=Aabb((0.0, 0.0, 0.0), (4.0, 4.0, 0.5)),
        obstacles=(Box((2.4, 2.2, 0.3), (0.8, 0.6, 0.6), 20.0),),
        starts=((0.6, 0.6, 45.0),),
    )


@pytest.mark.slow
def test_bound_is_below_the_oracle_and_the_oracle_below_every_strategy(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path / "cache"))
    world = _room_with_a_box()
    runs = {}
    for strategy in ("oracle", *STRATEGIES):
        cfg = EpisodeConfig(world, 1, strategy, seed=1, max_sim_s=MAX_SIM_S)
        out = tmp_path / strategy
        summary = run_episode(cfg, out)
        summary["t95"] = time_to_reach(out / "timeline.csv", 95.0)
        runs[strategy] = summary
    sim = EpisodeConfig(world, 1, "oens", 0).sim
    bound = cached_lower_bound(world, BoundInputs(1, TruthSettings.of_body(sim.body, sensor=sim.sensor)))
    oracle = runs["oracle"]
    assert oracle["done_reason"] == "no_goals"
    done_bound = bound.lower_bound_s(oracle["explored_percent"] / 100.0)
    assert done_bound <= oracle["time_to_explore_s"]
    assert bound.lower_bound_s(0.95) <= oracle["t95"]
    for strategy in STRATEGIES:
        s = runs[strategy]
        assert bound.lower_bound_s(s["explored_percent"] / 100.0) <= s["time_to_explore_s"], strategy
        assert oracle["time_to_explore_s"] <= s["time_to_explore_s"], (strategy, oracle, s)
        if s["t95"] is not None:
            assert oracle["t95"] <= s["t95"], (strategy, oracle["t95"], s["t95"])
