"""Checking the recording flags before a run starts (a bad path is an exit 2, not a traceback later)."""

from __future__ import annotations

import os
from pathlib import Path

from services.errors import CliError


def check_record_path(path: Path) -> Path:
    """Return ``path`` if a recording can be written there; raise CliError otherwise."""
    if path.is_dir():
        raise CliError(f"--record {path}: is a directory; give a file name such as run.mcap")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise CliError(f"--record {path}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise CliError(f"--record {path}: not writable")
    return path


def check_port(port: int, flag: str) -> int:
    """Return ``port`` if it is a TCP port number; raise CliError otherwise."""
    if not 0 < port <= 65535:
        raise CliError(f"{flag} out of range: {port}")
    return port
