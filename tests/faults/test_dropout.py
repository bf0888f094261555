"""Robot dropout (reliability fault 1): SIGKILL a robot mid-run. The server drops it (its liveliness token
vanishes when its TCP link closes; a silent robot goes after ``robot_timeout_s`` or the lease) and hands its
region to the others; the fleet finishes with explored ≥ 95 %. Real processes over loopback Zenoh."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from ..services.fleet_helpers import (
    RTF,
    GoalWatch,
    bus_to,
    endpoint,
    fleet_pids,
    kill_group,
    metrics,
    new_fleet,
    service_pid,
    start,
    summary,
    wait_for,
)

pytestmark = pytest.mark.slow
# The waits before up's end add up to 315 s; this keeps the test under 480 s, well inside pytest's 600 s.
# --max-sim-s 600 ends up within 150 s at --rtf 4 even if the fleet never finishes.
UP_FINISH_S = 160


def test_killed_robot_loses_its_goals_and_the_fleet_finishes(tmp_path: Path, figures) -> None:
    fleet, runs = new_fleet(), tmp_path / "runs"
    up = start(["up", "--world", "thesis-single", "--robots", "3", "--no-dashboard", "--exit-when-done",
                "--rtf", RTF, "--fleet", fleet, "--runs-dir", str(runs), "--max-sim-s", "600"],
               tmp_path / "up")
    try:
        hub = endpoint(runs, fleet, up)
        with bus_to(hub) as bus:
            goals = GoalWatch(bus, fleet)
            wait_for("goals for r3", lambda: goals.first_with_goal("r3"), 120)
            before = wait_for("the fleet a sixth done", lambda: (m := metrics(bus, fleet))
                              and m["explored_percent"] >= 16.0 and m, 120, 0.2)
            os.kill(service_pid(fleet, "robot --name r3 "), signal.SIGKILL)
            t_kill = time.monotonic()
            dropped = wait_for(
                "goals without r3", lambda: goals.first_after(t_kill, lambda m: "r3" not in m.goals), 15, 0.05
            )
            t_drop = time.monotonic()
            assert {"r1", "r2"} <= set(dropped.goals)
            # Reassigned: the survivors keep getting goals after the drop (r3's region is theirs now), unless
            # the fleet is already done (the small world can be explored within seconds of the kill).
            def survivors_served(m) -> bool:
                return "r3" not in m.goals and (m.done or any(m.goals.get(n) for n in ("r1", "r2")))

            wait_for("a goal for r1 or r2 after the drop, or done", lambda: goals.first_after(
                t_drop, survivors_served), 30, 0.1)
        up.wait(UP_FINISH_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"up did not finish within {UP_FINISH_S} s")
    finally:
        kill_group(up)
    err = (tmp_path / "up.err").read_text()
    assert up.returncode == 0, err[-3000:]
    assert "r3 exited with code -9" in err
    s = summary(tmp_path / "up.out")
    assert s["done_reason"] == "no_goals", s
    assert s["explored_percent"] >= 95.0, s
    assert not fleet_pids(fleet)
    figures(drop_after_kill_wall_s=round(t_drop - t_kill, 2), explored_at_kill=before["explored_percent"],
            explored_final=s["explored_percent"], sim_s_at_kill=before["sim_s"], time_to_explore_s=s["sim_s"])
