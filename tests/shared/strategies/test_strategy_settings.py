"""Every registered strategy and coordinator has a settings dataclass, and building one uses its settings."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shared.coordination.coordinator import COORDINATORS, Coordinator, make_coordinator
from shared.knowledge import WorldKnowledge
from shared.registry import SettingsKeyError
from shared.strategies import ExplorationStrategy, available_strategies, make_strategy, strategy_class
from shared.strategies.base import STRATEGIES, strategy_settings

EXPECTED_STRATEGIES = {"oens", "oens-independent", "burgard", "random-walk", "explore-lite", "oracle"}
EXPECTED_COORDINATORS = {"voronoi", "burgard"}


class NoWorld(WorldKnowledge):
    """A stand-in ground truth: the oracle only keeps it until it plans."""

    sensor = None  # type: ignore[assignment]
    floor_cell_m = 0.05

    def explorable_volume(self):
        raise NotImplementedError

    def reachable_floor(self, clearance_m: float):
        raise NotImplementedError

    def raycaster(self):
        raise NotImplementedError

    def memo(self, key, compute):
        raise NotImplementedError


def _runtime(name: str) -> dict:
    return {"knowledge": NoWorld()} if strategy_class(name).needs_world else {}


def test_the_expected_strategies_are_registered():
    names = available_strategies()
    assert names == sorted(names)
    assert set(names) >= EXPECTED_STRATEGIES


@pytest.mark.parametrize("name", sorted(EXPECTED_STRATEGIES))
def test_every_strategy_has_a_settings_dataclass_whose_defaults_construct(name):
    cls = strategy_class(name)
    assert issubclass(cls, ExplorationStrategy)
    assert cls.name == name
    assert dataclasses.is_dataclass(cls.Settings) and isinstance(cls.Settings, type)
    defaults = cls.Settings()
    assert strategy_settings(name) == defaults
    strategy = make_strategy(name, **_runtime(name))
    assert strategy.settings == defaults


def test_every_registered_strategy_has_settings():
    for name in available_strategies():  # also any strategy added later
        cls = strategy_class(name)
        assert dataclasses.is_dataclass(cls.Settings) and isinstance(cls.Settings, type), name
        cls.Settings()


@pytest.mark.parametrize("name", sorted(EXPECTED_STRATEGIES))
def test_every_strategys_coordinator_is_registered(name):
    coordinator = strategy_class(name).coordinator
    assert coordinator is None or coordinator in COORDINATORS.names()


def test_coordinators_of_the_strategies():
    assert strategy_class("oens").coordinator == "voronoi"
    assert strategy_class("burgard").coordinator == "burgard"
    for name in ("oens-independent", "random-walk", "explore-lite", "oracle"):
        assert strategy_class(name).coordinator is None, name


def test_oens_uses_its_settings():
    settings = strategy_settings(
        "oens", {"unknown_fraction": "0.7", "cluster_size_m": "0.3,0.3,0.3", "min_goal_distance_m": "0.5"}
    )
    s = make_strategy("oens", settings)
    assert s.settings is settings
    assert s.clusters.unknown_fraction == 0.7
    assert s.clusters.cluster_size_m == (0.3, 0.3, 0.3)
    assert s.min_goal_distance_m == 0.5


def test_oens_stale_filter_uses_its_settings():
    s = make_strategy("oens", strategy_settings("oens", {"stale_near_m": "0.75", "stale_after_s": "4"}))
    assert (s.stale.near_m, s.stale.stale_after_s) == (0.75, 4.0)


def test_oens_defaults():
    s = make_strategy("oens")
    assert s.clusters.unknown_fraction == 0.5
    assert s.clusters.cluster_size_m == (0.25, 0.25, 0.25)


def test_oens_refuses_a_bad_unknown_fraction():
    with pytest.raises(SettingsKeyError, match="unknown_fraction"):
        strategy_settings("oens", {"unknown_fraction": "2"})


def test_burgard_strategy_shares_the_oens_settings():
    s = make_strategy("burgard", strategy_settings("burgard", {"unknown_fraction": "0.6"}))
    assert s.clusters.unknown_fraction == 0.6


def test_random_walk_uses_its_settings():
    settings = strategy_settings("random-walk", {"budget_s": "12.5", "n_candidates": "3"})
    s = make_strategy("random-walk", settings)
    assert s.budget_s == 12.5
    assert s.n_candidates == 3


def test_explore_lite_uses_its_settings():
    s = make_strategy("explore-lite", strategy_settings("explore-lite", {"planner_frequency": "2"}))
    assert s.reconsider_period_s == pytest.approx(0.5)


def test_oracle_needs_a_knowledge_object():
    with pytest.raises(ValueError, match="ground truth"):
        make_strategy("oracle")
    with pytest.raises(ValueError, match="ground truth"):
        make_strategy("oracle", strategy_settings("oracle", {"spacing_m": "1.0"}))


def test_oracle_uses_its_settings():
    settings = strategy_settings("oracle", {"spacing_m": "1.0", "headings": "4"})
    s = make_strategy("oracle", settings, knowledge=NoWorld())
    assert (s.spacing_m, s.headings) == (1.0, 4)
    assert s.settings.goal_z_m == 0.3


def test_unknown_strategy_setting_is_refused():
    with pytest.raises(SettingsKeyError, match="unknown setting 'nope'"):
        strategy_settings("oens", {"nope": "1"})


def test_the_expected_coordinators_are_registered():
    assert set(COORDINATORS.names()) >= EXPECTED_COORDINATORS


@pytest.mark.parametrize("name", sorted(EXPECTED_COORDINATORS))
def test_every_coordinator_has_a_settings_dataclass_whose_defaults_construct(name):
    cls = COORDINATORS.get(name)
    assert issubclass(cls, Coordinator)
    assert dataclasses.is_dataclass(cls.Settings) and isinstance(cls.Settings, type)
    c = make_coordinator(name)
    assert c.settings == cls.Settings()


def test_every_registered_coordinator_has_settings():
    for name in COORDINATORS.names():
        cls = COORDINATORS.get(name)
        assert dataclasses.is_dataclass(cls.Settings) and isinstance(cls.Settings, type), name
        cls.Settings()


def test_make_coordinator_parses_overrides():
    c = make_coordinator("burgard", {"beta": "2"})
    assert c.beta == 2.0 and isinstance(c.beta, float)
    v = make_coordinator("voronoi", {"exclusive_m": "1.5", "keep_goals": "false"})
    assert v.exclusive_m == 1.5
    assert v.keep_goals is False


def test_make_coordinator_refuses_unknown_names_and_keys():
    with pytest.raises(KeyError, match="unknown coordinator 'nope'"):
        make_coordinator("nope")
    with pytest.raises(SettingsKeyError, match="burgard: unknown setting 'gamma'"):
        make_coordinator("burgard", {"gamma": "1"})


def test_a_coordinator_built_with_settings_assigns():
    c = make_coordinator("voronoi", {"min_goal_distance_m": "0"})
    goals = np.array([[1.0, 0.0, 0.3], [-1.0, 0.0, 0.3]])
    got = c.assign(goals, {"r1": (0.9, 0.0), "r2": (-0.9, 0.0)})
    np.testing.assert_allclose(got["r1"], goals[0])
    np.testing.assert_allclose(got["r2"], goals[1])


def test_registries_are_the_ones_the_helpers_use():
    assert STRATEGIES.names() == available_strategies()
