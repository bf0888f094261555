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
from services.strategy_settings import check_coordinator_settings, overrides_from_args


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``server`` command."""
    p = sub.add_parser("server", help="the coordination server: merged map, goals, boundary")
    add_bus_flags(p)
    add_settings_flags(p, ServerSettings, skip=("coordinator_settings",))
    p.add_argument("--strategy-set", action="append", default=[], metavar="coordinator.KEY=VALUE",
                   help="set a coordinator setting; repeatable")
    p.add_argument("--world", default=None,
                   help="a world name or path: its evaluation box is the area unless --area-min/max are set")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the flags and run the server process."""
    from services.server.main import ServerProcessConfig, main

    overrides = overrides_from_args(args)
    if overrides.strategy:
        raise CliError(f"the server takes coordinator.KEY settings only, got {sorted(overrides.strategy)}")
    settings = load_settings(ServerSettings, args, coordinator_settings=overrides.coordinator or None)
    check_fleet(settings.fleet)
    check_coordinator_settings(settings.coordinator, settings.coordinator_settings)
    if args.world is not None and not {"area_min", "area_max"} & settings.model_fields_set:
        ev = check_world(args.world).evaluation
        own = overrides.coordinator or None
        area = {"area_min": ev.lo, "area_max": ev.hi}
        settings = load_settings(ServerSettings, args, coordinator_settings=own, **area)
    config = ServerProcessConfig(settings, bus_settings(args))
    setup_logging()
    return main(config)
