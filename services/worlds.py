"""World files: the shipped worlds by name (shared/worlds/*.yaml, package data) and any world file by path,
read and handed to ``shared.world.parse_world`` (the format: docs/world-format.md). Reading files is I/O, so
it lives here and not in shared/."""

from __future__ import annotations

from pathlib import Path

import shared.worlds
from shared.world import World, WorldError, parse_world


def shipped_worlds_dir() -> Path:
    """Return the directory holding the shipped worlds."""
    return Path(shared.worlds.__file__).parent


def shipped_world_names() -> list[str]:
    """Return the names of the shipped worlds, sorted."""
    return sorted(path.stem for path in shipped_worlds_dir().glob("*.yaml"))


def _resolve(name_or_path: str) -> Path:
    """Return the file for a shipped world name or a path."""
    if "/" not in name_or_path and name_or_path in shipped_world_names():
        return shipped_worlds_dir() / f"{name_or_path}.yaml"
    return Path(name_or_path)


def load_world(name_or_path: str) -> World:
    """Load and validate a shipped world by name, or any world file by path."""
    path = _resolve(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        shipped = ", ".join(shipped_world_names())
        raise WorldError(
            str(path), "", f"no such file, and no shipped world has that name ({shipped})"
        ) from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldError(str(path), "", f"cannot read the file: {exc}") from exc
    return parse_world(text, str(path))
