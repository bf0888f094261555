"""The ``octofleet`` console command: its users' description is DESCRIPTION (``octofleet --help``)."""

# For developers: each subcommand lives in ``services/commands/<name>.py`` and exposes
# ``register(subparsers)``; adding a command means adding a file there and naming it in COMMANDS.

from __future__ import annotations

import argparse
import importlib
import sys

from services.errors import EXIT_BAD_INPUT, CliError

# Command modules, in help order. Each module's register() adds its subparser(s).
COMMANDS = [
    "world", "run", "bench", "up", "sim", "server", "robot", "evaluator", "health", "serve", "dashboard",
    "score", "replay", "deploy",
]

__all__ = ["DESCRIPTION", "EXIT_BAD_INPUT", "CliError", "build_parser", "main"]

DESCRIPTION = """\
OctoFleet explores unknown worlds with a fleet of robots. Each robot builds a
3D map (OctoMap) and picks its own goals; a server merges the maps and shares
the goals out (Ratnayake's two-stage exploration). Robots and sensors are
simulated in PyBullet, and the fleet runs as Zenoh services with an operator
dashboard in the browser.

main commands:
  run --world office --robots 2
      one deterministic episode in one process; prints its summary (explored
      percentage, time, path lengths) as JSON
  up --world thesis-multi --robots 3
      the fleet as processes, with the dashboard; Ctrl-C stops it
  world list | world validate FILE | world show WORLD --png OUT.png
      the shipped worlds; check a world file; draw a world from above
  bench --suite thesis
      the thesis experiments (Tables 5.1-5.3)
  deploy credentials --robots 3 --out deploy/secrets
      logins and access rules for the containers' secure router

Every command has its own --help (octofleet run --help). Read more in the
repository: README.md (the commands), docs/fleet.md (the fleet as processes
and containers), docs/world-format.md (writing a world file)."""


def build_parser() -> argparse.ArgumentParser:
    """Return the full argument parser, with every available command module registered."""
    parser = argparse.ArgumentParser(
        prog="octofleet", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"services.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"services.commands.{name}":
                continue  # command not built yet
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run the chosen command; return its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f"octofleet: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    # Run as ``python -m services.cli``: delegate to the imported module so that commands raising
    # ``services.cli.CliError`` are caught by the same class.
    from services.cli import main as imported_main

    sys.exit(imported_main())
