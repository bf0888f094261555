"""Strategy and coordinator settings from the command line (``--strategy-set key=value``, repeatable) and a
settings file (``--strategy-settings FILE``, YAML or JSON), checked against the registered dataclasses.

A key names a field of the strategy's settings; ``coordinator.<key>`` names one of the server coordinator's.
In a file, coordinator keys sit under a ``coordinator:`` mapping. Flags win over the file. An unknown key
or a bad value is a CliError (exit 2) that names it.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from services.errors import CliError
from shared.coordination.coordinator import COORDINATORS
from shared.registry import Registry, SettingsKeyError, settings_dict
from shared.settings import SettingsError, read_settings_file
from shared.strategies.base import STRATEGIES

COORDINATOR_PREFIX = "coordinator."
COORDINATOR_SECTION = "coordinator"


@dataclass(frozen=True)
class StrategyOverrides:
    """Overrides of a strategy's settings and of its coordinator's, key -> value."""

    strategy: dict[str, Any] = field(default_factory=dict)
    coordinator: dict[str, Any] = field(default_factory=dict)

    def as_flags(self) -> list[str]:
        """Return the ``--strategy-set`` flags that give these overrides to a child process."""
        out = []
        for key, value in self.strategy.items():
            out += ["--strategy-set", f"{key}={_flag_value(value)}"]
        for key, value in self.coordinator.items():
            out += ["--strategy-set", f"{COORDINATOR_PREFIX}{key}={_flag_value(value)}"]
        return out


def add_strategy_settings_flags(p: argparse.ArgumentParser) -> None:
    """Add ``--strategy-set`` and ``--strategy-settings`` to a command."""
    p.add_argument("--strategy-set", action="append", default=[], metavar="KEY=VALUE",
                   help="set a strategy setting (coordinator.KEY for the server's coordinator); repeatable")
    p.add_argument("--strategy-settings", type=Path, default=None, metavar="FILE",
                   help="a YAML/JSON file of strategy settings (coordinator keys under 'coordinator:')")


def overrides_from_args(args: argparse.Namespace) -> StrategyOverrides:
    """Return the overrides of the file, then the flags; raise CliError for a malformed one."""
    strategy: dict[str, Any] = {}
    coordinator: dict[str, Any] = {}
    if getattr(args, "strategy_settings", None) is not None:
        strategy, coordinator = _read_file(args.strategy_settings)
    for item in getattr(args, "strategy_set", None) or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise CliError(f"--strategy-set takes KEY=VALUE, got {item!r}")
        if key.startswith(COORDINATOR_PREFIX):
            coordinator[key[len(COORDINATOR_PREFIX):]] = value
        else:
            strategy[key] = value
    return StrategyOverrides(strategy, coordinator)


def effective_settings(
    strategy: str, overrides: StrategyOverrides, with_coordinator: bool = True
) -> dict[str, Any]:
    """Return the settings a run uses (the summary's ``strategy_settings``); the coordinator's are null when
    the run has no server (``with_coordinator`` False, e.g. one robot). Raise CliError for a bad key."""
    coordinator = STRATEGIES.get(strategy).coordinator
    if coordinator is None and overrides.coordinator:
        keys = sorted(overrides.coordinator)
        raise CliError(f"strategy {strategy!r} runs no coordinator; cannot set coordinator keys {keys}")
    try:
        s = settings_dict(STRATEGIES.settings(strategy, overrides.strategy))
        c = None if coordinator is None else COORDINATORS.settings(coordinator, overrides.coordinator)
    except SettingsKeyError as exc:
        raise CliError(str(exc)) from None
    if c is None or not with_coordinator:
        return {"strategy": strategy, "settings": s, "coordinator": None, "coordinator_settings": None}
    out = {"strategy": strategy, "settings": s, "coordinator": coordinator}
    return out | {"coordinator_settings": settings_dict(c)}


def check_coordinator_settings(coordinator: str, overrides: dict[str, Any]) -> None:
    """Raise CliError unless ``coordinator`` is known and takes ``overrides``."""
    _check_settings(COORDINATORS, coordinator, overrides)


def check_strategy_settings(strategy: str, overrides: dict[str, Any]) -> None:
    """Raise CliError unless ``strategy`` is known and takes ``overrides``."""
    _check_settings(STRATEGIES, strategy, overrides)


def _check_settings(registry: Registry, name: str, overrides: dict[str, Any]) -> None:
    """Raise CliError unless ``registry`` knows ``name`` and its settings take ``overrides``."""
    try:
        registry.settings(name, overrides)
    except KeyError as exc:
        raise CliError(str(exc).strip("'\"")) from None


def _read_file(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return (strategy, coordinator) overrides from a settings file."""
    try:
        data = read_settings_file(path, "strategy settings")
    except SettingsError as exc:
        raise CliError(str(exc)) from None
    coordinator = data.pop(COORDINATOR_SECTION, None) or {}
    if not isinstance(coordinator, dict):
        raise CliError(f"{path}: '{COORDINATOR_SECTION}' must be a mapping of keys to values")
    return {str(k): v for k, v in data.items()}, {str(k): v for k, v in coordinator.items()}


def _flag_value(value: Any) -> str:
    """Return a setting's value as ``--strategy-set`` text (sequences comma-separated)."""
    if isinstance(value, list | tuple):
        return ",".join(str(v) for v in value)
    return str(value)
