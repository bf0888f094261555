"""Issue 13's floors for ``tour``, checked on a suite's own runs: one robot against explore-lite (free and
with its compute charged), and fleets of 2 and 3 against ``oens`` and ``burgard``."""

from __future__ import annotations

from services.bench.aggregate import mean_cell
from services.bench.suite import CHARGED_SUFFIX

TIME_RATIO_FLOOR = 0.5  # tour's time to explore over explore-lite's, one robot
TIME_TO_95_RATIO_FLOOR = 0.6  # tour's time to 95 % explored over explore-lite's, one robot
MIN_EXPLORED_PERCENT = 99.0  # tour must also explore at least this much, and no less than explore-lite
FLEET_SIZES = (2, 3)
FLEET_BASELINES = ("oens", "burgard")
TOUR = "tour"
EXPLORE_LITE = "explore-lite"


def _verdict(ok: bool) -> str:
    return "met" if ok else "**missed**"


def one_robot_floor_lines(systems: dict) -> list[str]:
    """Return the check of tour ≤ 0.5 × explore-lite's time (≤ 0.6 × to 95 %) at EP ≥ both 99 % and
    explore-lite's, for tour free and charged, when the runs have them."""
    lite_t = mean_cell(systems, EXPLORE_LITE, 1, "time_to_explore_s")
    lite_ep = mean_cell(systems, EXPLORE_LITE, 1, "explored_percent")
    lite_95 = mean_cell(systems, EXPLORE_LITE, 1, "time_to_95_percent_s")
    if lite_t is None or lite_ep is None:
        return []
    lines = []
    for strategy in (TOUR, TOUR + CHARGED_SUFFIX):
        t = mean_cell(systems, strategy, 1, "time_to_explore_s")
        if t is None:
            continue
        ep = mean_cell(systems, strategy, 1, "explored_percent").mean
        ratio = t.mean / lite_t.mean
        ok = ratio <= TIME_RATIO_FLOOR and ep >= max(MIN_EXPLORED_PERCENT, lite_ep.mean)
        lines.append(
            f"- Floor (issue 13): {strategy} time ≤ {TIME_RATIO_FLOOR} × explore-lite's at EP ≥ "
            f"{MIN_EXPLORED_PERCENT:.0f} % and ≥ explore-lite's. Measured: {ratio:.2f} "
            f"({t.mean:.1f} s vs {lite_t.mean:.1f} s), EP {ep:.2f} % vs {lite_ep.mean:.2f} %: {_verdict(ok)}."
        )
        lines += _time_to_95_line(systems, strategy, lite_95, lite_t.n)
    return lines


def _time_to_95_line(systems: dict, strategy: str, lite_95, lite_runs: int) -> list[str]:
    """Return the check of tour's time to 95 % ≤ 0.6 × explore-lite's, when runs of both reached 95 %
    (the means are over those runs; the line says how many of each system's runs they are)."""
    t95 = mean_cell(systems, strategy, 1, "time_to_95_percent_s")
    if not (t95 and lite_95 and t95.n and lite_95.n):
        return []
    runs = mean_cell(systems, strategy, 1, "time_to_explore_s").n
    ratio = t95.mean / lite_95.mean
    ok = ratio <= TIME_TO_95_RATIO_FLOOR
    return [
        f"- Floor (issue 13): {strategy} time to 95 % ≤ {TIME_TO_95_RATIO_FLOOR} × explore-lite's. Measured: "
        f"{ratio:.2f} ({t95.mean:.1f} s over {t95.n} of {runs} runs vs {lite_95.mean:.1f} s over "
        f"{lite_95.n} of {lite_runs}; a run that never reached 95 % is left out): {_verdict(ok)}."
    ]


def fleet_floor_lines(systems: dict) -> list[str]:
    """Return the check of tour faster than oens and burgard at 2 and 3 robots, when the runs have them."""
    lines = []
    for n in FLEET_SIZES:
        t = mean_cell(systems, TOUR, n, "time_to_explore_s")
        base = {b: mean_cell(systems, b, n, "time_to_explore_s") for b in FLEET_BASELINES}
        if t is None or None in base.values():
            continue
        ok = all(t.mean < c.mean for c in base.values())
        others = ", ".join(f"{b} {c.mean:.1f} s" for b, c in base.items())
        lines.append(
            f"- Floor (issue 13): tour faster than {' and '.join(FLEET_BASELINES)} with {n} robots. "
            f"Measured: tour {t.mean:.1f} s, {others}: {_verdict(ok)}."
        )
    return lines
