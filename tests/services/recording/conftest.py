"""Recordings of two short runs, made once per session: thesis-single with 1 robot and thesis-multi with 2
(the server, so the map channels too), each with the summary of the same run without recording."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

MAX_SIM_S = 12.0  # sim seconds: two map samples (every 5 s) on the server run


@dataclass(frozen=True)
class RecordedRun:
    path: Path
    plain: dict  # the summary of the run without --record
    recorded: dict  # the summary of the same run with --record


def without_wall(summary: dict) -> dict:
    """Return the summary without ``wall_s`` (the only field allowed to differ)."""
    return {k: v for k, v in summary.items() if k != "wall_s"}


@pytest.fixture(scope="session")
def recorded_runs(tmp_path_factory) -> dict[str, RecordedRun]:
    out = {}
    for name, world, robots in (("single", "thesis-single", 1), ("multi", "thesis-multi", 2)):
        cfg = EpisodeConfig(world=load_world(world), robots=robots, strategy="oens", seed=2,
                            max_sim_s=MAX_SIM_S)
        path = tmp_path_factory.mktemp(name) / "run.mcap"
        out[name] = RecordedRun(path, run_episode(cfg), run_episode(replace(cfg, record=path)))
    return out
