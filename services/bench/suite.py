"""The experiment suite: which (world, robots, strategy) systems to run, and running them seeded, in
parallel worker processes, with a progress bar. Each run is one deterministic ``run_episode``."""

from __future__ import annotations

import json
import multiprocessing
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm import tqdm

THESIS_SINGLE = "thesis-single"
THESIS_MULTI = "thesis-multi"
REFERENCE = "oracle"
# A system whose strategy name ends so runs that strategy with ``run --charge-compute`` (issue 13).
CHARGED_SUFFIX = "+charge-compute"


@dataclass(frozen=True)
class System:
    """One table column: a strategy with a robot count on a world, under a table's name."""

    table: str
    world: str
    robots: int
    strategy: str


@dataclass(frozen=True)
class Job:
    """One seeded run of a system."""

    system: System
    seed: int
    max_sim_s: float

    def out_dir(self, root: Path) -> Path:
        """Return the folder of this run's summary.json and timeline.csv."""
        s = self.system
        return root / "runs" / Path(s.world).stem / f"{s.strategy}-{s.robots}r" / f"seed{self.seed}"


def thesis_systems() -> list[System]:
    """Return Table 5.1 (oens vs explore-lite, one robot) and Tables 5.2/5.3 (thesis-multi) systems."""
    t51 = [System("5.1", THESIS_SINGLE, 1, s) for s in ("oens", "explore-lite", REFERENCE)]
    t51 += [System("5.1", THESIS_SINGLE, 1, s) for s in tour_systems()]
    t52 = [System("5.2", THESIS_MULTI, n, "oens") for n in (1, 2, 3)]
    t52 += [System("5.2", THESIS_MULTI, n, s) for s in ("burgard", "oens-independent") for n in (2, 3)]
    t52 += [System("5.2", THESIS_MULTI, n, s) for s in tour_systems()[:1] for n in (2, 3)]
    return t51 + t52 + [System("5.2", THESIS_MULTI, 1, REFERENCE)]


def tour_systems() -> list[str]:
    """Return ``tour`` both ways, free and with its compute charged, once it is registered."""
    from shared.strategies import available_strategies

    return ["tour", "tour" + CHARGED_SUFFIX] if "tour" in available_strategies() else []


def comparison_systems(world: str, robots: list[int], strategies: list[str], table: str) -> list[System]:
    """Return every strategy × robot count on ``world`` plus the one-robot oracle reference."""
    out = [System(table, world, n, s) for s in strategies if s != REFERENCE for n in robots]
    return out + [System(table, world, 1, REFERENCE)]


def all_systems(other_worlds: list[str], max_robots: dict[str, int]) -> list[System]:
    """Return the thesis suite, 4 robots on thesis-multi, and the same comparison on the other worlds."""
    out = thesis_systems()
    if max_robots.get(THESIS_MULTI, 0) >= 4:
        out += [System("5.2", THESIS_MULTI, 4, s) for s in ("oens", "burgard", "oens-independent")]
    for w in other_worlds:
        counts = list(range(1, min(4, max_robots[w]) + 1))
        out += comparison_systems(w, counts, ["oens", "burgard", "oens-independent", *tour_systems()[:1]], w)
        out.append(System(w, w, 1, "explore-lite"))
    return [s for s in out if not (s.robots == 1 and s.strategy in ("burgard", "oens-independent"))]


SCALE_WORLD = "campus-20x20"  # the scaling suite's 20 x 20 m world
SCALE_COUNTS = [1, 2, 4, 8]
SCALE_STRATEGIES = ("oens", "burgard", "tour", REFERENCE)  # tour once it is registered (the planner issue)


def scale_strategies(known: list[str]) -> list[str]:
    """Return the scaling suite's strategies that are registered, in SCALE_STRATEGIES order."""
    return [s for s in SCALE_STRATEGIES if s in known]


def scale_systems(strategies: list[str], counts: list[int]) -> list[System]:
    """Return every strategy at every robot count on the scaling world (the oracle too: it plans fleets)."""
    return [System("scale", SCALE_WORLD, n, s) for s in strategies for n in counts]


def jobs_for(systems: list[System], runs: int, max_sim_s: float) -> list[Job]:
    """Return ``runs`` seeded jobs (seeds 1..runs) per system."""
    return [Job(s, seed, max_sim_s) for s in systems for seed in range(1, runs + 1)]


def run_job(job: Job, out_root: str) -> dict:
    """Run one job (in a worker) and return its summary, tagged with the job."""
    from services.runner.episode import EpisodeConfig, run_episode
    from services.worlds import load_world

    s = job.system
    strategy, charged = s.strategy.removesuffix(CHARGED_SUFFIX), s.strategy.endswith(CHARGED_SUFFIX)
    cfg = EpisodeConfig(
        load_world(s.world), s.robots, strategy, job.seed, max_sim_s=job.max_sim_s, charge_compute=charged
    )
    t0 = time.process_time()
    summary = run_episode(cfg, job.out_dir(Path(out_root)))
    summary["strategy"] = s.strategy  # the table's column: a charged run is its own system
    summary["cpu_s"] = round(time.process_time() - t0, 3)
    summary["table"] = s.table
    summary["run_dir"] = job.out_dir(Path(out_root)).relative_to(out_root).as_posix()
    return summary


def prepare_truth(worlds: set[str]) -> None:
    """Compute (or load) each world's explorable volume once, before the workers race to cache it."""
    from services.runner.episode import EpisodeConfig
    from services.truth_report import StderrTruthReport
    from services.worlds import load_world
    from sim.truth import TruthSettings, cached_explorable_volume

    sim = EpisodeConfig(load_world(THESIS_SINGLE), 1, "oens", 0).sim
    for w in sorted(worlds):
        cached_explorable_volume(
            load_world(w),
            TruthSettings(sensor=sim.sensor, robot_radius_m=sim.robot_radius_m),
            StderrTruthReport(),
        )


def run_jobs(jobs: list[Job], out_root: Path, workers: int, progress: bool = True) -> list[dict]:
    """Run every job in ``workers`` spawned processes; return summaries in job order."""
    out_root.mkdir(parents=True, exist_ok=True)
    prepare_truth({j.system.world for j in jobs})
    args = [(j, str(out_root)) for j in jobs]
    results: list[dict | None] = [None] * len(jobs)
    bar = tqdm(total=len(jobs), unit="run", disable=not progress, dynamic_ncols=True)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(processes=workers, maxtasksperchild=4) as pool:
        for i, summary in pool.imap_unordered(_indexed, list(enumerate(args))):
            results[i] = summary
            bar.set_postfix_str(f"{summary['strategy']} {summary['robots']}r {summary['world']}")
            bar.update(1)
    bar.close()
    return [r for r in results if r is not None]


def _indexed(item: tuple[int, tuple[Job, str]]) -> tuple[int, dict]:
    """Run job ``item[1]`` and return it with its position ``item[0]``."""
    i, (job, out_root) = item
    return i, run_job(job, out_root)


def write_manifest(out_root: Path, jobs: list[Job], command: str, wall_s: float) -> None:
    """Write what was run, and how long the whole suite took."""
    data = {"command": command, "wall_s": round(wall_s, 1), "jobs": [asdict(j) for j in jobs]}
    (out_root / "manifest.json").write_text(json.dumps(data, indent=1) + "\n")
