"""Explored % against time for the fastest run and the highest-EP run of each system (Figs. 5.3, 5.4,
5.10, 5.11), drawn from each run's timeline.csv."""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_timeline(path: Path) -> tuple[list[float], list[float]]:
    """Return (sim seconds, explored %) from a run's timeline.csv."""
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    return [float(r["sim_s"]) for r in rows], [float(r["explored_percent"]) for r in rows]


def time_to_reach(path: Path, percent: float) -> float | None:
    """Return the first sim time at which the run's explored % reached ``percent``, None if it never did."""
    for t, ep in zip(*read_timeline(path), strict=True):
        if ep >= percent:
            return t
    return None


def fastest(runs: list[dict]) -> dict:
    """Return the run that ended soonest (ties: higher explored %)."""
    return min(runs, key=lambda r: (r["time_to_explore_s"], -r["explored_percent"]))


def highest_ep(runs: list[dict]) -> dict:
    """Return the run with the highest explored % (ties: sooner)."""
    return max(runs, key=lambda r: (r["explored_percent"], -r["time_to_explore_s"]))


def plot_runs(picked: list[tuple[str, dict, Path]], title: str, out_png: Path) -> None:
    """Draw one curve per (label, summary, timeline path) into ``out_png``."""
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=110)
    for label, summary, path in picked:
        if path.exists():
            t, ep = read_timeline(path)
            ax.plot(
                t,
                ep,
                label=f"{label}: {summary['explored_percent']:.1f} % in {summary['time_to_explore_s']:.0f} s",
            )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("explored (%)")
    ax.set_ylim(0, 100)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
