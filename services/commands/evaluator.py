"""``octofleet evaluator``: the process that scores the fleet live against the world's ground truth."""

from __future__ import annotations

import argparse

from services.evaluator.settings import EvaluatorSettings
from services.process import (
    add_bus_flags,
    add_settings_flags,
    bus_settings,
    check_fleet,
    check_world,
    load_settings,
    setup_logging,
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``evaluator`` command."""
    p = sub.add_parser("evaluator", help="the evaluator: live measures from the sim's truth and the clouds")
    add_bus_flags(p)
    add_settings_flags(p, EvaluatorSettings)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the flags and run the evaluator process."""
    from services.evaluator.main import EvaluatorProcessConfig, main

    settings = load_settings(EvaluatorSettings, args)
    check_fleet(settings.fleet)
    check_world(settings.world)
    config = EvaluatorProcessConfig(settings, bus_settings(args))
    setup_logging()
    return main(config)
