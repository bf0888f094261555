"""The lower bound is below the oracle, and the oracle below every strategy, on a small hand-made world:
episodes run in-process, the bound computed from the same truth."""

from __future__ import annotations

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


@pytest.fixture(scope="module")
def runs_and_bound(tmp_path_factory: pytest.TempPathFactory):
    """One seeded episode of the oracle and of each strategy on the room, and the room's lower bound."""
    tmp = tmp_path_factory.mktemp("bound-and-oracle")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("OCTOFLEET_CACHE", str(tmp / "cache"))
        world = _room_with_a_box()
        runs = {}
        for strategy in ("oracle", *STRATEGIES):
            out = tmp / strategy
            summary = run_episode(EpisodeConfig(world, 1, strategy, seed=1, max_sim_s=MAX_SIM_S), out)
            summary["t95"] = time_to_reach(out / "timeline.csv", 95.0)
            runs[strategy] = summary
        sim = EpisodeConfig(world, 1, "oens", 0).sim
        truth = TruthSettings.of_body(sim.body, sensor=sim.sensor)
        yield runs, cached_lower_bound(world, BoundInputs(1, truth))


@pytest.mark.slow
def test_the_bound_is_below_the_oracle_and_every_strategy(runs_and_bound):
    runs, bound = runs_and_bound
    assert runs["oracle"]["done_reason"] == "no_goals"
    for strategy, s in runs.items():
        assert bound.lower_bound_s(s["explored_percent"] / 100.0) <= s["time_to_explore_s"], strategy
        assert s["t95"] is not None and bound.lower_bound_s(0.95) <= s["t95"], strategy


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="known defect of the oracle (issue 14, open): 52.2 s here against oens 34.0 s; its legs start on "
    "floor the robot's own map has not seen, and the robot's look-ahead stops and peeks there. Strict: the "
    "test fails as soon as the oracle is no slower, so the mark must then go.",
)
def test_the_oracle_is_no_slower_than_any_strategy(runs_and_bound):
    """Issue 14: the oracle must be the fastest (the greedy set-cover oracle before it took 32.8 s here,
    explore-lite 28.0 s)."""
    runs, _bound = runs_and_bound
    oracle = runs["oracle"]
    for strategy in STRATEGIES:
        s = runs[strategy]
        assert oracle["time_to_explore_s"] <= s["time_to_explore_s"], (strategy, oracle["time_to_explore_s"])
        assert oracle["t95"] <= s["t95"], (strategy, oracle["t95"], s["t95"])
