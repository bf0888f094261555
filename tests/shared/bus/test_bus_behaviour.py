"""One behavioural suite, parametrized over InMemoryBus and ZenohBus (two real sessions on loopback)."""

from __future__ import annotations

import threading

import pytest

from shared.bus.base import BusClosedError, Sample
from shared.bus.keyexpr import KeyExprError

from .conftest import WAIT_S, wait_until

pytestmark = pytest.mark.timeout(60)


class Recorder:
    """Thread-safe list of what a callback received."""

    def __init__(self) -> None:
        self.items: list = []
        self._lock = threading.Lock()

    def __call__(self, *args) -> None:
        with self._lock:
            self.items.append(args[0] if len(args) == 1 else args)

    def snapshot(self) -> list:
        with self._lock:
            return list(self.items)


def _fence(pair, publisher, subscriber_rec: Recorder, key: str = "t/fence") -> None:
    """Put a fence sample and wait until it arrives, so everything put before it has arrived too."""
    publisher.put(key, b"fence")
    assert wait_until(lambda: any(s.key == key for s in subscriber_rec.snapshot()))


def test_put_reaches_matching_subscribers_on_both_endpoints(pair):
    remote, local, other = Recorder(), Recorder(), Recorder()
    pair.b.subscribe("t/**", remote)
    pair.a.subscribe("t/*/x", local)
    pair.b.subscribe("u/**", other)
    pair.settle()
    pair.a.put("t/1/x", b"one")
    pair.a.put("t/2/y", b"two")
    _fence(pair, pair.a, remote)
    assert [s for s in remote.snapshot() if s.key != "t/fence"] == [
        Sample("t/1/x", b"one"),
        Sample("t/2/y", b"two"),
    ]
    assert wait_until(lambda: local.snapshot() == [Sample("t/1/x", b"one")])
    assert other.snapshot() == []


def test_payload_bytes_are_preserved(pair):
    rec = Recorder()
    pair.b.subscribe("p/*", rec)
    pair.settle()
    big = bytes(range(256)) * 4096
    pair.a.put("p/empty", b"")
    pair.a.put("p/big", big)
    assert wait_until(lambda: len(rec.snapshot()) == 2)
    assert rec.snapshot() == [Sample("p/empty", b""), Sample("p/big", big)]


def test_undeclared_subscriber_gets_nothing(pair):
    gone, fence = Recorder(), Recorder()
    handle = pair.b.subscribe("t/gone", gone)
    pair.b.subscribe("t/fence", fence)
    pair.settle()
    handle.undeclare()
    handle.undeclare()
    pair.settle()
    pair.a.put("t/gone", b"x")
    _fence(pair, pair.a, fence)
    assert gone.snapshot() == []


def test_callback_exception_does_not_kill_subscriber(pair):
    rec = Recorder()

    def flaky(sample: Sample) -> None:
        rec(sample)
        if sample.payload == b"boom":
            raise RuntimeError("user bug")

    pair.b.subscribe("t/flaky", flaky)
    pair.settle()
    pair.a.put("t/flaky", b"boom")
    pair.a.put("t/flaky", b"after")
    assert wait_until(lambda: [s.payload for s in rec.snapshot()] == [b"boom", b"after"])


def test_callback_may_put_again(pair):
    rec = Recorder()

    def relay(sample: Sample) -> None:
        n = int(sample.payload)
        if n < 3:
            pair.b.put("t/relay", str(n + 1).encode())

    pair.b.subscribe("t/relay", relay)
    pair.a.subscribe("t/relay", rec)
    pair.settle()
    pair.a.put("t/relay", b"0")
    assert wait_until(lambda: sorted(s.payload for s in rec.snapshot()) == [b"0", b"1", b"2", b"3"])


def test_get_collects_replies_on_concrete_keys(pair):
    seen = Recorder()

    def status_a(key: str, payload: bytes) -> bytes:
        seen(key, payload)
        return b"A:" + payload

    pair.a.queryable("svc/a/status", status_a)
    pair.b.queryable("svc/b/status", lambda key, payload: b"B:" + payload)
    pair.b.queryable("svc/c/status", lambda key, payload: None)
    pair.settle()
    replies = pair.b.get("svc/*/status", b"hi", timeout_s=WAIT_S)
    assert sorted(replies, key=lambda s: s.key) == [
        Sample("svc/a/status", b"A:hi"),
        Sample("svc/b/status", b"B:hi"),
    ]
    assert seen.snapshot() == [("svc/a/status", b"hi")]
    assert pair.a.get("svc/a/status", timeout_s=WAIT_S) == [Sample("svc/a/status", b"A:")]


def test_wildcard_queryable_replies_on_the_query_key(pair):
    pair.a.queryable("map/**", lambda key, payload: key.encode())
    pair.settle()
    assert pair.b.get("map/r1/bt", timeout_s=WAIT_S) == [Sample("map/r1/bt", b"map/r1/bt")]


def test_two_queryables_on_one_key_both_reply(pair):
    pair.a.queryable("sim/join", lambda key, payload: b"a")
    pair.b.queryable("sim/join", lambda key, payload: b"b")
    pair.settle()
    replies = pair.b.get("sim/join", timeout_s=WAIT_S)
    assert sorted(s.payload for s in replies) == [b"a", b"b"]


def test_get_without_queryables_is_empty(pair):
    assert pair.b.get("nobody/**", timeout_s=0.5) == []


def test_failing_queryable_does_not_break_get(pair):
    def broken(key: str, payload: bytes) -> bytes:
        raise RuntimeError("user bug")

    pair.a.queryable("q/broken", broken)
    pair.a.queryable("q/fine", lambda key, payload: b"ok")
    pair.settle()
    assert pair.b.get("q/*", timeout_s=WAIT_S) == [Sample("q/fine", b"ok")]


def test_liveliness_appear_vanish_and_history(pair):
    early = pair.a.declare_liveliness("alive/early")
    pair.settle()
    rec = Recorder()
    pair.b.subscribe_liveliness("alive/**", rec)
    assert wait_until(lambda: ("alive/early", True) in rec.snapshot())
    late = pair.a.declare_liveliness("alive/late")
    assert wait_until(lambda: ("alive/late", True) in rec.snapshot())
    late.undeclare()
    assert wait_until(lambda: ("alive/late", False) in rec.snapshot())
    early.undeclare()
    assert wait_until(lambda: ("alive/early", False) in rec.snapshot())
    assert rec.snapshot() == [
        ("alive/early", True),
        ("alive/late", True),
        ("alive/late", False),
        ("alive/early", False),
    ]


def test_close_withdraws_tokens(pair):
    rec = Recorder()
    pair.b.subscribe_liveliness("alive/*", rec)
    pair.a.declare_liveliness("alive/a")
    assert wait_until(lambda: rec.snapshot() == [("alive/a", True)])
    pair.a.close()
    pair.a.close()
    assert wait_until(lambda: rec.snapshot() == [("alive/a", True), ("alive/a", False)])


def test_use_after_close_raises(pair):
    pair.a.close()
    with pytest.raises(BusClosedError):
        pair.a.put("t/x", b"")
    with pytest.raises(BusClosedError):
        pair.a.subscribe("t/x", Recorder())
    with pytest.raises(BusClosedError):
        pair.a.get("t/x")
    with pytest.raises(BusClosedError):
        pair.a.declare_liveliness("t/x")


@pytest.mark.parametrize("bad", ["", "a//b", "a/*", "a/**", "a/#"])
def test_put_needs_a_concrete_valid_key(pair, bad):
    with pytest.raises(KeyExprError):
        pair.a.put(bad, b"")


def test_subscribe_rejects_invalid_expression(pair):
    with pytest.raises(KeyExprError):
        pair.a.subscribe("a/**/*", Recorder())
