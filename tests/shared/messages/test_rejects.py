"""Reject counting: ``decode_or_count`` returns None and counts by key kind and reason, logging once each."""

from __future__ import annotations

import logging

from shared.bus.base import Sample
from shared.messages import RejectCounter, StateMsg, decode_or_count

from .samples import SAMPLES, pack


def test_reject_counter_and_decode_or_count(caplog):
    counter = RejectCounter()
    good = Sample("octofleet/f/robot/r1/state", SAMPLES[7].encode())
    assert decode_or_count(StateMsg, good, counter) == SAMPLES[7]
    with caplog.at_level(logging.WARNING, logger="shared.messages"):
        for name in ("r1", "r2", "r3"):
            assert (
                decode_or_count(StateMsg, Sample(f"octofleet/f/robot/{name}/state", b"\xc1"), counter) is None
            )
        assert decode_or_count(StateMsg, Sample("octofleet/f/robot/r1/state", pack([])), counter) is None
    assert counter.snapshot() == {
        "octofleet/*/robot/*/state": {"not a map": 1, "not msgpack (or truncated)": 3},
    }
    assert counter.total == 4
    assert len([r for r in caplog.records if "rejected message" in r.message]) == 2
