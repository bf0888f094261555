"""The soak (``octofleet bench --suite soak``): many seeded episodes over every shipped world with 1-8 robots
(as many as each world has starts), each in a process of its own, and a report of what went wrong: crashes
(the episode raised, or a fault barrier caught an exception in a robot's or the server's step), collisions
(robot or world), early dones (no goals left below 97 % explored) and timeouts, with every failed case's
command line.

Each episode is one ``run_episode``; the robot-system counters that say why a fleet slowed down (yields,
stalls, peeks, recoveries, time held up) are read from the episode before it closes (``run_measured``)."""

from __future__ import annotations

import csv
import logging
import math
import multiprocessing
import shlex
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm import tqdm

# A world larger than this takes a turn only every HEAVY_EVERY rounds: one of its episodes costs as much
# wall time as ten on the small worlds.
HEAVY_AREA_M2 = 200.0
HEAVY_EVERY = 4
MAX_ROBOTS = 8
EARLY_DONE_PERCENT = 97.0  # the planner issue's rule: a fleet that stops below this stopped early
# The episode's sim-time limit: generous, so only a run that is truly stuck times out. A robot covers the
# floor at roughly 0.1 m²/s here (thesis-multi: 100 m² in ~270 s with one robot); allow 6x that, and no less
# than 300 s.
LIMIT_S_PER_M2 = 12.0
MIN_LIMIT_S = 300.0
NOT_SOAKED = {"example-format"}  # the parser's example: not a world to explore (3 x 3 m, 3 shapes)


@dataclass(frozen=True)
class SoakCase:
    """One seeded episode of the soak."""

    world: str
    robots: int
    strategy: str
    seed: int
    max_sim_s: float

    def command(self) -> str:
        """Return the ``octofleet run`` command line that replays this case."""
        return shlex.join([
            "octofleet", "run", "--world", self.world, "--robots", str(self.robots), "--strategy",
            self.strategy, "--seed", str(self.seed), "--max-sim-s", f"{self.max_sim_s:g}",
        ])

    def out_dir(self, root: Path) -> Path:
        """Return the folder of this case's summary.json and timeline.csv."""
        return root / "runs" / self.world / f"{self.strategy}-{self.robots}r" / f"seed{self.seed}"


def generous_limit_s(area_m2: float, robots: int) -> float:
    """Return the sim-time limit for an episode on ``area_m2`` of floor with ``robots`` robots (seconds):
    six times what one robot needs, shared by the fleet with half the ideal gain (a fleet is never N times
    faster), rounded up to 100 s."""
    limit = max(MIN_LIMIT_S, LIMIT_S_PER_M2 * area_m2 / math.sqrt(robots))
    return float(math.ceil(limit / 100.0) * 100.0)


def soak_cases(worlds: dict[str, tuple[int, float]], episodes: int, strategy: str = "oens") -> list[SoakCase]:
    """Return ``episodes`` cases over ``worlds`` (name -> (starts, floor area m²)): the worlds take turns,
    each cycling through its robot counts 1..min(8, starts), the fewest and the most first (``spread``), with
    a new seed per cycle; a heavy world takes a turn every HEAVY_EVERY rounds."""
    counts = {w: spread(min(MAX_ROBOTS, starts)) for w, (starts, _a) in worlds.items()}
    visits: dict[str, int] = dict.fromkeys(worlds, 0)
    out: list[SoakCase] = []
    rnd = 0
    while len(out) < episodes:
        for w, (_starts, area) in worlds.items():
            if len(out) >= episodes:
                break
            if area > HEAVY_AREA_M2 and rnd % HEAVY_EVERY != 0:
                continue
            k = visits[w]
            visits[w] += 1
            robots = counts[w][k % len(counts[w])]
            seed = 1 + k // len(counts[w])
            out.append(SoakCase(w, robots, strategy, seed, generous_limit_s(area, robots)))
        rnd += 1
    return out


def spread(n: int) -> list[int]:
    """Return the robot counts 1..n from both ends in turn (1, n, 2, n-1, ...): a soak that ends early on a
    heavy world, which takes few turns, has still run its largest fleet."""
    out, lo, hi = [], 1, n
    while lo <= hi:
        out.append(lo)
        if hi != lo:
            out.append(hi)
        lo, hi = lo + 1, hi - 1
    return out


class _FaultCounter(logging.Handler):
    """Counts the fault barriers' error records (a fault caught in a robot's or the server's step)."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.faults: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        """Keep the first line of each fault record."""
        if "fault in" in record.getMessage():
            self.faults.append(record.getMessage().splitlines()[0][:200])


def run_measured(cfg, out_dir: Path | None) -> dict:
    """Run one episode as ``run_episode`` does and return its summary with ``robot_events``: per robot the
    counters of its robot system (yields, stalls, peeks, boxed_in, recoveries, finished goals, seconds held
    up and held up by a robot) and the faults its barrier caught; the server's faults under "server"."""
    from services.runner.episode import _close, _run, _summary, build_episode, write_outputs

    wall0 = time.perf_counter()
    ep = build_episode(cfg)
    try:
        reason = _run(ep)
        ep.evaluator.step(ep.sim.time_s)
        ep.evaluator.refresh()
        summary = _summary(ep, reason, time.perf_counter() - wall0)
        summary["robot_events"] = {r.settings.name: robot_events(r) for r in ep.robots}
        if ep.server is not None:
            summary["robot_events"]["server"] = {"faults": ep.server.barrier.faults}
    finally:
        _close(ep)
    if out_dir is not None:
        write_outputs(Path(out_dir), summary, ep.timeline)
    return summary


def robot_events(robot_service) -> dict:
    """Return one robot's counters (see ``run_measured``)."""
    s = robot_service.system
    watch = s.stuck_watch
    return {
        "yields": s.yields,
        "stalls": s.stalls,
        "peeks": s.peeks,
        "boxed_in": s.boxed_in,
        "recoveries": getattr(s, "recoveries", 0),
        "unseen_drops": getattr(s, "unseen_drops", 0),
        "faced_unseen_way": getattr(s, "faced_unseen_way", 0),
        "aligned_for_unseen_way": getattr(s, "aligned_for_unseen_way", 0),
        "hints_left": getattr(s, "hints_left", 0),
        "peer_trail_cells_cleared": getattr(s, "peer_trail_cells_cleared", 0),
        "peer_trail_voxels_forgotten": getattr(s, "peer_trail_voxels_forgotten", 0),
        "routes_kept": s.pursuit.routes_kept,
        "narrow_routes": s.pursuit.narrow_routes,
        "hinted_routes": s.pursuit.hinted_routes,
        "narrow_hinted_routes": s.pursuit.narrow_hinted_routes,
        "narrow_rounds": getattr(s.pursuit.strategy, "narrow_rounds", 0),  # tour: rounds at the narrow margin
        "yields_past": s.yielder.spots_past,
        "yield_spots_given_up": s.yielder.spots_given_up,
        "goals_finished": s.pursuit.finished_goals,
        "held_s": round(getattr(watch, "held_s", 0.0), 2),
        "held_by_robot_s": round(getattr(watch, "held_by_robot_s", 0.0), 2),
        "faults": robot_service.barrier.faults,
    }


def run_case(case: SoakCase, out_root: str) -> dict:
    """Run one case (in a worker) and return its summary tagged with the case and its verdicts; an episode
    that raises comes back as a crash with its traceback."""
    from services.runner.episode import EpisodeConfig
    from services.worlds import load_world

    counter = _FaultCounter()
    logging.getLogger("octofleet").addHandler(counter)
    t0 = time.perf_counter()
    try:
        cfg = EpisodeConfig(load_world(case.world), case.robots, case.strategy, case.seed,
                            max_sim_s=case.max_sim_s)
        summary = run_measured(cfg, case.out_dir(Path(out_root)))
        summary["error"] = ""
    except Exception:  # the soak reports a crash; it must not stop the soak
        summary = {"done_reason": "crash", "error": traceback.format_exc()[-2000:], "explored_percent": 0.0,
                   "collisions_total": 0, "wall_s": round(time.perf_counter() - t0, 3)}
    finally:
        logging.getLogger("octofleet").removeHandler(counter)
    summary.update(asdict(case))
    summary["command"] = case.command()
    summary["faults"] = counter.faults
    summary["verdicts"] = verdicts(summary)
    return summary


def verdicts(summary: dict) -> list[str]:
    """Return what went wrong in one episode: crash, collision, early_done, timeout (empty when nothing)."""
    out = []
    events = summary.get("robot_events") or {}
    faults = sum(int(e.get("faults", 0)) for e in events.values()) + len(summary.get("faults") or [])
    if summary["done_reason"] == "crash" or faults:
        out.append("crash")
    if int(summary.get("collisions_total", 0)) > 0:
        out.append("collision")
    if summary["done_reason"] == "no_goals" and float(summary["explored_percent"]) < EARLY_DONE_PERCENT:
        out.append("early_done")
    if summary["done_reason"] == "timeout":
        out.append("timeout")
    return out


def run_isolated(
    fn: Callable,
    items: list,
    out_root: Path,
    workers: int,
    progress: bool = True,
    on_result: Callable[[list[dict]], object] | None = None,
) -> list[dict]:
    """Run ``fn(item, out_root)`` for every item, each in a fresh spawned process, ``workers`` at a time;
    return the results in item order. ``on_result`` sees the results so far after each one (a report
    written as the runs come in survives a suite stopped early)."""
    out_root.mkdir(parents=True, exist_ok=True)
    results: list[dict | None] = [None] * len(items)
    bar = tqdm(total=len(items), unit="run", disable=not progress, dynamic_ncols=True)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(processes=workers, maxtasksperchild=1) as pool:
        pending = [(i, pool.apply_async(fn, (item, str(out_root)))) for i, item in enumerate(items)]
        for i, res in pending:
            results[i] = res.get()
            r = results[i]
            bar.set_postfix_str(f"{r.get('world')} {r.get('robots')}r {r.get('done_reason')}")
            bar.update(1)
            if on_result is not None:
                on_result([x for x in results if x is not None])
    bar.close()
    return [r for r in results if r is not None]


FIELDS = ["world", "robots", "strategy", "seed", "max_sim_s", "done_reason", "explored_percent",
          "time_to_explore_s", "collisions_total", "collisions_robot_total", "collisions_world_total",
          "wall_s", "verdicts", "command"]
KINDS = ("crash", "collision", "early_done", "timeout")


def write_soak_report(
    results: list[dict], out_dir: Path, command: str, wall_s: float, planned: int | None = None
) -> Path:
    """Write report.md (totals, a table per world and robot count, every failed case with its command line
    and what went wrong) and episodes.csv; return report.md's path. ``planned``: the episodes the soak
    set out to run (the report says so while fewer are done)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with (out_dir / "episodes.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in results:
            w.writerow({**r, "verdicts": " ".join(r["verdicts"])})
    totals = {k: sum(k in r["verdicts"] for r in results) for k in KINDS}
    robot_hits = sum(int(r.get("collisions_robot_total", 0)) for r in results)
    world_hits = sum(int(r.get("collisions_world_total", 0)) for r in results)
    lines = [
        "# OctoFleet soak report", "",
        f"Command: `{command}`", "",
        ("" if planned is None or planned == len(results) else f"**{len(results)} of {planned} planned "
         "episodes done** (the report is rewritten after each). ")
        + f"{len(results)} episodes, {wall_s / 60:.1f} min wall. Episodes with: "
        + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in totals.items())
        + f". Collisions: {robot_hits} with a robot, {world_hits} with the world "
        "(each robot counts its own contacts, so one contact of two robots counts twice).", "",
        "A crash is an episode that raised, or a fault a barrier caught in a robot's or the server's step. "
        f"An early done is a fleet with no goals left below {EARLY_DONE_PERCENT:g} % explored. The sim-time "
        f"limit is generous: {LIMIT_S_PER_M2:g} s per m² of floor / sqrt(robots), at least "
        f"{MIN_LIMIT_S:g} s.",
        "",
        "| world | robots | episodes | explored % (min / mean) | crash | collision | early done | timeout |",
        "|---|---|---|---|---|---|---|---|",
    ]
    keys = sorted({(r["world"], int(r["robots"])) for r in results})
    for world, robots in keys:
        rs = [r for r in results if r["world"] == world and int(r["robots"]) == robots]
        eps = [float(r["explored_percent"]) for r in rs]
        counts = " | ".join(str(sum(k in r["verdicts"] for r in rs)) for k in KINDS)
        ep_text = f"{min(eps):.1f} / {sum(eps) / len(eps):.1f}"
        lines.append(f"| {world} | {robots} | {len(rs)} | {ep_text} | {counts} |")
    failed = [r for r in results if r["verdicts"]]
    lines += ["", f"## Failed cases ({len(failed)})", ""]
    for r in failed:
        lines.append(
            f"- `{r['command']}`: {', '.join(r['verdicts'])}; {r['done_reason']} at "
            f"{float(r.get('time_to_explore_s', 0.0)):.0f} s, {float(r['explored_percent']):.1f} % explored, "
            f"collisions {r.get('collisions_total', 0)} (robot {r.get('collisions_robot_total', 0)}, "
            f"world {r.get('collisions_world_total', 0)})"
        )
        if r.get("error"):
            lines.append("  ```\n  " + r["error"].strip().splitlines()[-1] + "\n  ```")
        for f in (r.get("faults") or [])[:3]:
            lines.append(f"  - fault: {f}")
    if not failed:
        lines.append("None.")
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
