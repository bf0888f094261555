"""The fleet's key-expression scheme. Every key lives under ``octofleet/<fleet>/``.

=============================== ============ ================ ==========================================
key (after ``octofleet/<fleet>/``) kind        publisher         payload / meaning
=============================== ============ ================ ==========================================
``robot/<name>/state``          put          robot            StateMsg
``robot/<name>/cloud``          put          robot            CloudMsg (points in the robot's map frame)
``robot/<name>/unreachable``    put          robot            UnreachableMsg
``robot/<name>/cmd_vel``        put          robot → sim      CmdVelMsg
``robot/<name>/join``           put          robot            JoinRequest (announcement; the sim answers
                                                              joins through the ``sim/join`` queryable)
``sim/<name>/depth``            put          sim              DepthMsg
``sim/<name>/odom``             put          sim              OdomMsg
``sim/<name>/slam``             put          sim              SlamMsg
``sim/clock``                   put          sim              ClockMsg
``sim/truth``                   put          sim              TruthMsg (true states, for the evaluator)
``sim/join``                    queryable    sim              JoinRequest → JoinReply
``sim/status``                  queryable    sim              status
``server/goals``                put          server           GoalsMsg (all robots' goals by name)
``server/boundary``             put          server           BoundaryMsg in force (frame_pose = root)
``server/frames``               put          server           FramesMsg (robot frames; unknown poses)
``server/status``               queryable    server           status
``server/map.bt``               queryable    server           the merged OctoMap (.bt bytes)
``ops/boundary``                put          dashboard        BoundaryMsg
``ops/goal/<name>``             put          dashboard        ManualGoalMsg (None clears)
``evaluator/metrics``           put          evaluator        metrics
``evaluator/status``            queryable    evaluator        status
``alive/robot/<name>``          liveliness   robot            token while the robot runs
``alive/server``                liveliness   server           token
``alive/sim``                   liveliness   sim              token
``alive/evaluator``             liveliness   evaluator        token
``alive/dashboard``             liveliness   dashboard        token
=============================== ============ ================ ==========================================

Only the dashboard publishes under ``ops/``. Robot-name methods also accept ``"*"`` to build the wildcard
expression over all robots (e.g. ``keys.robot_state("*")``).
"""

from __future__ import annotations

import re

PREFIX_ROOT = "octofleet"
NAME_PATTERN = r"[a-z0-9][a-z0-9_-]{0,31}"
_NAME_RE = re.compile(NAME_PATTERN)


def is_valid_name(name: object) -> bool:
    """Return True if ``name`` is a valid fleet or robot name ([a-z0-9][a-z0-9_-]{0,31})."""
    return isinstance(name, str) and _NAME_RE.fullmatch(name) is not None


def validate_name(name: object, what: str = "robot") -> str:
    """Return ``name`` if valid, else raise ValueError."""
    if not is_valid_name(name):
        raise ValueError(f"invalid {what} name {name!r}: must match {NAME_PATTERN}")
    return name  # type: ignore[return-value]


def _robot_or_wild(name: str) -> str:
    """Accept a valid robot name or the single-chunk wildcard ``*``."""
    return name if name == "*" else validate_name(name)


class Keys:
    """The key expressions of one fleet.

    Size: one short method per key of the fleet's key space (about 30). They stay in one class so that the
    whole key space reads in one place, and a key is built nowhere else."""

    def __init__(self, fleet: str) -> None:
        self.fleet = validate_name(fleet, "fleet")
        self.prefix = f"{PREFIX_ROOT}/{self.fleet}"

    def _k(self, *chunks: str) -> str:
        """Join chunks under the fleet prefix."""
        return "/".join((self.prefix, *chunks))

    @property
    def all(self) -> str:
        """Every key of this fleet."""
        return self._k("**")

    def robot_state(self, name: str) -> str:
        """Robot state (StateMsg)."""
        return self._k("robot", _robot_or_wild(name), "state")

    def robot_cloud(self, name: str) -> str:
        """Robot point cloud (CloudMsg)."""
        return self._k("robot", _robot_or_wild(name), "cloud")

    def robot_unreachable(self, name: str) -> str:
        """Robot's unreachable-goal report (UnreachableMsg)."""
        return self._k("robot", _robot_or_wild(name), "unreachable")

    def robot_cmd_vel(self, name: str) -> str:
        """Velocity command from the robot to the sim (CmdVelMsg)."""
        return self._k("robot", _robot_or_wild(name), "cmd_vel")

    def robot_join(self, name: str) -> str:
        """Robot's join announcement (JoinRequest)."""
        return self._k("robot", _robot_or_wild(name), "join")

    def robot_all(self, name: str) -> str:
        """Every key a robot publishes."""
        return self._k("robot", _robot_or_wild(name), "**")

    def sim_depth(self, name: str) -> str:
        """Simulated depth image (DepthMsg)."""
        return self._k("sim", _robot_or_wild(name), "depth")

    def sim_odom(self, name: str) -> str:
        """Simulated odometry (OdomMsg)."""
        return self._k("sim", _robot_or_wild(name), "odom")

    def sim_slam(self, name: str) -> str:
        """Simulated SLAM pose (SlamMsg)."""
        return self._k("sim", _robot_or_wild(name), "slam")

    @property
    def sim_clock(self) -> str:
        """Simulation clock (ClockMsg)."""
        return self._k("sim", "clock")

    @property
    def sim_truth(self) -> str:
        """True states of all robots (TruthMsg)."""
        return self._k("sim", "truth")

    @property
    def sim_join(self) -> str:
        """Queryable: JoinRequest → JoinReply."""
        return self._k("sim", "join")

    @property
    def sim_status(self) -> str:
        """Queryable: simulator status."""
        return self._k("sim", "status")

    @property
    def server_goals(self) -> str:
        """All robots' goals (GoalsMsg)."""
        return self._k("server", "goals")

    @property
    def server_status(self) -> str:
        """Queryable: server status."""
        return self._k("server", "status")

    @property
    def server_map_bt(self) -> str:
        """Queryable: the merged OctoMap as .bt bytes."""
        return self._k("server", "map.bt")

    @property
    def server_map2d(self) -> str:
        """Queryable: the merged map projected to 2D for the dashboard (msgpack)."""
        return self._k("server", "map2d")

    @property
    def server_map_voxels(self) -> str:
        """Queryable: the merged map's occupied voxels for the dashboard's 3D view (msgpack)."""
        return self._k("server", "map_voxels")

    @property
    def server_boundary(self) -> str:
        """The boundary in force, re-published by the server for the robots (BoundaryMsg, frame_pose set)."""
        return self._k("server", "boundary")

    @property
    def server_frames(self) -> str:
        """Where the server placed each robot's frame (FramesMsg; initial poses unknown)."""
        return self._k("server", "frames")

    @property
    def ops_boundary(self) -> str:
        """Exploration boundary from the dashboard (BoundaryMsg)."""
        return self._k("ops", "boundary")

    def ops_goal(self, name: str) -> str:
        """Manual goal injection / clearing (ManualGoalMsg)."""
        return self._k("ops", "goal", _robot_or_wild(name))

    @property
    def evaluator_metrics(self) -> str:
        """Evaluator metrics."""
        return self._k("evaluator", "metrics")

    @property
    def evaluator_status(self) -> str:
        """Queryable: evaluator status."""
        return self._k("evaluator", "status")

    def alive_robot(self, name: str) -> str:
        """Liveliness token of a robot."""
        return self._k("alive", "robot", _robot_or_wild(name))

    @property
    def alive_all(self) -> str:
        """Every liveliness token of this fleet."""
        return self._k("alive", "**")

    @property
    def alive_server(self) -> str:
        """Liveliness token of the server."""
        return self._k("alive", "server")

    @property
    def alive_sim(self) -> str:
        """Liveliness token of the simulator."""
        return self._k("alive", "sim")

    @property
    def alive_evaluator(self) -> str:
        """Liveliness token of the evaluator."""
        return self._k("alive", "evaluator")

    @property
    def alive_dashboard(self) -> str:
        """Liveliness token of the dashboard."""
        return self._k("alive", "dashboard")

    def relative(self, key: str) -> str | None:
        """Return ``key`` without the fleet prefix, or None if it is not under this fleet."""
        head = self.prefix + "/"
        return key[len(head) :] if key.startswith(head) else None

    def __repr__(self) -> str:
        return f"Keys({self.fleet!r})"


def robot_name_from_key(key: str) -> str | None:
    """Return the robot name in a per-robot key of any fleet, or None if the key names no robot."""
    chunks = key.split("/")
    if len(chunks) < 4 or chunks[0] != PREFIX_ROOT or not is_valid_name(chunks[1]):
        return None
    rest = chunks[2:]
    candidate = _robot_chunk(rest)
    return candidate if is_valid_name(candidate) else None


def _robot_chunk(rest: list[str]) -> str | None:
    """Pick the robot-name chunk from the part of a key after the fleet prefix."""
    if len(rest) == 3 and rest[0] in ("robot", "sim"):
        return rest[1]
    if len(rest) == 3 and rest[:2] in (["ops", "goal"], ["alive", "robot"]):
        return rest[2]
    return None


def key_kind(key: str) -> str:
    """Return ``key`` with the fleet and any robot name replaced by ``*`` (for counting by kind)."""
    chunks = key.split("/")
    if len(chunks) < 2 or chunks[0] != PREFIX_ROOT:
        return key
    chunks[1] = "*"
    name = robot_name_from_key(key)
    if name is not None:
        index = 3 if chunks[2] in ("robot", "sim") else 4
        chunks[index] = "*"
    return "/".join(chunks)
