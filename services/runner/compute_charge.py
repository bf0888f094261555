"""``octofleet run --charge-compute``: the wall time of each robot's and the server's decisions is charged as
sim time, so that a slow planner cannot hide behind the lockstep runner (issue 13).

Semantics. Each robot and the server is a computer of its own that does one thing at a time:

* a step of a service (handling what arrived, planning, the control tick; the server's cycle) that starts
  at sim time ``t`` and takes ``w`` seconds of wall time delivers what it published (commands, cloud
  frames, goals) at sim time ``t + w``, not at ``t``: the decision's effect is delayed by its compute;
* until ``t + w`` the service is busy and is not stepped again; what arrives meanwhile waits for it, and
  the sim carries on with the robot's last command (which the sim's command timeout stops after 0.5 s);
* the sim and the evaluator are not charged: they stand for the world and the referee.

Robots compute in parallel, as in a real fleet: one robot's compute delays only its own decisions. Wall
times differ from run to run, so a charged run is not bit-deterministic (``octofleet run --help`` and the
README say so); without the flag nothing here runs and the runner stays deterministic.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from typing import Any, Protocol


class SteppedService(Protocol):
    """A service the runner steps on the sim clock."""

    def step(self, now_s: float) -> None: ...


class ChargedService:
    """Steps ``service`` as a busy computer: its puts on ``bus`` take effect ``w`` sim seconds after the step
    began, ``w`` being the step's wall time by ``stopwatch`` (seconds), and it is skipped while busy."""

    def __init__(
        self, name: str, service: SteppedService, bus: Any, stopwatch: Callable[[], float] = time.perf_counter
    ) -> None:
        self.name = name
        self.service = service
        self.stopwatch = stopwatch
        self._put = bus.put
        bus.put = self._held_put  # every put of the service goes through the hold below
        self._batch: list[tuple[str, bytes]] | None = None  # the puts of the step under way
        self._held: deque[tuple[float, list[tuple[str, bytes]]]] = deque()  # (release sim s, puts)
        self.busy_until_s = 0.0
        self.charged_s = 0.0  # total wall time charged, seconds
        self.max_step_s = 0.0
        self.steps = 0

    def step(self, now_s: float) -> None:
        """Deliver what is due, then step the service unless it is still busy with an earlier step."""
        self.release(now_s)
        if now_s + 1e-9 < self.busy_until_s:
            return
        self._batch = []
        t0 = self.stopwatch()
        try:
            self.service.step(now_s)
        finally:
            wall_s = max(0.0, self.stopwatch() - t0)
            batch, self._batch = self._batch, None
            self.busy_until_s = now_s + wall_s
            self._held.append((self.busy_until_s, batch))
            self.charged_s += wall_s
            self.max_step_s = max(self.max_step_s, wall_s)
            self.steps += 1
        self.release(now_s)  # a step that took no time delivers at once

    def release(self, now_s: float) -> None:
        """Publish the held puts whose time has come, in order."""
        while self._held and self._held[0][0] <= now_s + 1e-9:
            for key, payload in self._held.popleft()[1]:
                self._put(key, payload)

    def summary(self) -> dict:
        """Return the charged compute: total and largest step (s), and the steps taken."""
        return {"charged_s": round(self.charged_s, 4), "max_step_s": round(self.max_step_s, 4),
                "steps": self.steps}

    def _held_put(self, key: str, payload: bytes) -> None:
        """Hold a put made during a step; a put outside a step (e.g. at close) goes out at once."""
        if self._batch is None:
            self._put(key, payload)
        else:
            self._batch.append((key, payload))
