"""Where a fleet's time goes: replay an in-process episode, sampling every robot's phase and goal source at
the timeline's 2 Hz, and print their shares before and after 95 % explored.

Run: .venv/bin/python docs/results/scale/phase_trace.py WORLD ROBOTS STRATEGY SEED
(README.md, session 24: campus-20x20 8 tour 3.)
"""

import sys
from collections import Counter

import services.runner.episode as episode
from services.worlds import load_world

SHARE = 95.0  # explored %: the tail starts here
TOP = 8  # (phase, source) pairs printed per part


def shares(rows: list[dict], names: list[str]) -> str:
    """Return the commonest (phase/source) pairs with their share of robot samples."""
    counts = Counter(row[n] for row in rows for n in names)
    total = sum(counts.values()) or 1
    return ", ".join(f"{p}/{m} {v / total:.2f}" for (p, m), v in counts.most_common(TOP))


def main(world: str, robots: int, strategy: str, seed: int) -> None:
    """Run the episode with the sampling hook and print the shares."""
    trace: list[dict] = []
    sample = episode._sample

    def traced(ep, now):
        sample(ep, now)
        row = {"t": now, "pct": ep.timeline[-1]["explored_percent"]}
        row.update({r.settings.name: (r.system.phase.value, r.system.mode.value) for r in ep.robots})
        trace.append(row)

    episode._sample = traced
    cfg = episode.EpisodeConfig(world=load_world(world), robots=robots, strategy=strategy, seed=seed,
                                max_sim_s=2400.0)
    summary = episode.run_episode(cfg)
    names = [r for r in trace[0] if r not in ("t", "pct")]
    t95 = next((row["t"] for row in trace if row["pct"] >= SHARE), trace[-1]["t"])
    print(f"time to explore {summary['time_to_explore_s']} s, {SHARE:g} % at {t95:.1f} s")
    print("before:", shares([row for row in trace if row["t"] < t95], names))
    print("after: ", shares([row for row in trace if row["t"] >= t95], names))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4]))
