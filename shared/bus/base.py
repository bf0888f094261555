"""The Bus interface. Services talk only to this; they never know whether Zenoh or memory is behind it.

Callbacks may run on a transport thread (Zenoh) or inline inside ``put`` (memory). Services therefore only
enqueue in callbacks and do their work in their own ``step``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass


class BusClosedError(RuntimeError):
    """The bus was used after ``close()``."""


@dataclass(frozen=True)
class Sample:
    """One delivered message: the concrete key it was put on and its payload bytes."""

    key: str
    payload: bytes


class Handle(ABC):
    """A declared subscriber, queryable or liveliness token; ``undeclare()`` removes it."""

    @abstractmethod
    def undeclare(self) -> None:
        """Stop delivering to, or withdraw, this declaration. Idempotent."""


class Bus(ABC):
    """Publish/subscribe, query/reply and liveliness over key expressions (Zenoh syntax: ``*`` and ``**``)."""

    @abstractmethod
    def put(self, key: str, payload: bytes) -> None:
        """Publish ``payload`` on the concrete ``key``. Raises BusClosedError after close(), and
        ``shared.bus.keyexpr.KeyExprError`` (a ValueError) for an invalid or wildcard key."""

    @abstractmethod
    def subscribe(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle:
        """Call ``callback`` for every sample put on a key matching ``key_expr``. Returns its handle."""

    @abstractmethod
    def queryable(self, key_expr: str, handler: Callable[[str, bytes], bytes | None]) -> Handle:
        """Answer gets on ``key_expr``: ``handler(concrete_key, request_payload)`` returns the reply bytes,
        or None for no reply. The reply is sent on the queryable's concrete key (for a wildcard queryable,
        on the query's key expression). Every matching queryable's reply is returned by ``get``."""

    @abstractmethod
    def get(self, key_expr: str, payload: bytes = b"", timeout_s: float = 1.0) -> list[Sample]:
        """Query every matching queryable and return their replies (possibly empty) within ``timeout_s``."""

    @abstractmethod
    def declare_liveliness(self, key: str) -> Handle:
        """Declare a liveliness token on ``key``; it vanishes when undeclared or when this process dies."""

    @abstractmethod
    def subscribe_liveliness(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """Call ``callback(key, alive)`` when a matching token appears (True) or vanishes (False).
        Tokens alive at subscription time are reported as appearing."""

    @abstractmethod
    def close(self) -> None:
        """Undeclare everything and release the transport. Idempotent."""

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
