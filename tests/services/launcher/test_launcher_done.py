"""services/launcher/main.py: how ``octofleet up`` names the end of a run and its time, from the evaluator's
metrics as the launcher polls them (a fake bus and a fake Ctrl-C; no processes)."""

from __future__ import annotations

import json

import pytest

from services.launcher.main import FleetState, UpConfig, end_reason, monitor, note_done, run_summary
from shared.bus.base import Sample
from shared.bus.keys import Keys

CFG = UpConfig(world="thesis-multi", robots=2, fleet="t", poll_period_s=0.0)


def _metrics(sim_s: float, done: bool = False, done_at_s: float | None = None) -> dict:
    return {"sim_s": sim_s, "fleet_done": done, "done_at_s": done_at_s, "explored_percent": 90.0,
            "explored_volume_m3": 9.0, "explorable_volume_m3": 10.0, "path_length_total_m": 40.0,
            "path_length_mean_m": 20.0, "path_length_sd_m": 1.0, "lateral_stress_total": 0.0,
            "tangential_stress_total": 0.0, "collisions_total": 0, "per_robot": [{}, {}]}


class FakeBus:
    """Answers ``evaluator/status`` with the next metrics of a sequence (None: no answer)."""

    def __init__(self, sequence: list[dict | None]) -> None:
        self.sequence = list(sequence)
        self.asked: list[str] = []

    def get(self, key: str, payload: bytes = b"", timeout_s: float = 2.0) -> list[Sample]:
        self.asked.append(key)
        m = self.sequence.pop(0) if self.sequence else None
        return [] if m is None else [Sample(key, json.dumps(m).encode())]


class CtrlCAfter:
    """A StopFlag that reports a stop (Ctrl-C) once ``polls`` polls have been made."""

    def __init__(self, polls: int) -> None:
        self.polls = polls
        self.stopped = False

    def wait(self, timeout_s: float) -> bool:
        if self.polls == 0:
            self.stopped = True
        self.polls -= 1
        return self.stopped


def _watch(sequence: list[dict | None], cfg: UpConfig = CFG) -> tuple[str | None, FleetState, FakeBus]:
    state, bus = FleetState(), FakeBus(sequence)
    reason = monitor(cfg, state, bus, CtrlCAfter(len(sequence)))
    return reason, state, bus


def test_a_fleet_done_at_200_s_then_stopped_with_ctrl_c_says_no_goals_at_200_s(capsys) -> None:
    seq = [_metrics(150.0), _metrics(198.0), _metrics(201.0, True, 200.0), _metrics(230.0, True, 200.0),
           _metrics(260.0, True, 200.0)]
    reason, state, bus = _watch(seq)
    assert reason == "interrupted" and state.done_at_s == 200.0
    assert bus.asked == [Keys("t").evaluator_status] * 5
    assert "the fleet is done (no goals left) at 200.0 sim s" in capsys.readouterr().err
    summary = run_summary(CFG, state, reason, state.metrics, 12.0)
    assert summary["done_reason"] == "no_goals"
    assert summary["time_to_explore_s"] == 200.0 and summary["sim_s"] == 260.0
    assert summary["explored_percent"] == 90.0 and summary["robots"] == 2


def test_a_fleet_never_done_says_interrupted_at_the_ctrl_c() -> None:
    reason, state, _ = _watch([_metrics(10.0), None, _metrics(31.5)])
    assert reason == "interrupted" and state.done_at_s is None
    summary = run_summary(CFG, state, reason, state.metrics, 3.0)
    assert summary["done_reason"] == "interrupted"
    assert summary["time_to_explore_s"] == summary["sim_s"] == 31.5


def test_without_the_evaluator_s_time_the_first_poll_that_says_done_counts() -> None:
    reason, state, _ = _watch([_metrics(100.0), _metrics(204.0, True), _metrics(240.0, True)])
    assert state.done_at_s == 204.0
    assert run_summary(CFG, state, reason, state.metrics, 1.0)["time_to_explore_s"] == 204.0


def test_done_then_busy_again_keeps_the_first_done_time() -> None:
    seq = [_metrics(200.0, True, 200.0), _metrics(210.0, False, 200.0), _metrics(300.0, True, 200.0)]
    _, state, _ = _watch(seq)
    assert state.done_at_s == 200.0


def test_exit_when_done_stops_at_once_and_names_the_done_time() -> None:
    cfg = UpConfig(world="w", robots=1, fleet="t", poll_period_s=0.0, exit_when_done=True)
    reason, state, bus = _watch([_metrics(50.0), _metrics(203.0, True, 200.0), _metrics(250.0, True, 200.0)],
                                cfg)
    assert reason == "no_goals" and len(bus.sequence) == 1  # the last metrics were never asked for
    summary = run_summary(cfg, state, reason, state.metrics, 1.0)
    assert (summary["time_to_explore_s"], summary["sim_s"]) == (200.0, 203.0)


def test_max_sim_s_after_done_is_still_no_goals() -> None:
    cfg = UpConfig(world="w", robots=1, fleet="t", poll_period_s=0.0, max_sim_s=300.0)
    reason, state, _ = _watch([_metrics(200.0, True, 199.0), _metrics(300.5, True, 199.0)], cfg)
    assert reason == "timeout"
    assert end_reason(reason, state) == "no_goals"
    assert run_summary(cfg, state, reason, state.metrics, 1.0)["time_to_explore_s"] == 199.0
    never = FleetState()
    assert end_reason("timeout", never) == "timeout"


@pytest.mark.parametrize("m", [None, _metrics(5.0), {"sim_s": 5.0}])
def test_note_done_ignores_metrics_that_are_not_done(m) -> None:
    state = FleetState()
    assert not note_done(state, m) and state.done_at_s is None


def test_note_done_records_once() -> None:
    state = FleetState()
    assert note_done(state, _metrics(10.0, True, 9.5))
    assert not note_done(state, _metrics(20.0, True, 19.0))
    assert state.done_at_s == 9.5
