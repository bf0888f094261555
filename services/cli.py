"""The ``octofleet`` console command. Each subcommand lives in ``services/commands/<name>.py`` and exposes
``register(subparsers)``; adding a command means adding a file there and naming it in COMMANDS."""

from __future__ import annotations

import argparse
import importlib
import sys

from services.errors import EXIT_BAD_INPUT, CliError

# Command modules, in help order. Each module's register() adds its subparser(s).
COMMANDS = [
    "world", "run", "bench", "up", "sim", "server", "robot", "evaluator", "health", "serve", "dashboard",
    "score", "replay",
]

__all__ = ["EXIT_BAD_INPUT", "CliError", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """Return the full argument parser, with every available command module registered."""
    parser = argparse.ArgumentParser(prog="octofleet", description=__doc__.splitlines()[0])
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
