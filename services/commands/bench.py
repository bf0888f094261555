"""``octofleet bench``: micro-benchmarks (``sim``, ``robot``, ``server``, ``bus``) and the experiment
suite (``--suite thesis|all`` or ``--world --robots --strategies``)."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from dataclasses import replace
from pathlib import Path

from services.errors import CliError
from services.worlds import load_world, shipped_world_names
from shared.strategies import available_strategies
from shared.world import WorldError

MICRO = ("sim", "robot", "server", "bus")
SUITES = ("thesis", "all", "scale", "soak")
NOT_SUITE_WORLDS = {"thesis-single", "thesis-multi", "example-format"}
DEFAULT_MAX_SIM_S = 1800.0
SCALE_SUITE_WORLD = "campus-20x20"  # the scaling suite's world (services/bench/suite.py: SCALE_WORLD)
SCALE_WORLD = "campus-20x20"  # the 20 x 20 m world the cost-at-scale figures are measured on
SCALE_ROBOTS = 8


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` command."""
    p = sub.add_parser("bench", help="micro-benchmarks, or the experiment suite (Tables 5.1-5.3)")
    p.add_argument("target", nargs="?", choices=MICRO, help="a micro-benchmark to run")
    p.add_argument(
        "--suite",
        choices=SUITES,
        help="thesis: Tables 5.1-5.3; all: plus the other worlds; scale: 1-8 robots on the 20 x 20 m world "
        "(--strategies, --robots narrow it); soak: --episodes seeded episodes over every shipped world "
        "(--world W1,W2 narrows it)",
    )
    p.add_argument("--world", help="run one comparison on this world (with --robots and --strategies)")
    p.add_argument("--robots", help="comma-separated robot counts for --world (default 1) or --suite scale")
    p.add_argument("--strategies", help="comma-separated strategies for --world (default oens), "
                   "--suite scale or --suite soak")
    p.add_argument("--episodes", type=int, default=100, help="episodes of --suite soak (default 100)")
    p.add_argument("--runs", type=int, default=5, help="seeded runs per system (default 5)")
    p.add_argument("--out", type=Path, help="output folder for report.md, CSVs, PNGs and runs")
    p.add_argument("--workers", type=int, default=2, help="parallel worker processes (default 2)")
    p.add_argument("--max-sim-s", type=float, help="sim-time limit per run (default 1800; the soak's "
                   "default is generous per world and robot count)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=bench_command)


def bench_command(args: argparse.Namespace) -> int:
    """Dispatch to a micro-benchmark or to the suite."""
    suite_asked = args.suite is not None or args.world is not None
    if args.target and suite_asked:
        raise CliError(f"'bench {args.target}' takes no --suite/--world")
    if not args.target and not suite_asked:
        raise CliError("say what to bench: sim, robot, server, bus, --suite thesis|all, or --world")
    if args.target:
        return MICRO_COMMANDS[args.target]()
    if args.suite == "soak":
        return run_soak(args)
    return run_suite(args)


def bench_sim() -> int:
    """Print the simulator's real-time factor with 1 and 3 robots on thesis-multi, and the in-process
    runner's on an 8-robot episode of the 20 x 20 m world."""
    from services.bench.micro import bench_sim_rtf
    from services.bench.sim_bench import bench_episode

    for r in bench_sim_rtf(load_world("thesis-multi")):
        print(
            f"sim thesis-multi {r['robots']} robot(s): RTF {r['rtf']:.1f} ({r['sim_s']:.0f} sim s)",
            flush=True,
        )
    e = bench_episode(load_world(SCALE_WORLD), SCALE_ROBOTS)
    print(
        f"run {e['world']} {e['robots']} robots {e['strategy']} "
        f"(in-process runner, first {e['sim_s']:.0f} sim s): "
        f"RTF {e['rtf']:.2f} ({e['wall_s']:.0f} wall s; CPU RTF {e['rtf_cpu']:.2f}), "
        f"{e['explored_percent']:.1f} % explored",
        flush=True,
    )
    return 0


def bench_robot() -> int:
    """Print the robot floors' medians."""
    from services.bench.micro import bench_robot as measure

    for name, ms in measure().items():
        print(f"robot {name}: {ms:.2f} ms ({'p95' if 'p95' in name else 'median'})", flush=True)
    return 0


def bench_server() -> int:
    """Print ServerCore's median and p95 cycle time for 1, 2, 3 and 8 robots on thesis-multi and 8 on the
    20 x 20 m world, with the median of each stage."""
    from services.bench.micro import bench_server as measure

    for world, counts in (("thesis-multi", (1, 2, 3, 8)), (SCALE_WORLD, (SCALE_ROBOTS,))):
        for r in measure(load_world(world), counts):
            print(
                f"server {world} 5 cm, {r['robots']} robot(s): median {r['median_ms']:.1f} ms "
                f"(CPU {r['median_cpu_ms']:.1f} ms), "
                f"p95 {r['p95_ms']:.1f} ms over {r['cycles']} cycles (merge {r['merge_median_ms']:.1f}, "
                f"Algorithm 1 {r['evaluate_median_ms']:.1f} over {r['clusters_evaluated_median']:.0f} of "
                f"{r['clusters_total']} cluster columns, assign {r['assign_median_ms']:.1f} ms; "
                f"{r['frames_per_cycle']:.0f} frames per cycle)",
                flush=True,
            )
    _bench_registration()
    return 0


def _bench_registration() -> None:
    """Print the registrar's wall time per registration attempt (initial poses unknown, issue 15)."""
    from services.bench.micro import bench_registration

    for robots in (2, 3):
        r = bench_registration(load_world("thesis-multi"), robots=robots)
        errs = ", ".join(
            f"{n} not merged" if m["error_m"] is None else f"{n} merged at {m['merged_at_s']:.0f} s, error "
            f"{m['error_m'] * 100:.1f} cm / {m['error_deg']:.2f} deg" for n, m in r["robots"].items())
        print(f"server registration thesis-multi, {robots} robots ({robots - 1} of unknown start), 60 sim s: "
              f"{r['attempts']} attempts, median {r['median_ms']:.0f} ms, p95 {r['p95_ms']:.0f} ms, max "
              f"{r['max_ms']:.0f} ms per attempt; registrar step median {r['step_median_ms']:.0f} ms, max "
              f"{r['step_max_ms']:.0f} ms; verdicts {r['verdicts']}; {errs}", flush=True)


def bench_bus() -> int:
    """Print goal latency over Zenoh between two processes, and a robot's cloud bandwidth."""
    from services.bench.micro import bench_bus as measure

    r = measure(load_world("thesis-multi"))
    print(
        f"bus goals ({r['goal_bytes']} B) server→robot over Zenoh, two processes, round trip: "
        f"p50 {r['goal_rtt_p50_ms']:.3f} ms, p99 {r['goal_rtt_p99_ms']:.3f} ms (one way is below)",
        flush=True,
    )
    print(
        f"bus clouds: {r['cloud_bytes_mean'] / 1024:.1f} KiB per frame, "
        f"{r['cloud_kib_per_s_at_5hz']:.0f} KiB/s per robot at 5 Hz",
        flush=True,
    )
    return 0


MICRO_COMMANDS = {"sim": bench_sim, "robot": bench_robot, "server": bench_server, "bus": bench_bus}


def run_suite(args: argparse.Namespace) -> int:
    """Validate the suite arguments, run every job in parallel and write the report."""
    from services.bench.report import write_report
    from services.bench.suite import jobs_for, run_jobs, write_manifest

    systems = _systems(args)
    if args.max_sim_s is None:
        args.max_sim_s = DEFAULT_MAX_SIM_S
    if args.runs < 1:
        raise CliError(f"--runs must be at least 1, got {args.runs}")
    if args.workers < 1:
        raise CliError(f"--workers must be at least 1, got {args.workers}")
    if not args.max_sim_s > 0:
        raise CliError(f"--max-sim-s must be positive, got {args.max_sim_s}")
    if args.out is None:
        raise CliError("the suite needs --out DIR")
    jobs = jobs_for(systems, args.runs, args.max_sim_s)
    command = shlex.join(["octofleet", *sys.argv[1:]]) if sys.argv[1:2] == ["bench"] else _command(args)
    if args.suite == "scale":
        return _run_scale(args, jobs, command)
    t0 = time.perf_counter()
    summaries = run_jobs(jobs, args.out, args.workers, progress=not args.no_progress)
    wall_s = time.perf_counter() - t0
    write_manifest(args.out, jobs, command, wall_s)
    report = write_report(summaries, args.out, command, wall_s, args.workers)
    print(f"{len(summaries)} runs in {wall_s / 60:.1f} min; report: {report}", flush=True)
    return 0


def _command(args: argparse.Namespace) -> str:
    """Return the command line equivalent to ``args``."""
    parts = ["octofleet", "bench"]
    if args.suite:
        parts += ["--suite", args.suite]
        parts += [] if args.robots is None else ["--robots", args.robots]
        parts += [] if args.strategies is None else ["--strategies", args.strategies]
    else:
        robots, strategies = args.robots or "1", args.strategies or "oens"
        parts += ["--world", args.world, "--robots", robots, "--strategies", strategies]
    parts += ["--runs", str(args.runs), "--out", str(args.out), "--workers", str(args.workers)]
    if args.max_sim_s is not None and args.max_sim_s != DEFAULT_MAX_SIM_S:
        parts += ["--max-sim-s", f"{args.max_sim_s:g}"]
    return shlex.join(parts)


def _systems(args: argparse.Namespace) -> list:
    """Return the systems the arguments ask for."""
    from services.bench.suite import all_systems, comparison_systems, thesis_systems

    if args.suite and args.world:
        raise CliError("give either --suite or --world, not both")
    if args.suite == "thesis":
        return thesis_systems()
    if args.suite == "all":
        others = [w for w in shipped_world_names() if w not in NOT_SUITE_WORLDS]
        return all_systems(others, {w: len(_world(w).starts) for w in [*others, "thesis-multi"]})
    if args.suite == "scale":
        from services.bench.suite import SCALE_COUNTS, scale_strategies, scale_systems

        world = _world(SCALE_SUITE_WORLD)
        counts = SCALE_COUNTS if args.robots is None else _robot_counts(args.robots, len(world.starts))
        names = scale_strategies(available_strategies()) if args.strategies is None else None
        return scale_systems(names or _strategies(args.strategies), counts)
    if args.world is None:
        raise CliError("give --suite or --world")
    world = _world(args.world)
    robots = _robot_counts(args.robots or "1", len(world.starts))
    return comparison_systems(args.world, robots, _strategies(args.strategies or "oens"), world.name)


def _run_scale(args: argparse.Namespace, jobs: list, command: str) -> int:
    """Run the scale suite's jobs (a crash is a row of the report, not the end of the suite) and write its
    report."""
    from services.bench.scale_report import run_scale_job, write_scale_report
    from services.bench.soak import run_isolated
    from services.bench.suite import prepare_truth, write_manifest

    prepare_truth({j.system.world for j in jobs})
    t0 = time.perf_counter()

    def report_so_far(done: list[dict]) -> None:
        write_scale_report(done, args.out, command, time.perf_counter() - t0, planned=len(jobs))

    summaries = run_isolated(run_scale_job, jobs, args.out, args.workers, not args.no_progress, report_so_far)
    wall_s = time.perf_counter() - t0
    write_manifest(args.out, jobs, command, wall_s)
    report = write_scale_report(summaries, args.out, command, wall_s, planned=len(jobs))
    print(f"{len(summaries)} runs in {wall_s / 60:.1f} min; report: {report}", flush=True)
    return 0


def run_soak(args: argparse.Namespace) -> int:
    """Run the soak: ``--episodes`` seeded episodes over every shipped world, and write its report."""
    from services.bench.soak import NOT_SOAKED, run_case, run_isolated, soak_cases, write_soak_report
    from services.bench.suite import prepare_truth

    if args.episodes < 1:
        raise CliError(f"--episodes must be at least 1, got {args.episodes}")
    if args.workers < 1:
        raise CliError(f"--workers must be at least 1, got {args.workers}")
    if args.max_sim_s is not None and not args.max_sim_s > 0:
        raise CliError(f"--max-sim-s must be positive, got {args.max_sim_s}")
    if args.out is None:
        raise CliError("the soak needs --out DIR")
    strategy = _strategies(args.strategies or "oens")
    if len(strategy) != 1:
        raise CliError("the soak runs one strategy")
    worlds = {}
    only = None if args.world is None else {v.strip() for v in args.world.split(",") if v.strip()}
    unknown = sorted((only or set()) - set(shipped_world_names()))
    if unknown:
        raise CliError(f"--world for the soak lists shipped worlds; unknown: {', '.join(unknown)}")
    for name in shipped_world_names():
        if name not in NOT_SOAKED and (only is None or name in only):
            w = _world(name)
            area = (w.arena.max_xy[0] - w.arena.min_xy[0]) * (w.arena.max_xy[1] - w.arena.min_xy[1])
            worlds[name] = (len(w.starts), area)
    cases = soak_cases(worlds, args.episodes, strategy[0])
    if args.max_sim_s is not None:
        cases = [replace(c, max_sim_s=min(c.max_sim_s, args.max_sim_s)) for c in cases]
    command = shlex.join(["octofleet", *sys.argv[1:]]) if sys.argv[1:2] == ["bench"] else _command(args)
    prepare_truth({c.world for c in cases})
    t0 = time.perf_counter()

    def report_so_far(done: list[dict]) -> None:
        write_soak_report(done, args.out, command, time.perf_counter() - t0, planned=len(cases))

    results = run_isolated(run_case, cases, args.out, args.workers, not args.no_progress, report_so_far)
    wall_s = time.perf_counter() - t0
    report = write_soak_report(results, args.out, command, wall_s, planned=len(cases))
    bad = sum(bool(r["verdicts"]) for r in results)
    print(f"{len(results)} episodes in {wall_s / 60:.1f} min, {bad} failed; report: {report}", flush=True)
    return 0


def _world(name: str):
    try:
        return load_world(name)
    except WorldError as exc:
        raise CliError(str(exc)) from None


def _robot_counts(text: str, starts: int) -> list[int]:
    try:
        counts = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise CliError(f"--robots must be comma-separated integers, got {text!r}") from None
    if not counts or min(counts) < 1 or max(counts) > starts:
        raise CliError(f"--robots must be between 1 and the world's {starts} starts, got {text!r}")
    return counts


def _strategies(text: str) -> list[str]:
    names = [v.strip() for v in text.split(",") if v.strip()]
    known = available_strategies()
    bad = [n for n in names if n not in known]
    if not names or bad:
        raise CliError(f"unknown strategy {', '.join(bad) or text!r}; known: {', '.join(known)}")
    return names
