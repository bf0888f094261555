"""``octofleet world``: validate, draw and list world files (format ``octofleet-world/1``)."""

from __future__ import annotations

import argparse

from services.errors import CliError
from services.worlds import load_world, shipped_world_names
from shared.world import World, WorldError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``world`` command and its ``validate``, ``show`` and ``list`` subcommands."""
    parser = subparsers.add_parser("world", help="validate, draw and list world files")
    sub = parser.add_subparsers(dest="world_command", required=True)
    validate = sub.add_parser("validate", help="check a world file against the format")
    validate.add_argument("world", help="a shipped world's name or a path to a world file")
    validate.set_defaults(func=_validate)
    show = sub.add_parser("show", help="draw a world from above into a PNG")
    show.add_argument("world", help="a shipped world's name or a path to a world file")
    show.add_argument("--png", required=True, help="output PNG path")
    show.set_defaults(func=_show)
    listing = sub.add_parser("list", help="print the shipped worlds' names")
    listing.set_defaults(func=_list)


def _load(name_or_path: str) -> World:
    """Load a world, turning a WorldError into a CliError."""
    try:
        return load_world(name_or_path)
    except WorldError as err:
        raise CliError(str(err)) from err


def _validate(args: argparse.Namespace) -> int:
    """Print ``ok: <name> (<n> obstacles, <k> starts)`` for a valid world."""
    world = _load(args.world)
    print(f"ok: {world.name} ({len(world.obstacles)} obstacles, {len(world.starts)} starts)")
    return 0


def _show(args: argparse.Namespace) -> int:
    """Draw the world into the PNG named by ``--png``."""
    from sim.world_png import draw_world_png

    world = _load(args.world)
    try:
        out = draw_world_png(world, args.png)
    except OSError as err:
        raise CliError(f"cannot write {args.png}: {err}") from err
    print(f"wrote {out}")
    return 0


def _list(args: argparse.Namespace) -> int:
    """Print the shipped world names, one a line."""
    for name in shipped_world_names():
        print(name)
    return 0
