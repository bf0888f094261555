"""InMemoryBus specifics: determinism, re-entrancy, link filter and partitions."""

from __future__ import annotations

import pytest

from shared.bus.base import Sample
from shared.bus.memory import InMemoryBus, InMemoryNetwork


@pytest.fixture
def net() -> InMemoryNetwork:
    return InMemoryNetwork()


def test_delivery_is_inline_and_in_declaration_order(net):
    a, b, c = net.endpoint("a"), net.endpoint("b"), net.endpoint("c")
    order: list[str] = []
    c.subscribe("k/**", lambda s: order.append("c1"))
    a.subscribe("k/x", lambda s: order.append("a"))
    b.subscribe("k/*", lambda s: order.append("b"))
    c.subscribe("k/x", lambda s: order.append("c2"))
    a.put("k/x", b"")
    assert order == ["c1", "a", "b", "c2"]


def test_reentrant_put_is_depth_first(net):
    a = net.endpoint("a")
    order: list[str] = []

    def first(s: Sample) -> None:
        order.append(f"first:{s.key}")
        if s.key == "k/1":
            a.put("k/2", b"")

    a.subscribe("k/*", first)
    a.subscribe("k/*", lambda s: order.append(f"second:{s.key}"))
    a.put("k/1", b"")
    assert order == ["first:k/1", "first:k/2", "second:k/2", "second:k/1"]


def test_subscribe_and_undeclare_inside_callback(net):
    a = net.endpoint("a")
    got: list[str] = []
    handles = []

    def once(s: Sample) -> None:
        got.append("once")
        handles[0].undeclare()
        a.subscribe("k", lambda s: got.append("new"))

    handles.append(a.subscribe("k", once))
    a.put("k", b"")
    a.put("k", b"")
    assert got == ["once", "new"]


def test_liveliness_changes_inside_callbacks_keep_order(net):
    a = net.endpoint("a")
    events: list[tuple[str, bool]] = []
    tokens = {}

    def watcher(key: str, alive: bool) -> None:
        events.append((key, alive))
        if key == "t/1" and alive:
            tokens["t2"].undeclare()

    tokens["t1"] = a.declare_liveliness("t/1")
    tokens["t2"] = a.declare_liveliness("t/2")
    a.subscribe_liveliness("t/*", watcher)
    assert events == [("t/1", True), ("t/2", True), ("t/2", False)]


def test_duplicate_tokens_on_one_key_vanish_with_the_last(net):
    a, b = net.endpoint("a"), net.endpoint("b")
    events: list[tuple[str, bool]] = []
    b.subscribe_liveliness("alive/**", lambda k, v: events.append((k, v)))
    t1 = a.declare_liveliness("alive/x")
    t2 = b.declare_liveliness("alive/x")
    t1.undeclare()
    assert events == [("alive/x", True)]
    t2.undeclare()
    assert events == [("alive/x", True), ("alive/x", False)]


def test_callback_errors_are_recorded_not_raised(net):
    a = net.endpoint("a")

    def bad(s: Sample) -> None:
        raise ValueError("nope")

    a.subscribe("k", bad)
    a.put("k", b"")
    assert [(k, type(e)) for k, e in net.callback_errors] == [("k", ValueError)]


def test_link_filter_drops_samples_and_queries(net):
    a, b = net.endpoint("a"), net.endpoint("b")
    got: list[Sample] = []
    b.subscribe("**", got.append)
    a.queryable("q", lambda k, p: b"r")
    net.set_link_filter(lambda src, dst, key: not key.startswith("drop"))
    a.put("drop/me", b"")
    a.put("keep/me", b"")
    assert [s.key for s in got] == ["keep/me"]
    assert b.get("q") == [Sample("q", b"r")]
    net.set_link_filter(lambda src, dst, key: not (src == "b" and dst == "a"))
    assert b.get("q") == []
    assert a.get("q") == [Sample("q", b"r")]


def test_partition_hides_tokens_and_heal_restores_them(net):
    a, b, c = net.endpoint("a"), net.endpoint("b"), net.endpoint("c")
    events: list[tuple[str, bool]] = []
    got: list[str] = []
    a.subscribe_liveliness("alive/*", lambda k, v: events.append((k, v)))
    a.subscribe("data", lambda s: got.append(s.payload.decode()))
    b.declare_liveliness("alive/b")
    c.declare_liveliness("alive/c")
    net.partition(["a", "b"], ["c"])
    assert events == [("alive/b", True), ("alive/c", True), ("alive/c", False)]
    b.put("data", b"b")
    c.put("data", b"c")
    assert got == ["b"]
    net.heal()
    assert events[-1] == ("alive/c", True)
    c.put("data", b"c")
    assert got == ["b", "c"]


def test_endpoint_not_in_any_group_is_isolated(net):
    a, b = net.endpoint("a"), net.endpoint("b")
    got: list[Sample] = []
    a.subscribe("k", got.append)
    net.partition(["b"])
    b.put("k", b"")
    a.put("k", b"")
    assert len(got) == 1


def test_endpoint_names_unique_and_released(net):
    a = net.endpoint("a")
    with pytest.raises(ValueError):
        net.endpoint("a")
    assert net.endpoints == ["a"]
    a.close()
    assert net.endpoints == []
    assert InMemoryBus(net, "a").session_id == "a"
    assert InMemoryBus().session_id == "ep1"


def test_context_manager_closes(net):
    events: list[tuple[str, bool]] = []
    observer = net.endpoint("o")
    observer.subscribe_liveliness("**", lambda k, v: events.append((k, v)))
    with net.endpoint("x") as bus:
        bus.declare_liveliness("alive/x")
    assert events == [("alive/x", True), ("alive/x", False)]
    assert bus.closed
