"""The scaling suite's report (``octofleet bench --suite scale``): time, time to 95 %, speedup T(1)/T(N) and
efficiency T(1)/(N·T(N)) per strategy at 1, 2, 4 and 8 robots on the 20 x 20 m world, the lower bound and
the ceiling it puts on the speedup, a plot, and the measured reasons where the curve bends: how long robots
were held up by each other, yields, stalls, peeks and recoveries (the robot systems' own counters)."""

from __future__ import annotations

import csv
import math
import statistics
import time
import traceback
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from services.bench.plots import time_to_reach  # noqa: E402
from services.bench.suite import REFERENCE  # noqa: E402

EVENT_KEYS = ("yields", "stalls", "peeks", "boxed_in", "recoveries", "goals_finished")
BEND_EFFICIENCY = 0.7  # the curve "bends" at the first robot count whose efficiency falls below this
NO_BOUND = "n/a (bound not available)"


def run_scale_job(job, out_root: str) -> dict:
    """Run one scaling job (in a worker) and return its summary with its robot events; a crash comes back
    as a row with its traceback."""
    from services.bench.soak import run_measured
    from services.runner.episode import EpisodeConfig
    from services.worlds import load_world

    s = job.system
    out_dir = job.out_dir(Path(out_root))
    t0 = time.perf_counter()
    try:
        cfg = EpisodeConfig(load_world(s.world), s.robots, s.strategy, job.seed, max_sim_s=job.max_sim_s)
        summary = run_measured(cfg, out_dir)
        summary["error"] = ""
    except Exception:  # one crashed system must not end the suite
        summary = {"world": s.world, "robots": s.robots, "strategy": s.strategy, "seed": job.seed,
                   "done_reason": "crash", "error": traceback.format_exc()[-2000:],
                   "wall_s": round(time.perf_counter() - t0, 3)}
    summary["table"] = s.table
    summary["run_dir"] = out_dir.relative_to(out_root).as_posix()
    return summary


def _mean(values: list[float]) -> float:
    return statistics.fmean(values) if values else math.nan


def _fmt(v: float, digits: int = 1) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def _bounds(world: str, counts: list[int]) -> dict[int, tuple[float, float] | None]:
    """Return robots -> (bound to 95 %, bound to 100 %) in seconds, None where the bound is not available."""
    out: dict[int, tuple[float, float] | None] = dict.fromkeys(counts)
    try:
        from services.runner.episode import EpisodeConfig
        from services.worlds import load_world
        from sim.lower_bound import BoundInputs, cached_lower_bound
        from sim.truth import TruthSettings
    except ImportError:
        return out
    w = load_world(world)
    for n in counts:
        try:
            sim = EpisodeConfig(w, n, "oens", 0).sim
            truth = TruthSettings.of_body(sim.body, sensor=sim.sensor)
            b = cached_lower_bound(w, BoundInputs(robots=n, truth=truth))
            out[n] = (b.lower_bound_s(0.95), b.lower_bound_s(1.0))
        except Exception:  # the bound is an extra column; its absence is said in the table
            out[n] = None
    return out


def system_rows(summaries: list[dict], out_dir: Path) -> dict[tuple[str, int], dict]:
    """Return (strategy, robots) -> the means over its runs: time, time to 95 %, explored %, collisions,
    the robots' events per run and the share of robot-time held up by another robot."""
    groups: dict[tuple[str, int], list[dict]] = {}
    for s in summaries:
        groups.setdefault((s["strategy"], int(s["robots"])), []).append(s)
    rows = {}
    for (strategy, n), runs in sorted(groups.items()):
        ok = [r for r in runs if r["done_reason"] != "crash"]
        t95 = []
        for r in ok:
            path = out_dir / r["run_dir"] / "timeline.csv"
            t = time_to_reach(path, 95.0) if path.is_file() else None
            if t is not None:
                t95.append(t)
        robot_ev = [[e for name, e in r.get("robot_events", {}).items() if name != "server"] for r in ok]
        events = {k: _mean([sum(e.get(k, 0) for e in evs) for evs in robot_ev]) for k in EVENT_KEYS}
        held = [sum(e.get("held_by_robot_s", 0.0) for e in r.get("robot_events", {}).values())
                / max(1e-9, n * float(r["sim_s"])) for r in ok]
        rows[(strategy, n)] = {
            "runs": len(runs), "crashes": len(runs) - len(ok),
            "time_s": _mean([float(r["time_to_explore_s"]) for r in ok]),
            "t95_s": _mean(t95), "t95_n": len(t95),
            "explored": _mean([float(r["explored_percent"]) for r in ok]),
            "collisions_robot": _mean([float(r.get("collisions_robot_total", 0)) for r in ok]),
            "collisions_world": _mean([float(r.get("collisions_world_total", 0)) for r in ok]),
            "collisions_max": max([int(r.get("collisions_total", 0)) for r in ok], default=0),
            "held_by_robot_share": _mean(held), "events": events,
            "seeds": sorted(int(r["seed"]) for r in runs),
            "wall_s": _mean([float(r["wall_s"]) for r in runs]),
        }
    return rows


def write_scale_report(
    summaries: list[dict], out_dir: Path, command: str, wall_s: float, planned: int | None = None
) -> Path:
    """Write report.md, scale.csv and scale.png into ``out_dir``; return report.md's path. ``planned``: the
    runs the suite set out to do (the report says so while fewer are done)."""
    rows = system_rows(summaries, out_dir)
    counts = sorted({n for _s, n in rows})
    strategies = list(dict.fromkeys(s for s, _n in rows))
    world = summaries[0]["world"] if summaries else "?"
    bounds = _bounds(world, counts)
    lines = [
        "# OctoFleet scaling report", "", *_oracle_lines(rows, strategies, counts),
        f"Command: `{command}`", "",
        ("" if planned is None or planned == len(summaries) else f"**{len(summaries)} of {planned} planned "
         "runs done** (the report is rewritten after each). ")
        + f"{len(summaries)} runs on {world}, {wall_s / 60:.1f} min wall. Each cell is the mean over the "
        "seeds listed; speedup is T(1)/T(N) and efficiency T(1)/(N·T(N)) with T the time to explore (the "
        "fleet had no goals left), and the same on the time to 95 % explored. The bound's ceiling on the "
        "speedup is T(1)/bound(N): no strategy's N-robot time is below the bound.", "",
        "| strategy | robots | seeds | time (s) | to 95 % (s) | explored % | speedup | efficiency | "
        "speedup to 95 % | bound 95 % / 100 % (s) | speedup ceiling (time / 95 %) | collisions robot / world "
        "(max per run) | held up by a robot (% of robot time) | yields | stalls | peeks | recoveries | "
        "crashes |",
        "|---" * 18 + "|",
    ]
    csv_rows = []
    for strategy in strategies:
        base = rows.get((strategy, 1))
        for n in counts:
            r = rows.get((strategy, n))
            if r is None:
                continue
            t1, t1_95 = (base["time_s"], base["t95_s"]) if base else (math.nan, math.nan)
            speedup, speedup95 = t1 / r["time_s"], t1_95 / r["t95_s"]
            eff = speedup / n
            b = bounds.get(n)
            bound_text = NO_BOUND if b is None else f"{b[0]:.1f} / {b[1]:.1f}"
            ceiling = NO_BOUND if b is None else f"{t1 / b[1]:.1f} / {t1_95 / b[0]:.1f}"
            ev = r["events"]
            lines.append(
                f"| {strategy} | {n} | {','.join(map(str, r['seeds']))} | {_fmt(r['time_s'])} | "
                f"{_fmt(r['t95_s'])} | {_fmt(r['explored'], 2)} | {_fmt(speedup, 2)} | {_fmt(eff, 2)} | "
                f"{_fmt(speedup95, 2)} | {bound_text} | {ceiling} | {_fmt(r['collisions_robot'])} / "
                f"{_fmt(r['collisions_world'])} ({r['collisions_max']}) | "
                f"{_fmt(100 * r['held_by_robot_share'])} | {_fmt(ev['yields'])} | {_fmt(ev['stalls'])} | "
                f"{_fmt(ev['peeks'])} | {_fmt(ev['recoveries'])} | {r['crashes']} |"
            )
            csv_rows.append({"strategy": strategy, "robots": n, "seeds": " ".join(map(str, r["seeds"])),
                             "time_s": r["time_s"], "t95_s": r["t95_s"], "explored_percent": r["explored"],
                             "speedup": speedup, "efficiency": eff, "speedup_95": speedup95,
                             "bound_95_s": b[0] if b else "", "bound_100_s": b[1] if b else "",
                             "held_by_robot_share": r["held_by_robot_share"], **ev,
                             "collisions_robot": r["collisions_robot"],
                             "collisions_world": r["collisions_world"], "crashes": r["crashes"]})
    lines += ["", "## Where the curve bends, and why (measured)", ""] + _bends(rows, strategies, counts)
    lines += ["", "![speedup](scale.png)", ""]
    crashed = [s for s in summaries if s["done_reason"] == "crash"]
    if crashed:
        lines += ["## Crashed runs", ""]
        lines += [f"- {s['strategy']} {s['robots']} robots seed {s['seed']}: "
                  f"`{s['error'].strip().splitlines()[-1]}`" for s in crashed]
    _plot(rows, strategies, counts, out_dir / "scale.png")
    if csv_rows:
        with (out_dir / "scale.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(csv_rows[0]))
            w.writeheader()
            w.writerows(csv_rows)
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _oracle_lines(rows: dict, strategies: list[str], counts: list[int]) -> list[str]:
    """Return the report's first lines on the oracle: every strategy faster than it at a robot count (a
    defect of the oracle), and the counts where it did not run (so it is not shown to be the fastest)."""
    out = []
    for n in counts:
        ref = rows.get((REFERENCE, n))
        if ref is None:
            out.append(f"- The oracle did not run with {n} robot(s): this report does not show it is the "
                       "fastest there.")
            continue
        for s in strategies:
            r = rows.get((s, n))
            if s == REFERENCE or r is None:
                continue
            for key, what in (("time_s", "to explore"), ("t95_s", "to 95 %")):
                if r[key] < ref[key]:
                    out.append(f"- Defect of the oracle: {s} ({n} robot(s)) is faster {what} than the "
                               f"oracle: {r[key]:.1f} s vs {ref[key]:.1f} s.")
    return ["**Defects and gaps found by this report:**", "", *out, ""] if out else []


def _bends(rows: dict, strategies: list[str], counts: list[int]) -> list[str]:
    """Return one line per strategy: the first robot count whose efficiency falls below BEND_EFFICIENCY,
    with the share of robot-time held up by another robot and the yields per robot there and before."""
    out = []
    for strategy in strategies:
        base = rows.get((strategy, 1))
        have = [n for n in counts if (strategy, n) in rows]
        if base is None or len(have) < 2:
            out.append(f"- {strategy}: fewer than two robot counts (or no 1-robot run): no curve.")
            continue
        effs = {n: base["time_s"] / rows[(strategy, n)]["time_s"] / n for n in have}
        bend = next((n for n in have if effs[n] < BEND_EFFICIENCY), None)
        trail = ", ".join(
            f"N={n}: efficiency {effs[n]:.2f}, held up by a robot "
            f"{100 * rows[(strategy, n)]['held_by_robot_share']:.1f} % of robot time, "
            f"{rows[(strategy, n)]['events']['yields'] / n:.1f} yields and "
            f"{rows[(strategy, n)]['events']['goals_finished'] / n:.1f} goals per robot"
            for n in have
        )
        where = f"bends at N={bend}" if bend else f"keeps efficiency ≥ {BEND_EFFICIENCY} up to N={have[-1]}"
        out.append(f"- {strategy}: {where}. {trail}.")
    return out


def _plot(rows: dict, strategies: list[str], counts: list[int], path: Path) -> None:
    """Draw speedup against robots per strategy, with the ideal line."""
    fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=110)
    ax.plot(counts, counts, "k--", lw=0.8, label="ideal (N)")
    for strategy in strategies:
        base = rows.get((strategy, 1))
        if base is None:
            continue
        ns = [n for n in counts if (strategy, n) in rows]
        ax.plot(ns, [base["time_s"] / rows[(strategy, n)]["time_s"] for n in ns], "o-", label=strategy)
    ax.set_xlabel("robots")
    ax.set_ylabel("speedup T(1)/T(N)")
    ax.set_xticks(counts)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
