"""Reject counting: services decode through ``decode_or_count`` so a bad message is counted, never raised.

A ``RejectCounter`` counts rejections by key kind and ``MessageError.reason`` and logs the first of each.
"""

from __future__ import annotations

import logging
import threading
from typing import TypeVar

from shared.bus.base import Sample
from shared.bus.keys import key_kind
from shared.messages.spec import Message, MessageError

_log = logging.getLogger("shared.messages")  # the package's logger, as before the split into modules


class RejectCounter:
    """Thread-safe counts of rejected messages by key kind and reason; logs each new pair once."""

    def __init__(self, logger: logging.Logger | None = None) -> None:
        self._counts: dict[tuple[str, str], int] = {}
        self._lock = threading.Lock()
        self._log = logger or _log

    def record(self, key: str, reason: str, detail: str = "") -> None:
        """Count one rejection of a message put on ``key``."""
        kind = key_kind(key)
        with self._lock:
            first = (kind, reason) not in self._counts
            self._counts[(kind, reason)] = self._counts.get((kind, reason), 0) + 1
        if first:
            self._log.warning("rejected message on %s: %s %s (counting further ones)", key, reason, detail)

    def snapshot(self) -> dict[str, dict[str, int]]:
        """Return {key kind: {reason: count}}."""
        out: dict[str, dict[str, int]] = {}
        with self._lock:
            for (kind, reason), n in sorted(self._counts.items()):
                out.setdefault(kind, {})[reason] = n
        return out

    @property
    def total(self) -> int:
        """Return the number of rejections so far."""
        with self._lock:
            return sum(self._counts.values())


M = TypeVar("M", bound=Message)


def decode_or_count(cls: type[M], sample: Sample, counter: RejectCounter) -> M | None:
    """Decode ``sample`` as ``cls``; on any failure count it and return None (never raise)."""
    try:
        return cls.decode(sample.payload)
    except MessageError as exc:
        counter.record(sample.key, exc.reason, exc.detail)
    except Exception as exc:
        _log.exception("unexpected error decoding %s on %s", cls.__name__, sample.key)
        counter.record(sample.key, f"internal decode error ({type(exc).__name__})")
    return None
