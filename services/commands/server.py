"""``octofleet server``: the coordination server process."""

from __future__ import annotations

import argparse

from services.errors import CliError
from services.process import (
    add_bus_flags,
    add_settings_flags,
    bus_settings,
    check_fleet,
    check_world,
    load_settings,
    setup_logging,
)
from services.server.settings import ServerSettings
from services.strategy_settings import (
    check_coordinator_settings,
    check_strategy_settings,
    overrides_from_args,
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``server`` command."""
    p = sub.add_parser("server", help="the coordination server: merged map, goals, boundary")
    add_bus_flags(p)
    add_settings_flags(p, ServerSettings, skip=("coordinator_settings", "strategy_settings"))
    p.add_argument("--strategy-set", action="append", default=[], metavar="[coordinator.]KEY=VALUE",
                   help="set a coordinator setting (coordinator.KEY), or one of --strategy's; repeatable")
    p.add_argument("--world", default=None,
                   help="a world name or path: its evaluation box is the area unless --area-min/max are set")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the flags and run the server process."""
    from services.server.main import ServerProcessConfig, main

    overrides = overrides_from_args(args)
    own = {"coordinator_settings": overrides.coordinator or None,
           "strategy_settings": overrides.strategy or None}
    settings = load_settings(ServerSettings, args, **own)
    if overrides.strategy and settings.strategy is None:
        raise CliError(f"strategy keys {sorted(overrides.strategy)} need --strategy (or coordinator.KEY)")
    check_fleet(settings.fleet)
    check_coordinator_settings(settings.coordinator, settings.coordinator_settings)
    if settings.strategy is not None:
        check_strategy_settings(settings.strategy, settings.strategy_settings)
    if args.world is not None and not {"area_min", "area_max"} & settings.model_fields_set:
        ev = check_world(args.world).evaluation
        area = {"area_min": ev.lo, "area_max": ev.hi}
        settings = load_settings(ServerSettings, args, **own, **area)
    config = ServerProcessConfig(settings, bus_settings(args))
    setup_logging()
    return main(config)
