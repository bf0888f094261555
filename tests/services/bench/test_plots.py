"""Timeline helpers of the benchmark report."""

from __future__ import annotations

from pathlib import Path

from services.bench.aggregate import cell
from services.bench.plots import time_to_reach


def _timeline(path: Path, rows: list[tuple[float, float]]) -> Path:
    path.write_text("sim_s,explored_percent\n" + "".join(f"{t},{ep}\n" for t, ep in rows))
    return path


def test_time_to_reach_is_the_first_sample_at_or_over_the_percentage(tmp_path: Path) -> None:
    p = _timeline(tmp_path / "timeline.csv", [(0.0, 0.0), (10.0, 60.0), (20.0, 95.0), (30.0, 99.0)])
    assert time_to_reach(p, 95.0) == 20.0
    assert time_to_reach(p, 50.0) == 10.0
    assert time_to_reach(p, 99.5) is None


def test_an_empty_cell_prints_as_a_dash() -> None:
    assert str(cell([])) == "–"
    assert str(cell([1.0, 3.0])) == "2.00 ± 1.41"
