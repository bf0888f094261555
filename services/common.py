"""What every service shell shares: an inbox filled by bus callbacks, decoding with reject counting, and
an optional pool of m input workers (thesis Fig. 4.2) that decode and validate off the transport thread."""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from shared.bus.base import Bus, Handle, Sample
from shared.bus.keys import robot_name_from_key
from shared.messages import RejectCounter, decode_or_count

log = logging.getLogger("octofleet")


class ServiceShell:
    """Bus wiring for one service: ``listen`` declares typed subscriptions; ``drain`` returns what arrived."""

    def __init__(self, bus: Bus, name: str, input_workers: int = 0) -> None:
        self.bus = bus
        self.name = name
        self.rejects = RejectCounter()
        self.inbox: deque[tuple[str, object]] = deque()
        self.handles: list[Handle] = []
        self._pool = (
            ThreadPoolExecutor(input_workers, thread_name_prefix=f"{name}-in") if input_workers > 0 else None
        )
        self._lock = threading.Lock()

    def listen(self, key_expr: str, msg_cls: type, kind: str) -> None:
        """Decode every sample on ``key_expr`` as ``msg_cls`` and queue it as (kind, message)."""

        def on_sample(sample: Sample) -> None:
            if self._pool is None:
                self._accept(kind, msg_cls, sample)
            else:
                self._pool.submit(self._accept, kind, msg_cls, sample)

        self.handles.append(self.bus.subscribe(key_expr, on_sample))

    def listen_liveliness(self, key_expr: str, kind: str) -> None:
        """Queue (kind, (key, alive)) for each liveliness change on ``key_expr``."""
        self.handles.append(
            self.bus.subscribe_liveliness(key_expr, lambda k, a: self.inbox.append((kind, (k, a))))
        )

    def serve(self, key_expr: str, handler: Callable[[str, bytes], bytes | None]) -> None:
        """Declare a queryable whose handler errors are logged, never raised into the transport."""

        def safe(key: str, payload: bytes) -> bytes | None:
            try:
                return handler(key, payload)
            except Exception:  # a bad query must not kill the queryable
                log.exception("%s: query on %s failed", self.name, key)
                return None

        self.handles.append(self.bus.queryable(key_expr, safe))

    def alive(self, key: str) -> None:
        """Declare this service's liveliness token."""
        self.handles.append(self.bus.declare_liveliness(key))

    def put(self, key: str, msg: object) -> None:
        """Encode and publish a message."""
        self.bus.put(key, msg.encode())  # type: ignore[attr-defined]

    def drain(self) -> list[tuple[str, object]]:
        """Return and clear everything that arrived since the last call, in arrival order."""
        out = []
        with self._lock:
            while self.inbox:
                out.append(self.inbox.popleft())
        return out

    def close(self) -> None:
        """Undeclare everything this shell declared and stop its input workers."""
        for h in self.handles:
            h.undeclare()
        self.handles.clear()
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)

    def _accept(self, kind: str, msg_cls: type, sample: Sample) -> None:
        msg = decode_or_count(msg_cls, sample, self.rejects)
        if msg is None:
            return
        if refused_for_another(sample.key, msg, self.rejects):
            return
        self.inbox.append((kind, msg))


def refused_for_another(key: str, msg: object, rejects: RejectCounter) -> bool:
    """A robot may speak only for itself (robot/r1/cloud must not carry r2's frame): count and return True
    when ``msg`` names another robot than its ``key`` does."""
    keyed, named = robot_name_from_key(key), getattr(msg, "robot", None)
    if keyed is not None and named is not None and keyed != named:
        rejects.record(key, "robot name does not match key", f"{named!r} on {key}")
        return True
    return False


class FaultBarrier:
    """Keeps a service alive through a fault in its logic: the exception is logged with its traceback (each
    distinct fault in full once, then one line) and counted, and the caller's recovery runs."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.faults = 0
        self.by_kind: dict[str, int] = {}

    def run(self, what: str, fn: Callable[[], object], recover: Callable[[], object] | None = None) -> bool:
        """Run ``fn``; on an exception count it, log it, run ``recover`` and return False."""
        try:
            fn()
            return True
        except Exception as exc:
            kind = f"{what}: {type(exc).__name__}"
            self.faults += 1
            first = kind not in self.by_kind
            self.by_kind[kind] = self.by_kind.get(kind, 0) + 1
            if first:
                log.exception("%s: fault in %s (recovered; counted in faults)", self.name, what)
            else:
                log.error("%s: fault in %s again (%d so far): %s", self.name, what, self.by_kind[kind], exc)
        if recover is not None:
            recover()
        return False
