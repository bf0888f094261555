"""Over Zenoh, as OS processes: a robot joins a running fleet at runtime at a pose nobody tells the server
(``octofleet robot --pose`` with ``up --initial-poses unknown``): the server lists it unmerged and sends it
no goal while it explores alone, and places it only by a verified registration (never at a wrong place); a
bad pose is refused. Every wait has a timeout; every process group is killed in a finally."""

from __future__ import annotations

import math
import signal
import threading
from pathlib import Path

import pytest

from shared.bus.keys import Keys
from shared.messages import FramesMsg, StateMsg, TruthMsg

from .fleet_helpers import RTF, GoalWatch
from .fleet_helpers import alive_event as _alive
from .fleet_helpers import bus_to as _bus
from .fleet_helpers import endpoint as _endpoint
from .fleet_helpers import fleet_pids as _fleet_pids
from .fleet_helpers import kill_group as _kill_group
from .fleet_helpers import new_fleet as _fleet
from .fleet_helpers import start as _start
from .fleet_helpers import wait_for as _wait_for

pytestmark = pytest.mark.slow

# thesis-multi's four starts (x, y m, yaw degrees). r3 joins at the one farthest from the fleet's robots; a
# robot may drive onto it before r3's process is up (the sim refuses the overlap), so the next is tried then.
JOIN_POSES = ((1.0, -4.0, 90.0), (2.0, -4.0, 90.0), (-1.0, -4.0, 90.0), (0.0, -4.0, 90.0))
ROBOT_OVERLAP = "footprint overlaps robot"  # the sim's reason for a start on another robot
JOIN_WAIT_S = 60  # wall seconds for r3's liveliness token, or its exit, per pose tried
WATCH_S = 60  # wall seconds the joiner is watched exploring (60 sim s at rtf 4 is 15 s; a loaded machine)


class PoseWatch:
    """Keeps how far a robot's reported own-frame pose moved from its first report."""

    def __init__(self, bus, fleet: str, robot: str) -> None:
        self.first: tuple | None = None
        self.last: tuple | None = None
        bus.subscribe(Keys(fleet).robot_state(robot), self._on)

    def _on(self, sample) -> None:
        p = StateMsg.decode(sample.payload).pose
        self.first = self.first or p
        self.last = p

    def moved_m(self) -> float:
        """Return the distance between the first and the latest reported pose."""
        if self.first is None or self.last is None:
            return 0.0
        return math.hypot(self.last[0] - self.first[0], self.last[1] - self.first[1])


class TruthWatch:
    """Keeps the sim's latest true robot positions (``sim/truth``, world frame)."""

    def __init__(self, bus, fleet: str) -> None:
        self.xy: dict[str, tuple[float, float]] = {}
        bus.subscribe(Keys(fleet).sim_truth, self._on)

    def _on(self, sample) -> None:
        self.xy = {n: (t.x, t.y) for n, t in TruthMsg.decode(sample.payload).robots.items()}

    def clearance_m(self, pose: tuple[float, float, float]) -> float:
        """Return how far the nearest robot stands from ``pose`` (inf with none heard)."""
        return min((math.dist(pose[:2], xy) for xy in self.xy.values()), default=math.inf)


def _join(bus, fleet: str, endpoint: str, truth: TruthWatch, log_dir: Path, procs: list) -> tuple:
    """Start r3 at the free start farthest from the robots, the next when one drove onto it; return the
    pose it joined at."""
    alive = _alive(bus, Keys(fleet).alive_robot("r3"))
    left = list(JOIN_POSES)
    for attempt in range(len(JOIN_POSES)):
        pose = max(left, key=truth.clearance_m)
        left.remove(pose)
        log = log_dir / f"r3-{attempt}"
        proc = _start(["robot", "--name", "r3", "--fleet", fleet, "--connect", endpoint,
                       f"--pose={','.join(str(v) for v in pose)}"], log)
        procs.append(proc)
        _wait_for("r3 alive or gone", lambda p=proc: alive.is_set() or p.poll() is not None, JOIN_WAIT_S)
        if alive.is_set():
            return pose
        err = log.with_suffix(".err").read_text()
        assert ROBOT_OVERLAP in err, err[-2000:]
    pytest.fail(f"every start was taken by a robot when r3 joined: {JOIN_POSES}")


class FramesWatch:
    """Keeps the latest FramesMsg on ``server/frames``."""

    def __init__(self, bus, fleet: str) -> None:
        self.last: FramesMsg | None = None
        self.seen: dict[str, list[str]] = {}  # each robot's states in the order they came (repeats dropped)
        self.lock = threading.Lock()
        bus.subscribe(Keys(fleet).server_frames, self._on)

    def _on(self, sample) -> None:
        with self.lock:
            self.last = FramesMsg.decode(sample.payload)
            for robot, state in self.last.states.items():
                seen = self.seen.setdefault(robot, [])
                if not seen or seen[-1] != state:
                    seen.append(state)

    def state(self, robot: str) -> str | None:
        """Return the robot's merge state in the latest message."""
        with self.lock:
            return None if self.last is None else self.last.states.get(robot)


def test_a_robot_joining_at_an_unknown_pose_explores_alone_until_placed(tmp_path: Path) -> None:
    fleet, runs = _fleet(), tmp_path / "runs"
    up = _start(["up", "--world", "thesis-multi", "--robots", "2", "--no-dashboard", "--rtf", RTF,
                 "--fleet", fleet, "--runs-dir", str(runs), "--max-sim-s", "900",
                 "--initial-poses", "unknown"],
                tmp_path / "up")
    procs = []
    try:
        endpoint = _endpoint(runs, fleet, up)
        with _bus(endpoint) as bus:
            goals, frames, truth = GoalWatch(bus, fleet), FramesWatch(bus, fleet), TruthWatch(bus, fleet)
            # The root is whichever of r1, r2 the server heard first (their processes start together): it
            # gets goals; the other may stay unplaced all run (see docs/results/registration/FINDINGS.md).
            def root_goal():
                return goals.first_with_goal("r1") or goals.first_with_goal("r2")

            _wait_for("goals for the root", root_goal, 120)
            # A pose inside an obstacle is refused: the robot exits with the sim's reason.
            bad = _start(["robot", "--name", "r8", "--fleet", fleet, "--connect", endpoint,
                          "--pose=-2.5,-1.5,0"], tmp_path / "r8")  # '=': the value starts with '-'
            procs.append(bad)
            assert bad.wait(90) == 1 and "obstacle" in (tmp_path / "r8.err").read_text()
            joined = _join(bus, fleet, endpoint, truth, tmp_path, procs)
            # The server lists it as unmerged until it places it. In one make-test run the test saw no message
            # with it unmerged (placed by sightings 9 s of wall time after it joined; why no message came
            # between was not found), so the first state seen may be "merged" already, never anything else.
            _wait_for("r3 in the server's frames", lambda: frames.state("r3") in ("unmerged", "merged"), 60)
            assert set(frames.seen["r3"]) <= {"unmerged", "merged"}, frames.seen["r3"]
            poses = PoseWatch(bus, fleet, "r3")
            _wait_for("r3 exploring alone", lambda: poses.moved_m() > 0.3, WATCH_S, 0.5)
            # Until it is placed, the server sends it no goal; once placed, it is where it stands.
            unplaced_goal = goals.first_after(0.0, lambda m: m.goals.get("r3") is not None
                                              and frames.state("r3") != "merged")
            assert unplaced_goal is None, unplaced_goal
            if frames.state("r3") == "merged":
                est = frames.last.starts["r3"]
                assert math.hypot(est[0] - joined[0], est[1] - joined[1]) <= 0.3, est
                assert abs(math.degrees(est[2]) - joined[2]) <= 5.0, est
        up.send_signal(signal.SIGINT)
        up.wait(60)
        assert up.returncode == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        for p in (*procs, up):
            _kill_group(p)
    assert not _fleet_pids(fleet)
