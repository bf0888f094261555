"""The micro-benchmarks behind ``octofleet bench sim|robot|server|bus``; each returns its figures."""

from __future__ import annotations

import numpy as np

from shared.world import World


def bench_sim_rtf(world: World, robot_counts: tuple[int, ...] = (1, 3)) -> list[dict]:
    """Return services.bench.sim_bench's real-time factor for each robot count (sensors at 5 Hz)."""
    from services.bench.sim_bench import bench_sim

    return [bench_sim(world, n) for n in robot_counts]


def bench_robot() -> dict[str, float]:
    """Return the robot floors' medians in ms: frame integration, Algorithm 1, A* 200² and 800²; the
    ``tour`` decision's median and p95 on a partly explored 20 x 20 m map at 5 cm (when tour exists); the
    min-makespan routing solve for 2, 4 and 8 robots; the server's way to a goal over known floor."""
    from services.bench.mapping_bench import bench_integrate
    from services.bench.planning_bench import (
        bench_astar,
        bench_cluster_goals,
        bench_goal_route,
        bench_routing_solve,
        bench_tour_decision,
    )

    out = {"integrate_80x60_5cm_ms": bench_integrate()["median_ms"]}
    out.update(bench_cluster_goals())
    out.update(bench_astar())
    out.update(bench_tour_decision())
    out.update(bench_routing_solve())
    out.update(bench_goal_route())
    return out


def bench_server(
    world: World, robot_counts: tuple[int, ...] = (1, 2, 3, 8), sim_s: float = 40.0, warmup_cycles: int = 3
) -> list[dict]:
    """Return median and p95 ServerCore cycle ms per robot count, fed wandering robots' real frames, with the
    median of each stage (merge, Algorithm 1, assignment) and the clusters Algorithm 1 evaluated again. The
    cycle's CPU time (this thread's) is reported too: on a shared machine, wall time also counts waiting."""
    import time

    from services.bench.recorded_frames import wander_frames
    from services.server.service import build_server_core
    from services.server.settings import ServerSettings

    out = []
    for n in robot_counts:
        ev = world.evaluation
        core = build_server_core(ServerSettings(area_min=ev.lo, area_max=ev.hi, input_workers=0))
        next_cycle_s, cycles_ms, stages, evaluated, cpu_ms = 1.0, [], [], [], []
        for now, starts, poses, frames in wander_frames(world, n, sim_s):
            for name, own in poses.items():
                core.on_state(name, starts[name], own, now, "server")
            for f in frames:
                core.on_cloud(f)
            if now + 1e-9 >= next_cycle_s:
                next_cycle_s = now + 1.0
                cpu0 = time.thread_time()
                core.cycle(now)
                cpu_ms.append((time.thread_time() - cpu0) * 1e3)
                t = core.timings[-1]
                cycles_ms.append(t.merge_ms + t.evaluate_ms + t.assign_ms)
                stages.append((t.merge_ms, t.evaluate_ms, t.assign_ms, t.frames))
                evaluated.append(core.clusters.last_clusters_evaluated)
        ms = np.array(cycles_ms[warmup_cycles:])
        st = np.array(stages[warmup_cycles:])
        out.append(
            {
                "robots": n,
                "cycles": len(ms),
                "median_ms": float(np.median(ms)),
                "p95_ms": float(np.percentile(ms, 95)),
                "median_cpu_ms": float(np.median(cpu_ms[warmup_cycles:])),
                "merge_median_ms": float(np.median(st[:, 0])),
                "evaluate_median_ms": float(np.median(st[:, 1])),
                "assign_median_ms": float(np.median(st[:, 2])),
                "frames_per_cycle": float(np.median(st[:, 3])),
                "clusters_evaluated_median": float(np.median(evaluated[warmup_cycles:])),
                "clusters_total": core.clusters.area_columns,
            }
        )
    return out


def bench_registration(world: World, sim_s: float = 60.0, seed: int = 0, robots: int = 2) -> dict:
    """Return the wall time per registration attempt (median, p95, max ms) and per registrar step of the
    server's registrar, fed wandering robots' real frames: r1 the root, the others of unknown start; with
    the verdicts and each one's merge time and error (r2's at the top level)."""
    import time

    from services.bench.recorded_frames import wander_frames
    from shared.registration.planar import pose_distance
    from shared.server.registrar import Registrar

    reg = Registrar(stopwatch=time.perf_counter)
    next_step_s, truth, step_ms = 1.0, {}, []
    for now, starts, _poses, frames in wander_frames(world, robots, sim_s, seed=seed):
        if not truth:
            reg.add_robot("r1", starts["r1"].inverse().compose(starts["r1"]), root=True)
            for n in sorted(starts):
                if n != "r1":
                    reg.add_robot(n, None)
                    truth[n] = starts["r1"].inverse().compose(starts[n])
        for f in frames:
            reg.on_frame(f)
        if now + 1e-9 >= next_step_s:
            next_step_s = now + 1.0
            t0 = time.perf_counter()
            reg.step(now)
            step_ms.append((time.perf_counter() - t0) * 1e3)
    ms = np.array([a.wall_ms for a in reg.attempts]) if reg.attempts else np.zeros(1)
    verdicts: dict[str, int] = {}
    for a in reg.attempts:
        verdicts[a.verdict] = verdicts.get(a.verdict, 0) + 1
    merged = {}
    for n, T in sorted(truth.items()):
        rec = reg.robots[n]
        err = None if rec.T_root is None else pose_distance(rec.T_root, T)
        merged[n] = {"merged_at_s": rec.accepted_at_s, "error_m": None if err is None else err[0],
                     "error_deg": None if err is None else err[1]}
    steps = np.array(step_ms) if step_ms else np.zeros(1)
    return {
        "attempts": len(reg.attempts),
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "max_ms": float(np.max(ms)),
        "verdicts": verdicts,
        **merged["r2"],
        "robots": merged,
        "step_median_ms": float(np.median(steps)),
        "step_max_ms": float(np.max(steps)),
        "joint_exhausted": reg.joint_exhausted,
    }


def bench_bus(world: World, n: int = 300) -> dict:
    """Return goal-message round-trip latency over Zenoh between two processes, and cloud bandwidth."""
    from services.bench.bus_bench import bench_round_trip_processes
    from services.bench.recorded_frames import wander_frames
    from shared.messages import CloudMsg, GoalsMsg

    goals = GoalsMsg(1, 0.0, {f"r{i}": (1.0, 2.0, 0.25) for i in range(1, 4)})
    goal_bytes = len(goals.encode())
    rtt = bench_round_trip_processes(n, goal_bytes)
    sizes = []
    for _now, _starts, _poses, frames in wander_frames(world, 1, 10.0):
        f = frames[0]
        msg = CloudMsg(
            f.robot, f.seq, f.stamp_s, tuple(float(v) for v in f.origin), f.hits, f.ends, f.pose.as_tuple()
        )
        sizes.append(len(msg.encode()))
    return {
        "goal_bytes": goal_bytes,
        "goal_rtt_p50_ms": rtt.p50_ms,
        "goal_rtt_p99_ms": rtt.p99_ms,
        "cloud_bytes_mean": float(np.mean(sizes)),
        "cloud_kib_per_s_at_5hz": float(np.mean(sizes)) * 5.0 / 1024.0,
    }
