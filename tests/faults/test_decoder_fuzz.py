"""Hypothesis fuzz of the decoders where the services use them (reliability fault 5).

tests/shared/messages/ fuzzes ``Message.decode`` alone (arbitrary bytes, mutated and structurally
altered valid payloads). Here the same kinds of payloads go through the services' ingress on a running
in-memory fleet: on every subscribed key, each subscriber either handles the message or counts one reject,
never both and never neither, nothing raises (no callback error, no exception out of a step), and the
fleet goes on. The decoders outside shared.messages are fuzzed too: the dashboard's map2d reply and the
sim's ``sim/join`` queryable."""

from __future__ import annotations

import msgpack
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from services.dashboard.fleet_view import FleetView, Map2D
from shared.bus.keys import key_kind, robot_name_from_key
from shared.bus.memory import InMemoryNetwork
from shared.messages import JoinRequest, MessageError

from .test_malformed_input import KEYS, K, World
from .test_malformed_input import world as world  # noqa: F401  (the module fixture)

FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
KEY_LIST = sorted(KEYS)


@st.composite
def _mutated(draw, valid: bytes) -> bytes:
    data = bytearray(valid)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "truncate", "insert", "delete"]))
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[pos] ^= draw(st.integers(1, 255))
        elif op == "truncate":
            del data[pos:]
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        elif data:
            del data[pos : pos + draw(st.integers(1, 8))]
    return bytes(data)


_leaf = (st.none() | st.booleans() | st.integers(-(2**63), 2**64 - 1)
         | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20) | st.binary(max_size=32))
_values = st.recursive(_leaf, lambda inner: st.lists(inner, max_size=4)
                       | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)


@st.composite
def _structured(draw, valid: bytes) -> bytes:
    obj = msgpack.unpackb(valid, raw=False)
    for name in draw(st.lists(st.sampled_from(sorted(obj)), min_size=1, max_size=2)):
        obj[name] = draw(_values)
    return msgpack.packb(obj, use_bin_type=True)


@st.composite
def _key_and_payload(draw, world_valid: dict[str, bytes]) -> tuple[str, bytes]:
    key = draw(st.sampled_from(KEY_LIST))
    valid = world_valid[key]
    payload = draw(st.one_of(st.binary(max_size=256), _mutated(valid), _structured(valid)))
    return key, payload


def _speaks_for_another(key: str, msg) -> bool:
    """Return True when a decodable message names another robot than its key does."""
    keyed, named = robot_name_from_key(key), getattr(msg, "robot", None)
    return keyed is not None and named is not None and keyed != named


def test_fuzz_every_subscribed_key_through_the_services(world: World) -> None:  # noqa: F811
    network = world.fleet.ep.sim.shell.bus.network

    @FUZZ
    @given(case=_key_and_payload(world.valid))
    def run(case: tuple[str, bytes]) -> None:
        key, payload = case
        cls, names = KEYS[key]
        try:
            msg = cls.decode(payload)
        except MessageError:
            msg = None
        before = {n: (world.subs[n].rejects.total, len(world.subs[n].handled)) for n in names}
        world.put(key, payload)  # raises if a service's step raises
        for n in names:
            rejected = world.subs[n].rejects.total - before[n][0]
            new = world.subs[n].handled[before[n][1]:]
            if msg is None:
                assert rejected == 1, f"{n} counted a bad payload on {key} {rejected} times"
            elif _speaks_for_another(key, msg):  # a robot speaks only for itself: refused, counted once
                assert rejected == 1 and not any(m == msg for m in new), f"{n} took {key} for another robot"
            else:  # valid: handled (it may still be refused later, e.g. an unknown robot: counted once)
                assert any(m == msg for m in new), f"{n} dropped a valid message on {key}"
                assert rejected <= 1
        assert not network.callback_errors

    run()
    seq = world.fleet.ep.server.seq
    world.fleet.step_for(3.0)
    assert world.fleet.ep.server.seq > seq, "the server stopped publishing goals after the fuzz"


@FUZZ
@given(reply=st.one_of(st.binary(max_size=128), _values.map(lambda v: msgpack.packb(v, use_bin_type=True)),
                       st.fixed_dictionaries({"v": st.just(1), "shape": _values, "cells": _values,
                                              "res": _values, "origin": _values})
                       .map(lambda v: msgpack.packb(v, use_bin_type=True))))
def test_fuzz_the_dashboards_map2d_decoder(reply: bytes) -> None:
    net = InMemoryNetwork()
    server, dash = net.endpoint("server"), net.endpoint("dashboard")
    server.queryable(f"{K.prefix}/server/map2d", lambda key, payload: reply)
    view = FleetView(dash, "episode")
    try:
        before = view.rejects.total
        out = view.map2d()
        assert isinstance(out, Map2D) or (out is None and view.rejects.total == before + 1)
    finally:
        view.close()
        dash.close()
        server.close()


def test_fuzz_the_sim_join_queryable(world: World) -> None:  # noqa: F811
    sim = world.subs["sim"]
    kind = key_kind(K.sim_join)

    @FUZZ
    @given(payload=st.one_of(st.binary(max_size=64), _mutated(JoinRequest("r1").encode())))
    def run(payload: bytes) -> None:
        before = sim.rejects.snapshot().get(kind, {})
        replies = world.attacker.get(K.sim_join, payload)
        try:
            JoinRequest.decode(payload)
            ok = True
        except MessageError:
            ok = False
        after = sim.rejects.snapshot().get(kind, {})
        assert (len(replies) == 1) == ok
        assert sum(after.values()) - sum(before.values()) == (0 if ok else 1)

    run()
