"""Errors shared by the command line and the process shells."""

from __future__ import annotations

EXIT_BAD_INPUT = 2


class CliError(Exception):
    """Bad input from the user: printed as one line on stderr, exit code 2."""
