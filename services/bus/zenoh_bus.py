"""The Bus over a real ``zenoh.Session`` (eclipse-zenoh 1.x).

Configuration that works on one machine (measured with eclipse-zenoh 1.10.2):

* ``mode: "peer"`` with multicast scouting OFF: peers find each other only through explicit endpoints.
* every session listens on ``tcp/127.0.0.1:0`` (or a fixed port for the process others connect to) and
  connects to the given endpoints; without its own listener a peer is not routed to by the others.
  Gossip scouting (the default) then lets peers that share a hub connect to each other directly.
* ``transport/link/tx/lease`` = ``lease_s``: a killed process vanishes from liveliness within milliseconds
  (its TCP link closes); a frozen one only after the lease (10 s by default).
* shared memory OFF (``transport/shared_memory/enabled: false``): loopback TCP is fast enough for our payloads
  and nothing is ever left behind in /dev/shm by a crashed process.
* gets use target ALL and consolidation NONE, and queryables reply on a concrete key, so every queryable's
  reply comes back (with the default consolidation, replies on one key are merged).

Callbacks run on Zenoh threads; an exception in a user callback is caught and logged, and the subscriber
keeps working. Sessions are always closed: by ``close()``, by the context manager, or at interpreter exit
(a session left open in a module global otherwise hangs the exit).
"""

from __future__ import annotations

import atexit
import json
import logging
import socket
import threading
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import zenoh

from shared.bus.base import Bus, BusClosedError, Handle, Sample
from shared.bus.keyexpr import is_concrete, validate_key, validate_key_expr

_log = logging.getLogger(__name__)

LOOPBACK_LISTEN = "tcp/127.0.0.1:0"
_MODES = ("peer", "client", "router")


def free_tcp_port() -> int:
    """Return a TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def fleet_endpoint(port: int) -> str:
    """Return the loopback TCP endpoint string for ``port``."""
    return f"tcp/127.0.0.1:{int(port)}"


# A client's attempts at its router while the session opens: 0.25 s after the first failure, doubling to 2 s.
CONNECT_RETRY = {"period_init_ms": 250, "period_max_ms": 2000, "period_increase_factor": 2}
MAX_CONNECT_TIMEOUT_S = 3600.0


@dataclass(frozen=True)
class ZenohBusSettings:
    """How a ZenohBus opens its session."""

    mode: str = "peer"
    listen: tuple[str, ...] = (LOOPBACK_LISTEN,)
    connect: tuple[str, ...] = ()
    lease_s: float = 10.0
    # Client mode: how long opening the session keeps trying its router (s) before it fails. Over a slow,
    # lossy link one handshake can outlast zenoh's 10 s open timeout; a robot or server that then exited
    # would be lost to the fleet for a dropped packet. 0: one attempt.
    connect_timeout_s: float = 60.0
    shm: bool = False
    multicast_scouting: bool = False
    # Credentials for a router with usrpwd authentication (deploy/zenoh-acl); None: no authentication.
    user: str | None = None
    password: str | None = None

    def __post_init__(self) -> None:
        if (self.user is None) != (self.password is None):
            raise ValueError("zenoh user and password go together")
        object.__setattr__(self, "listen", _endpoints(self.listen, "listen"))
        object.__setattr__(self, "connect", _endpoints(self.connect, "connect"))
        if self.mode not in _MODES:
            raise ValueError(f"zenoh mode must be one of {_MODES}: {self.mode!r}")
        lease_ok = isinstance(self.lease_s, int | float) and not isinstance(self.lease_s, bool)
        if not (lease_ok and 0.1 <= float(self.lease_s) <= 3600.0):
            raise ValueError(f"lease_s must be within [0.1, 3600] s: {self.lease_s!r}")
        t = self.connect_timeout_s
        timeout_ok = isinstance(t, int | float) and not isinstance(t, bool)
        if not (timeout_ok and 0.0 <= float(t) <= MAX_CONNECT_TIMEOUT_S):
            raise ValueError(f"connect_timeout_s must be within [0, {MAX_CONNECT_TIMEOUT_S:g}] s: "
                             f"{self.connect_timeout_s!r}")

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> ZenohBusSettings:
        """Build settings from a mapping with a subset of this class's field names."""
        known = {f.name for f in fields(cls)}
        unknown = set(config) - known
        if unknown:
            raise ValueError(f"unknown zenoh bus settings: {sorted(unknown)}")
        return cls(**dict(config))

    def to_zenoh_config(self) -> zenoh.Config:
        """Return the zenoh.Config for these settings."""
        conf = zenoh.Config()
        entries = {
            "mode": self.mode,
            "scouting/multicast/enabled": self.multicast_scouting,
            "listen/endpoints": list(self.listen),
            "connect/endpoints": list(self.connect),
            "transport/link/tx/lease": int(round(self.lease_s * 1000.0)),
            "transport/shared_memory/enabled": self.shm,
        }
        if self.mode == "client":  # peers and routers already retry in the background
            entries["connect/timeout_ms"] = int(round(self.connect_timeout_s * 1000.0))
            entries["connect/retry"] = CONNECT_RETRY
        if self.user is not None:
            entries["transport/auth/usrpwd"] = {"user": self.user, "password": self.password}
        for key, value in entries.items():
            conf.insert_json5(key, json.dumps(value))
        return conf


def _endpoints(value: Sequence[str] | str, what: str) -> tuple[str, ...]:
    """Normalise an endpoint list to a tuple of strings."""
    if isinstance(value, str):
        value = (value,)
    out = tuple(value)
    if not all(isinstance(e, str) and "/" in e for e in out):
        raise ValueError(f"{what} endpoints must look like 'tcp/host:port': {out!r}")
    return out


class _ZenohHandle(Handle):
    """Handle wrapping a zenoh Subscriber, Queryable or LivelinessToken."""

    def __init__(self, bus: ZenohBus, entity: Any, what: str) -> None:
        self._bus = bus
        self._entity = entity
        self._what = what
        self._lock = threading.Lock()

    def undeclare(self) -> None:
        """Undeclare the zenoh entity. Idempotent."""
        with self._lock:
            entity, self._entity = self._entity, None
        if entity is None:
            return
        self._bus._forget(self)
        try:
            entity.undeclare()
        except Exception as exc:
            _log.debug("undeclare of %s failed (session closing?): %s", self._what, exc)


_OPEN_BUSES: weakref.WeakSet[ZenohBus] = weakref.WeakSet()


@atexit.register
def _close_open_buses() -> None:
    """Close every ZenohBus still open at interpreter exit."""
    for bus in list(_OPEN_BUSES):
        bus.close()


class ZenohBus(Bus):
    """The Bus over one zenoh.Session."""

    def __init__(self, settings: ZenohBusSettings | None = None) -> None:
        self.settings = settings or ZenohBusSettings()
        self._session = zenoh.open(self.settings.to_zenoh_config())
        self.session_id = str(self._session.zid())
        self._handles: set[_ZenohHandle] = set()
        self._lock = threading.Lock()
        self._closed = False
        _OPEN_BUSES.add(self)

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | ZenohBusSettings | None = None) -> ZenohBus:
        """Open a bus from a settings mapping (see ZenohBusSettings.from_config) or settings object."""
        if config is None or isinstance(config, ZenohBusSettings):
            return cls(config)
        return cls(ZenohBusSettings.from_config(config))

    @property
    def closed(self) -> bool:
        """Return True after close()."""
        return self._closed

    def put(self, key: str, payload: bytes) -> None:
        """Publish ``payload`` on the concrete ``key``."""
        self._check_open()
        validate_key(key)
        self._session.put(key, bytes(payload))

    def subscribe(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle:
        """Call ``callback`` (on a zenoh thread) for every matching sample."""
        validate_key_expr(key_expr)

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            _guarded(callback, key, Sample(key, sample.payload.to_bytes()))

        return self._declare(lambda: self._session.declare_subscriber(key_expr, on_sample), key_expr)

    def queryable(self, key_expr: str, handler: Callable[[str, bytes], bytes | None]) -> Handle:
        """Answer gets on ``key_expr``; the reply goes out on the concrete key."""
        validate_key_expr(key_expr)

        def on_query(query: zenoh.Query) -> None:
            try:
                self._answer(key_expr, handler, query)
            finally:
                query.drop()

        return self._declare(lambda: self._session.declare_queryable(key_expr, on_query), key_expr)

    @staticmethod
    def _answer(key_expr: str, handler: Callable[[str, bytes], bytes | None], query: zenoh.Query) -> None:
        """Run ``handler`` for one query and send its reply, if any."""
        reply_key = key_expr if is_concrete(key_expr) else str(query.key_expr)
        payload = query.payload.to_bytes() if query.payload is not None else b""
        reply = _guarded(handler, reply_key, reply_key, payload)
        if reply is not None:
            query.reply(reply_key, bytes(reply))

    def get(self, key_expr: str, payload: bytes = b"", timeout_s: float = 1.0) -> list[Sample]:
        """Query every matching queryable; return the replies that arrive within ``timeout_s``."""
        self._check_open()
        validate_key_expr(key_expr)
        replies = self._session.get(
            key_expr,
            payload=bytes(payload) if payload else None,
            target=zenoh.QueryTarget.ALL,
            consolidation=zenoh.ConsolidationMode.NONE,
            timeout=float(timeout_s),
        )
        out: list[Sample] = []
        for reply in replies:
            sample = reply.ok
            if sample is None:
                _log.debug("error reply to get %s: %s", key_expr, reply.err)
                continue
            out.append(Sample(str(sample.key_expr), sample.payload.to_bytes()))
        return out

    def declare_liveliness(self, key: str) -> Handle:
        """Declare a liveliness token on the concrete ``key``."""
        validate_key(key)
        return self._declare(lambda: self._session.liveliness().declare_token(key), key)

    def subscribe_liveliness(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """Report matching tokens appearing (True) and vanishing (False); current ones are reported too."""
        validate_key_expr(key_expr)

        def on_change(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            _guarded(callback, key, key, sample.kind == zenoh.SampleKind.PUT)

        liveliness = self._session.liveliness()
        return self._declare(
            lambda: liveliness.declare_subscriber(key_expr, on_change, history=True), key_expr
        )

    def close(self) -> None:
        """Undeclare everything and close the session. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            handles, self._handles = list(self._handles), set()
        for handle in handles:
            handle.undeclare()
        try:
            self._session.close()
        finally:
            _OPEN_BUSES.discard(self)

    def _declare(self, make: Callable[[], Any], what: str) -> Handle:
        """Create a zenoh entity and track its handle."""
        self._check_open()
        handle = _ZenohHandle(self, make(), what)
        with self._lock:
            self._handles.add(handle)
        return handle

    def _forget(self, handle: _ZenohHandle) -> None:
        """Stop tracking an undeclared handle."""
        with self._lock:
            self._handles.discard(handle)

    def _check_open(self) -> None:
        """Raise BusClosedError after close()."""
        if self._closed:
            raise BusClosedError(f"zenoh bus {self.session_id} is closed")

    def __repr__(self) -> str:
        return f"ZenohBus({self.session_id}, closed={self._closed})"


def _guarded(callback: Callable[..., Any], key: str, *args: Any) -> Any:
    """Call a user callback; log and swallow any exception so the zenoh entity keeps working."""
    try:
        return callback(*args)
    except Exception:
        _log.exception("bus callback for %s raised", key)
        return None
