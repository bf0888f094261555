"""Strategy and coordinator settings from flags and files (services/strategy_settings.py)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from services.errors import CliError
from services.strategy_settings import (
    StrategyOverrides,
    add_strategy_settings_flags,
    check_coordinator_settings,
    effective_settings,
    overrides_from_args,
)


def _parse(argv: list[str]) -> StrategyOverrides:
    p = argparse.ArgumentParser()
    add_strategy_settings_flags(p)
    return overrides_from_args(p.parse_args(argv))


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# -- overrides_from_args -----------------------------------------------------------------------------


def test_no_flags_give_no_overrides():
    assert _parse([]) == StrategyOverrides()
    assert overrides_from_args(argparse.Namespace()) == StrategyOverrides()  # a command without the flags


def test_flags_split_coordinator_keys():
    got = _parse(
        [
            "--strategy-set", "unknown_fraction=0.7",
            "--strategy-set", "coordinator.exclusive_m=1.5",
            "--strategy-set", "cluster_size_m=0.3,0.3,0.3",
            "--strategy-set", "coordinator.keep_goals=false",
        ]
    )
    assert got.strategy == {"unknown_fraction": "0.7", "cluster_size_m": "0.3,0.3,0.3"}
    assert got.coordinator == {"exclusive_m": "1.5", "keep_goals": "false"}


def test_a_value_may_hold_equals_signs_and_be_empty():
    got = _parse(["--strategy-set", "label=a=b", "--strategy-set", " spaced =x", "--strategy-set", "empty="])
    assert got.strategy == {"label": "a=b", "spaced": "x", "empty": ""}


def test_a_later_flag_wins_over_an_earlier_one():
    got = _parse(["--strategy-set", "unknown_fraction=0.6", "--strategy-set", "unknown_fraction=0.8"])
    assert got.strategy == {"unknown_fraction": "0.8"}


@pytest.mark.parametrize("item", ["foo", "=1", " =1", ""])
def test_a_malformed_flag_is_a_cli_error(item):
    with pytest.raises(CliError, match="--strategy-set takes KEY=VALUE"):
        _parse(["--strategy-set", item])


def test_a_yaml_file(tmp_path):
    path = _write(
        tmp_path,
        "s.yaml",
        "unknown_fraction: 0.7\ncluster_size_m: [0.3, 0.3, 0.3]\ncoordinator:\n  exclusive_m: 1.5\n",
    )
    got = _parse(["--strategy-settings", str(path)])
    assert got.strategy == {"unknown_fraction": 0.7, "cluster_size_m": [0.3, 0.3, 0.3]}
    assert got.coordinator == {"exclusive_m": 1.5}


def test_flags_win_over_the_file(tmp_path):
    text = "unknown_fraction: 0.7\nmin_goal_distance_m: 0.4\ncoordinator:\n  exclusive_m: 1.5\n"
    path = _write(tmp_path, "s.yaml", text)
    got = _parse(
        [
            "--strategy-set", "unknown_fraction=0.9",
            "--strategy-settings", str(path),  # the order on the command line does not matter
            "--strategy-set", "coordinator.exclusive_m=2.5",
        ]
    )
    assert got.strategy == {"unknown_fraction": "0.9", "min_goal_distance_m": 0.4}
    assert got.coordinator == {"exclusive_m": "2.5"}


def test_a_json_file(tmp_path):
    data = {"unknown_fraction": 0.6, "coordinator": {"keep_goals": False}}
    path = _write(tmp_path, "s.json", json.dumps(data))
    got = _parse(["--strategy-settings", str(path)])
    assert got.strategy == {"unknown_fraction": 0.6}
    assert got.coordinator == {"keep_goals": False}


def test_an_empty_file_and_an_empty_coordinator_section(tmp_path):
    assert _parse(["--strategy-settings", str(_write(tmp_path, "e.yaml", ""))]) == StrategyOverrides()
    got = _parse(["--strategy-settings", str(_write(tmp_path, "c.yaml", "coordinator:\nbudget_s: 5\n"))])
    assert got == StrategyOverrides({"budget_s": 5}, {})


def test_file_keys_become_strings(tmp_path):
    got = _parse(["--strategy-settings", str(_write(tmp_path, "k.yaml", "1: 2\ncoordinator:\n  3: 4\n"))])
    assert got.strategy == {"1": 2} and got.coordinator == {"3": 4}


@pytest.mark.parametrize(
    ("name", "text", "needle"),
    [
        ("list.yaml", "- 1\n- 2\n", "must be a mapping"),
        ("scalar.yaml", "7\n", "must be a mapping"),
        ("list.json", "[1, 2]", "must be a mapping"),
        ("coord.yaml", "coordinator: 3\n", "'coordinator' must be a mapping"),
        ("coordlist.yaml", "coordinator: [a, b]\n", "'coordinator' must be a mapping"),
        ("bad.yaml", "a: [1, 2\n", "not valid YAML"),
        ("bad.json", "{'a': 1}", "not valid JSON"),
    ],
)
def test_a_bad_file_is_a_cli_error_naming_it(tmp_path, name, text, needle):
    path = _write(tmp_path, name, text)
    with pytest.raises(CliError) as err:
        _parse(["--strategy-settings", str(path)])
    message = str(err.value)
    assert str(path) in message
    assert needle in message


def test_a_missing_file_is_a_cli_error_naming_it(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(CliError) as err:
        _parse(["--strategy-settings", str(path)])
    assert str(path) in str(err.value)
    assert "cannot read strategy settings" in str(err.value)


def test_a_folder_is_a_cli_error(tmp_path):
    with pytest.raises(CliError, match="cannot read"):
        _parse(["--strategy-settings", str(tmp_path)])


# -- effective_settings ------------------------------------------------------------------------------


def test_effective_settings_of_a_coordinated_strategy():
    got = effective_settings("oens", StrategyOverrides({"unknown_fraction": "0.7"}, {"exclusive_m": "1.5"}))
    assert set(got) == {"strategy", "settings", "coordinator", "coordinator_settings"}
    assert got["strategy"] == "oens"
    assert got["settings"]["unknown_fraction"] == 0.7
    assert got["settings"]["cluster_size_m"] == [0.25, 0.25, 0.25]  # JSON-able: a list
    assert got["coordinator"] == "voronoi"
    assert got["coordinator_settings"]["exclusive_m"] == 1.5
    assert got["coordinator_settings"]["keep_goals"] is True
    assert json.loads(json.dumps(got)) == got


def test_effective_settings_without_the_coordinator():
    got = effective_settings("oens", StrategyOverrides({}, {"exclusive_m": "1.5"}), with_coordinator=False)
    assert set(got) == {"strategy", "settings", "coordinator", "coordinator_settings"}
    assert got["coordinator"] is None and got["coordinator_settings"] is None
    assert got["settings"]["unknown_fraction"] == 0.5


def test_coordinator_keys_are_checked_even_without_the_coordinator():
    with pytest.raises(CliError, match="voronoi: unknown setting 'nope'"):
        effective_settings("oens", StrategyOverrides({}, {"nope": "1"}), with_coordinator=False)


def test_effective_settings_of_a_strategy_without_a_coordinator():
    got = effective_settings("random-walk", StrategyOverrides({"budget_s": "60"}))
    assert got == {
        "strategy": "random-walk",
        "settings": {"budget_s": 60.0, "n_candidates": 8},
        "coordinator": None,
        "coordinator_settings": None,
    }


def test_coordinator_keys_for_a_strategy_without_a_coordinator_are_refused():
    with pytest.raises(CliError, match="'explore-lite' runs no coordinator.*'x'"):
        effective_settings("explore-lite", StrategyOverrides({}, {"x": "1"}))
    with pytest.raises(CliError, match="runs no coordinator"):
        effective_settings("explore-lite", StrategyOverrides({}, {"x": "1"}), with_coordinator=False)


def test_burgard_uses_its_own_coordinator():
    got = effective_settings("burgard", StrategyOverrides({}, {"beta": "2"}))
    assert got["coordinator"] == "burgard"
    assert got["coordinator_settings"]["beta"] == 2.0


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (StrategyOverrides({"nope": "1"}), "oens: unknown setting 'nope'; known: "),
        (StrategyOverrides({"unknown_fraction": "2"}), "oens: unknown_fraction must be in (0, 1]"),
        (StrategyOverrides({"unknown_fraction": "abc"}), "oens: setting 'unknown_fraction': "),
        (StrategyOverrides({}, {"exclusive": "1"}), "voronoi: unknown setting 'exclusive'; known: "),
        (StrategyOverrides({}, {"keep_goals": "maybe"}), "voronoi: setting 'keep_goals': not a boolean"),
    ],
)
def test_a_bad_key_or_value_is_a_cli_error_naming_it(overrides, message):
    with pytest.raises(CliError) as err:
        effective_settings("oens", overrides)
    assert str(err.value).startswith(message)  # one clean line, not a KeyError repr
    assert "\n" not in str(err.value)


def test_effective_settings_from_a_file_with_lists(tmp_path):
    path = _write(tmp_path, "s.yaml", "cluster_size_m: [0.5, 0.5, 0.25]\n")
    got = effective_settings("oens", _parse(["--strategy-settings", str(path)]))
    assert got["settings"]["cluster_size_m"] == [0.5, 0.5, 0.25]


# -- check_coordinator_settings ----------------------------------------------------------------------


def test_check_coordinator_settings():
    check_coordinator_settings("voronoi", {"exclusive_m": "1.5"})
    with pytest.raises(CliError) as err:
        check_coordinator_settings("voronoi", {"nope": "1"})
    assert str(err.value).startswith("voronoi: unknown setting 'nope'")
    with pytest.raises(CliError) as err:
        check_coordinator_settings("nobody", {})
    assert str(err.value).startswith("unknown coordinator 'nobody'")


# -- StrategyOverrides.as_flags ----------------------------------------------------------------------


def test_as_flags():
    o = StrategyOverrides({"cluster_size_m": (0.3, 0.3, 0.3), "unknown_fraction": 0.7}, {"exclusive_m": 1.5})
    assert o.as_flags() == [
        "--strategy-set", "cluster_size_m=0.3,0.3,0.3",
        "--strategy-set", "unknown_fraction=0.7",
        "--strategy-set", "coordinator.exclusive_m=1.5",
    ]
    assert StrategyOverrides().as_flags() == []


def test_as_flags_round_trips_through_overrides_from_args(tmp_path):
    path = _write(
        tmp_path,
        "s.yaml",
        "cluster_size_m: [0.3, 0.3, 0.5]\nunknown_fraction: 0.7\ncoordinator:\n  exclusive_m: 1.5\n"
        "  keep_goals: false\n",
    )
    original = _parse(["--strategy-settings", str(path), "--strategy-set", "stale_after_s=9"])
    again = _parse(original.as_flags())
    assert again.strategy == {
        "cluster_size_m": "0.3,0.3,0.5", "unknown_fraction": "0.7", "stale_after_s": "9"
    }
    assert again.coordinator == {"exclusive_m": "1.5", "keep_goals": "False"}
    assert effective_settings("oens", again) == effective_settings("oens", original)
    assert _parse(again.as_flags()) == again
