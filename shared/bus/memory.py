"""The in-memory, synchronous twin of the Zenoh bus, for tests and the deterministic episode runner.

Several ``InMemoryBus`` endpoints share one ``InMemoryNetwork``, like several Zenoh sessions on one network.
Everything is synchronous and deterministic:

* ``put`` calls every matching subscriber on the network inline, in declaration order (the endpoint's own
  subscribers included, as in Zenoh). A callback that puts again is delivered depth-first.
* ``get`` calls every matching queryable inline, in declaration order, and returns their replies.
* liveliness tokens are reported appearing/vanishing inline; ``close()`` withdraws an endpoint's tokens.
  Changes caused inside a liveliness callback are queued and reported, in order, once it returns.

A link filter ``f(src_endpoint, dst_endpoint, key) -> bool`` decides whether traffic from ``src`` reaches
``dst`` (samples, queries and their replies, and liveliness visibility). Setting a filter, or ``partition``
and ``heal``, re-evaluates token visibility at once: tokens across a cut are reported vanished, and
reappear when the cut heals (what Zenoh does after the lease expires / the link comes back). A filter is
assumed to be a pure function between two ``set_link_filter`` calls.

Exceptions raised by callbacks are caught, logged and recorded in ``InMemoryNetwork.callback_errors``, so a
faulty service cannot break another's ``put``; tests can assert that list is empty.
"""

from __future__ import annotations

import itertools
import logging
import threading
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from shared.bus.base import Bus, BusClosedError, Handle, Sample
from shared.bus.keyexpr import is_concrete, key_exprs_intersect, validate_key, validate_key_expr

_log = logging.getLogger(__name__)

LinkFilter = Callable[[str, str, str], bool]


def _allow_all(src: str, dst: str, key: str) -> bool:
    """The default link filter: every endpoint reaches every other."""
    return True


@dataclass(eq=False)
class _Decl:
    """One declaration on the network: a subscriber, queryable, token or liveliness subscriber."""

    kind: str
    endpoint: str
    key_expr: str
    callback: Callable | None = None
    active: bool = True
    visible: dict[str, int] = field(default_factory=dict)


class _MemoryHandle(Handle):
    """Handle for an in-memory declaration."""

    def __init__(self, network: InMemoryNetwork, decl: _Decl) -> None:
        self._network = network
        self._decl = decl

    def undeclare(self) -> None:
        """Withdraw the declaration. Idempotent."""
        self._network._undeclare(self._decl)


class InMemoryNetwork:
    """A shared, synchronous 'network' connecting InMemoryBus endpoints."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._decls: list[_Decl] = []
        self._names: set[str] = set()
        self._counter = itertools.count(1)
        self._filter: LinkFilter = _allow_all
        self._events: deque[tuple[_Decl, str, bool]] = deque()
        self._draining = False
        self.callback_errors: list[tuple[str, BaseException]] = []

    def endpoint(self, name: str | None = None) -> InMemoryBus:
        """Return a new bus endpoint on this network."""
        return InMemoryBus(self, name)

    @property
    def endpoints(self) -> list[str]:
        """Return the names of the open endpoints, sorted."""
        with self._lock:
            return sorted(self._names)

    def set_link_filter(self, link_filter: LinkFilter | None) -> None:
        """Install ``f(src, dst, key) -> bool`` (None restores full connectivity) and refresh liveliness."""
        with self._lock:
            self._filter = link_filter or _allow_all
        self._refresh_liveliness()

    def partition(self, *groups: Iterable[str]) -> None:
        """Cut the network into groups of endpoint names; endpoints in no group are isolated."""
        group_of: dict[str, int] = {}
        for index, group in enumerate(groups):
            for name in group:
                group_of[name] = index

        def same_group(src: str, dst: str, key: str) -> bool:
            return src == dst or (src in group_of and group_of.get(src) == group_of.get(dst))

        self.set_link_filter(same_group)

    def heal(self) -> None:
        """Remove any partition or link filter."""
        self.set_link_filter(None)

    def _register(self, name: str | None) -> str:
        """Reserve a unique endpoint name."""
        with self._lock:
            name = name or f"ep{next(self._counter)}"
            if name in self._names:
                raise ValueError(f"endpoint name already in use: {name!r}")
            self._names.add(name)
            return name

    def _unregister(self, name: str) -> None:
        """Release an endpoint name."""
        with self._lock:
            self._names.discard(name)

    def _reaches(self, src: str, dst: str, key: str) -> bool:
        """Return True if traffic on ``key`` from ``src`` reaches ``dst``."""
        if src == dst:
            return True
        try:
            return bool(self._filter(src, dst, key))
        except Exception:
            _log.exception("link filter raised; dropping %s -> %s on %s", src, dst, key)
            return False

    def _declare(self, decl: _Decl) -> _MemoryHandle:
        """Add a declaration and run its liveliness side effects."""
        with self._lock:
            self._decls.append(decl)
        if decl.kind in ("token", "lsub"):
            self._refresh_liveliness()
        return _MemoryHandle(self, decl)

    def _undeclare(self, decl: _Decl) -> None:
        """Remove a declaration (idempotent) and run its liveliness side effects."""
        with self._lock:
            if not decl.active:
                return
            decl.active = False
            self._decls.remove(decl)
        if decl.kind == "token":
            self._refresh_liveliness()

    def _active(self, kind: str) -> list[_Decl]:
        """Snapshot the active declarations of one kind, in declaration order."""
        with self._lock:
            return [d for d in self._decls if d.kind == kind and d.active]

    def _put(self, src: str, key: str, payload: bytes) -> None:
        """Deliver a sample to every matching, reachable subscriber, inline."""
        sample = Sample(key, payload)
        for sub in self._active("sub"):
            if not (sub.active and key_exprs_intersect(sub.key_expr, key)):
                continue
            if self._reaches(src, sub.endpoint, key):
                self._call(sub, key, sample)

    def _get(self, src: str, key_expr: str, payload: bytes) -> list[Sample]:
        """Call every matching, reachable queryable inline and collect the replies."""
        replies: list[Sample] = []
        for q in self._active("queryable"):
            if not (q.active and key_exprs_intersect(q.key_expr, key_expr)):
                continue
            reply_key = _reply_key(q.key_expr, key_expr)
            if not (self._reaches(src, q.endpoint, reply_key) and self._reaches(q.endpoint, src, reply_key)):
                continue
            reply = self._call(q, reply_key, reply_key, payload)
            if reply is not None:
                replies.append(Sample(reply_key, bytes(reply)))
        return replies

    def _call(self, decl: _Decl, key: str, *args: object) -> object:
        """Run a user callback, catching, logging and recording its exception."""
        try:
            return decl.callback(*args)
        except Exception as exc:
            _log.exception("bus callback for %s on %s raised", decl.key_expr, key)
            self.callback_errors.append((key, exc))
            return None

    def _refresh_liveliness(self) -> None:
        """Recompute which tokens each liveliness subscriber sees, queue the changes and report them."""
        for lsub in self._active("lsub"):
            changes = self._visibility_changes(lsub)
            with self._lock:
                self._events.extend((lsub, key, alive) for key, alive in changes)
        self._drain_events()

    def _drain_events(self) -> None:
        """Report queued liveliness changes in FIFO order; nested calls leave it to the outermost one."""
        with self._lock:
            if self._draining:
                return
            self._draining = True
        try:
            while True:
                with self._lock:
                    if not self._events:
                        return
                    lsub, key, alive = self._events.popleft()
                if lsub.active:
                    self._call(lsub, key, key, alive)
        finally:
            with self._lock:
                self._draining = False

    def _visibility_changes(self, lsub: _Decl) -> list[tuple[str, bool]]:
        """Update ``lsub.visible`` (token counts by key) and return (key, alive) transitions."""
        counts: dict[str, int] = {}
        for token in self._active("token"):
            if key_exprs_intersect(lsub.key_expr, token.key_expr) and self._reaches(
                token.endpoint, lsub.endpoint, token.key_expr
            ):
                counts[token.key_expr] = counts.get(token.key_expr, 0) + 1
        with self._lock:
            before = lsub.visible
            lsub.visible = counts
        gone = [(k, False) for k in before if k not in counts]
        new = [(k, True) for k in counts if k not in before]
        return gone + new


def _reply_key(queryable_expr: str, query_expr: str) -> str:
    """The key a queryable replies on: its own if concrete, else the query's."""
    return queryable_expr if is_concrete(queryable_expr) else query_expr


class InMemoryBus(Bus):
    """One endpoint (a 'session') on an InMemoryNetwork."""

    def __init__(self, network: InMemoryNetwork | None = None, name: str | None = None) -> None:
        self.network = network or InMemoryNetwork()
        self.session_id = self.network._register(name)
        self._handles: list[_MemoryHandle] = []
        self._closed = False
        self._lock = threading.Lock()

    @property
    def closed(self) -> bool:
        """Return True after close()."""
        return self._closed

    def put(self, key: str, payload: bytes) -> None:
        """Publish ``payload`` on the concrete ``key``, delivering inline."""
        self._check_open()
        validate_key(key)
        self.network._put(self.session_id, key, bytes(payload))

    def subscribe(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle:
        """Deliver every matching sample on the network to ``callback``."""
        return self._declare("sub", key_expr, callback)

    def queryable(self, key_expr: str, handler: Callable[[str, bytes], bytes | None]) -> Handle:
        """Answer gets on ``key_expr`` with ``handler(concrete_key, payload)``."""
        return self._declare("queryable", key_expr, handler)

    def get(self, key_expr: str, payload: bytes = b"", timeout_s: float = 1.0) -> list[Sample]:
        """Query every matching queryable inline; ``timeout_s`` is irrelevant here."""
        self._check_open()
        validate_key_expr(key_expr)
        return self.network._get(self.session_id, key_expr, bytes(payload))

    def declare_liveliness(self, key: str) -> Handle:
        """Declare a liveliness token on the concrete ``key``."""
        validate_key(key)
        return self._declare("token", key, None)

    def subscribe_liveliness(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """Report matching tokens appearing (True) and vanishing (False), current ones first."""
        return self._declare("lsub", key_expr, callback)

    def close(self) -> None:
        """Undeclare everything (tokens vanish for others) and leave the network. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            handles, self._handles = self._handles, []
        for handle in reversed(handles):
            handle.undeclare()
        self.network._unregister(self.session_id)

    def _declare(self, kind: str, key_expr: str, callback: Callable | None) -> Handle:
        """Declare one entity on the network and remember its handle."""
        self._check_open()
        validate_key_expr(key_expr)
        handle = self.network._declare(_Decl(kind, self.session_id, key_expr, callback))
        with self._lock:
            self._handles.append(handle)
        return handle

    def _check_open(self) -> None:
        """Raise BusClosedError after close()."""
        if self._closed:
            raise BusClosedError(f"bus endpoint {self.session_id!r} is closed")

    def __repr__(self) -> str:
        return f"InMemoryBus({self.session_id!r}, closed={self._closed})"
