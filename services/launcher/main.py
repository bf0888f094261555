"""``octofleet up``: every service of a fleet as its own OS process on loopback Zenoh.

The sim is the hub: it listens on a free port and every other process connects to it. Each child's output
goes to stderr prefixed with its name; stdout carries the endpoint, the dashboard URL and, last, the run
summary (the ``octofleet run`` contract). Ctrl-C or done stops the children: SIGTERM, then SIGKILL."""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from services.launcher.resources import ProcessMemory
from services.process import StopFlag
from services.runner.episode import summary_from_metrics
from services.strategy_settings import StrategyOverrides
from shared.bus.base import Bus
from shared.bus.keys import Keys

log = logging.getLogger("octofleet.up")

ESSENTIAL = ("sim", "server", "evaluator")
DASHBOARD_COMMAND = Path(__file__).resolve().parents[1] / "commands" / "dashboard.py"
_print_lock = threading.Lock()


@dataclass(frozen=True)
class UpConfig:
    """A fleet to launch; times in seconds (sim seconds where named ``sim``)."""

    world: str  # a shipped world's name or a path, as the children get it
    robots: int
    world_name: str = ""  # for the summary (default: ``world``)
    strategy: str = "oens"
    seed: int = 0
    rtf: float = 4.0
    fleet: str = "default"
    dashboard: bool = True
    dashboard_port: int = 8000
    exit_when_done: bool = False
    max_sim_s: float | None = None
    lease_s: float = 10.0
    runs_dir: Path = Path("runs")
    start_timeout_s: float = 120.0
    stop_timeout_s: float = 10.0
    poll_period_s: float = 1.0
    coordinator: str | None = "voronoi"  # the server's; None: no server (robots work alone)
    overrides: StrategyOverrides = field(default_factory=StrategyOverrides)
    strategy_settings: dict | None = None  # the effective settings, for the summary
    record: Path | None = None  # record the bus to this MCAP file (services/recording/live.py)
    foxglove_port: int | None = None  # serve Foxglove channels live on this port
    initial_poses: str = "known"  # "unknown": sim and server run with unknown initial poses (issue 15)


@dataclass
class Child:
    """One launched service process and the thread copying its output to the terminal."""

    name: str
    argv: list[str]
    proc: subprocess.Popen
    pump: threading.Thread
    reported: bool = False


@dataclass
class FleetState:
    """What the launcher knows while the fleet runs."""

    children: list[Child] = field(default_factory=list)
    metrics: dict | None = None
    failure: str | None = None
    done_at_s: float | None = None  # the first sim time the evaluator's metrics said the fleet was done
    memory: ProcessMemory = field(default_factory=ProcessMemory)  # each child's resident memory

    def pids(self) -> dict[str, int]:
        """Return each child's pid by name."""
        return {c.name: c.proc.pid for c in self.children}


def octofleet_argv() -> list[str]:
    """Return the command that runs ``octofleet`` with this interpreter (the script if installed)."""
    script = Path(sys.executable).with_name("octofleet")
    return [str(script)] if script.exists() else [sys.executable, "-m", "services.cli"]


def say(text: str, stream=None) -> None:
    """Write one line to stdout (or ``stream``) without interleaving with the children's output."""
    with _print_lock:
        print(text, file=stream or sys.stdout, flush=True)


def _pump(name: str, stream) -> None:
    """Copy a child's output to stderr, each line prefixed with its name."""
    for line in stream:
        say(f"[{name}] {line.rstrip()}", sys.stderr)
    stream.close()


def spawn(name: str, args: list[str]) -> Child:
    """Start ``octofleet <args>`` as a child in this process group, its output pumped to stderr."""
    argv = [*octofleet_argv(), *args]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    pump = threading.Thread(target=_pump, args=(name, proc.stdout), name=f"pump-{name}", daemon=True)
    pump.start()
    return Child(name, argv, proc, pump)


def child_commands(cfg: UpConfig, hub: str) -> list[tuple[str, list[str]]]:
    """Return (name, octofleet arguments) of every child, in start order (the sim first)."""
    common = ["--fleet", cfg.fleet, "--lease-s", str(cfg.lease_s)]
    peer = [*common, "--connect", hub]
    wait = ["--wait-for", "evaluator", *(["--wait-for", "server"] if cfg.coordinator else [])]
    poses = ["--initial-poses", cfg.initial_poses] if cfg.initial_poses != "known" else []
    out = [("sim", ["sim", *common, "--listen", hub, "--world", cfg.world, "--seed", str(cfg.seed),
                    "--rtf", str(cfg.rtf), "--wait-robots", str(cfg.robots), *wait,
                    "--wait-timeout-s", str(cfg.start_timeout_s), *poses])]
    if cfg.coordinator:
        # The server takes the strategy's viewpoint search and Algorithm 1 parameters too (with its keys).
        coord = StrategyOverrides(cfg.overrides.strategy, cfg.overrides.coordinator).as_flags()
        out.append(("server", ["server", *peer, "--world", cfg.world, "--coordinator", cfg.coordinator,
                               "--strategy", cfg.strategy, *coord, *poses]))
    out.append(("evaluator", ["evaluator", *peer, "--world", cfg.world]))
    for i in range(cfg.robots):
        name = f"r{i + 1}"
        out.append((name, ["robot", "--name", name, *peer, "--strategy", cfg.strategy,
                           "--seed", str(cfg.seed * 1000 + i),
                           *StrategyOverrides(strategy=cfg.overrides.strategy).as_flags()]))
    if cfg.dashboard and DASHBOARD_COMMAND.exists():
        out.append(("dashboard", ["dashboard", "--fleet", cfg.fleet, "--connect", hub,
                                  "--dashboard-port", str(cfg.dashboard_port)]))
    return out


def write_endpoint(cfg: UpConfig, hub: str) -> Path:
    """Write the fleet's endpoint to ``<runs>/<fleet>/endpoint`` for robots joining later; return the path."""
    path = cfg.runs_dir / cfg.fleet / "endpoint"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(hub + "\n")
    return path


def wait_listening(port: int, sim: Child, stop: StopFlag, timeout_s: float) -> bool:
    """Wait until the sim accepts TCP connections on ``port``; False if it died, a stop came or timed out."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and sim.proc.poll() is None and not stop.stopped:
        with socket.socket() as s:
            s.settimeout(0.2)
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return True
        stop.wait(0.1)
    return False


def query_metrics(bus: Bus, keys: Keys, timeout_s: float = 2.0) -> dict | None:
    """Return the evaluator's metrics (its ``evaluator/status`` reply), or None if it did not answer."""
    for sample in bus.get(keys.evaluator_status, timeout_s=timeout_s):
        try:
            return json.loads(sample.payload)
        except ValueError:
            continue
    return None


def check_children(state: FleetState) -> None:
    """Report children that exited; a dead sim, server or evaluator is a failure."""
    for c in state.children:
        code = c.proc.poll()
        if code is None or c.reported:
            continue
        c.reported = True
        say(f"octofleet up: {c.name} exited with code {code}", sys.stderr)
        if c.name in ESSENTIAL and state.failure is None:
            state.failure = f"the {c.name} process died unexpectedly (exit code {code})"


def done_reason(cfg: UpConfig, m: dict | None) -> str | None:
    """Return why the run is over (no_goals, timeout), or None while it goes on."""
    if m is None:
        return None
    if cfg.exit_when_done and m.get("fleet_done"):
        return "no_goals"
    if cfg.max_sim_s is not None and m.get("sim_s", 0.0) >= cfg.max_sim_s:
        return "timeout"
    return None


def note_done(state: FleetState, m: dict | None) -> bool:
    """Record when the fleet was first done (the evaluator's ``done_at_s``, else the metrics' sim time).

    Return True the one time it is recorded."""
    if m is None or not m.get("fleet_done") or state.done_at_s is not None:
        return False
    at = m.get("done_at_s")
    state.done_at_s = float(at if at is not None else m.get("sim_s", 0.0))
    return True


def end_reason(reason: str, state: FleetState) -> str:
    """Return the summary's done reason: a fleet that was done says ``no_goals``, however it was stopped
    (Ctrl-C, or --max-sim-s later on); otherwise ``reason`` (``interrupted``, ``timeout``)."""
    return "no_goals" if state.done_at_s is not None else reason


def run_summary(cfg: UpConfig, state: FleetState, reason: str, metrics: dict, wall_s: float) -> dict:
    """Return the run summary: done at ``state.done_at_s`` if the fleet was done, else at the metrics' time.

    ``sim_s`` is the sim time at the end (the last metrics); ``time_to_explore_s`` is when it was done, or
    the end for a fleet that was not."""
    reason = end_reason(reason, state)
    end_s = float(metrics["sim_s"])
    explore_s = state.done_at_s if reason == "no_goals" and state.done_at_s is not None else end_s
    robots = max(cfg.robots, len(metrics.get("per_robot", [])))
    return summary_from_metrics(cfg.world_name or cfg.world, robots, cfg.strategy, cfg.seed, reason, end_s,
                                wall_s, metrics, cfg.strategy_settings, time_to_explore_s=explore_s)


def monitor(cfg: UpConfig, state: FleetState, bus: Bus, stop: StopFlag) -> str | None:
    """Poll the children and the evaluator until done, a failure or a stop; return the done reason.

    Without --exit-when-done a fleet that is done runs on until stopped: the first time it is done is
    recorded (``state.done_at_s``) and said on stderr."""
    keys = Keys(cfg.fleet)
    while not stop.wait(cfg.poll_period_s):
        check_children(state)
        state.memory.sample(state.pids())
        if state.failure:
            return None
        m = query_metrics(bus, keys)
        if m is not None:
            state.metrics = m
        if note_done(state, m):
            rest = "" if cfg.exit_when_done else "; it keeps running until Ctrl-C"
            say(f"octofleet up: the fleet is done (no goals left) at {state.done_at_s:.1f} sim s{rest}",
                sys.stderr)
        reason = done_reason(cfg, m)
        if reason:
            return reason
    return "interrupted"


def stop_children(children: list[Child], timeout_s: float) -> None:
    """SIGTERM every child, then SIGKILL those still running after ``timeout_s``."""
    for c in reversed(children):
        if c.proc.poll() is None:
            c.proc.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    for c in children:
        try:
            c.proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            say(f"octofleet up: {c.name} ignored SIGTERM; killing it", sys.stderr)
            c.proc.kill()
            c.proc.wait()
        c.pump.join(timeout=2.0)


def launch(cfg: UpConfig, state: FleetState, hub: str, port: int, stop: StopFlag,
           on_listening: Callable[[], None] | None = None) -> bool:
    """Start the sim, wait for its listener, then start the others; False if the sim did not come up.
    ``on_listening`` runs once the sim listens, before the others start (the recorder's tap)."""
    commands = child_commands(cfg, hub)
    name, args = commands[0]
    state.children.append(spawn(name, args))
    if not wait_listening(port, state.children[0], stop, cfg.start_timeout_s):
        if not stop.stopped:
            state.failure = "the sim did not start listening on " + hub
        return False
    if on_listening is not None:
        on_listening()
    for name, args in commands[1:]:
        state.children.append(spawn(name, args))
    return True


def final_metrics(state: FleetState, bus: Bus, keys: Keys) -> dict | None:
    """Return the evaluator's latest metrics (a fresh query if it still answers)."""
    return query_metrics(bus, keys, timeout_s=3.0) or state.metrics


def main(cfg: UpConfig) -> int:
    """Launch the fleet, watch it, stop it and print the summary; return the exit code."""
    stop = StopFlag().install()
    wall0 = time.perf_counter()
    port = free_tcp_port()
    hub = fleet_endpoint(port)
    endpoint_file = cfg.runs_dir / cfg.fleet / "endpoint"
    endpoint_file.unlink(missing_ok=True)
    state = FleetState()
    reason = metrics = None
    from services.recording.live import open_tap

    tap = open_tap(cfg)  # None without --record / --foxglove-port
    try:
        if launch(cfg, state, hub, port, stop, on_listening=None if tap is None else lambda: tap.start(hub)):
            announce(cfg, state, hub)
            with ZenohBus(ZenohBusSettings(connect=(hub,), lease_s=cfg.lease_s)) as bus:
                reason = monitor(cfg, state, bus, stop)
                metrics = final_metrics(state, bus, Keys(cfg.fleet)) if reason else None
                if reason:
                    note_done(state, metrics)
                    reason = end_reason(reason, state)
    finally:
        endpoint_file.unlink(missing_ok=True)
        if tap is not None:
            tap.close({"sim_s": metrics["sim_s"], "done_reason": reason} if reason and metrics else None)
        stop_children(state.children, cfg.stop_timeout_s)
    if state.failure:
        say(f"octofleet up: error: {state.failure}", sys.stderr)
        return 1
    if reason is None or metrics is None:
        say("octofleet up: stopped before the evaluator reported", sys.stderr)
        return 0 if stop.stopped else 1
    summary = run_summary(cfg, state, reason, metrics, time.perf_counter() - wall0)
    summary.update(resources_report(state))
    say(json.dumps(summary, sort_keys=False))
    return 0


def resources_report(state: FleetState) -> dict:
    """Return the summary's resource fields (each process's resident memory, what is left running) and say
    them on stderr."""
    report = state.memory.report()
    report["left_running"] = state.memory.left_running(state.pids())
    per = ", ".join(f"{n} {v['peak_rss_mib']:.0f}" for n, v in report["processes"].items())
    total = report["peak_rss_mib_total"]
    say(f"octofleet up: peak resident memory (MiB): {per}; total {total:.0f}", sys.stderr)
    left = ", ".join(report["left_running"]) or "nothing"
    say(f"octofleet up: left running after the stop: {left}", sys.stderr)
    return report


def announce(cfg: UpConfig, state: FleetState, hub: str) -> None:
    """Write the endpoint file and print how to join the fleet and where the dashboard is."""
    path = write_endpoint(cfg, hub)
    say(f"octofleet up: fleet {cfg.fleet!r} on {hub} (also in {path}); join with: "
        f"octofleet robot --name r{cfg.robots + 1} --fleet {cfg.fleet} --connect {hub}")
    if any(c.name == "dashboard" for c in state.children):
        say(f"dashboard: http://127.0.0.1:{cfg.dashboard_port}/")
    if cfg.foxglove_port is not None:
        say(f"foxglove: ws://127.0.0.1:{cfg.foxglove_port}")
