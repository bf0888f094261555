"""The suites' systems: the thesis tables with tour beside the thesis's strategies, and the other worlds'
comparisons with every fleet strategy and explore-lite for the one-robot floor."""

from __future__ import annotations

from services.bench.suite import CHARGED_SUFFIX, all_systems, thesis_systems


def _keys(systems) -> set[tuple[str, str, int, str]]:
    return {(s.table, s.world, s.robots, s.strategy) for s in systems}


def test_the_thesis_suite_runs_tour_alone_both_ways_and_in_fleets_of_two_and_three():
    keys = _keys(thesis_systems())
    assert ("5.1", "thesis-single", 1, "tour") in keys
    assert ("5.1", "thesis-single", 1, "tour" + CHARGED_SUFFIX) in keys
    assert {("5.2", "thesis-multi", n, "tour") for n in (2, 3)} <= keys
    assert {("5.2", "thesis-multi", n, s) for s in ("oens", "burgard") for n in (2, 3)} <= keys
    assert ("5.2", "thesis-multi", 1, "tour") not in keys


def test_the_all_suite_compares_tour_with_the_baselines_on_the_other_worlds():
    keys = _keys(all_systems(["office"], {"office": 3, "thesis-multi": 3}))
    assert {("office", "office", n, "tour") for n in (1, 2, 3)} <= keys
    assert {("office", "office", n, s) for s in ("oens", "burgard") for n in (2, 3)} <= keys
    assert ("office", "office", 1, "explore-lite") in keys and ("office", "office", 1, "oracle") in keys
    assert ("office", "office", 1, "burgard") not in keys  # a one-robot burgard is oens
