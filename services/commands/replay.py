"""``octofleet replay FILE.mcap``: put a recording back on a Zenoh bus, with the dashboard on it."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from services.errors import CliError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``replay`` command."""
    p = sub.add_parser("replay", help="replay an MCAP recording onto a Zenoh bus, with the dashboard")
    p.add_argument("recording", type=Path, metavar="FILE.mcap", help="a recording made with run/up --record")
    p.add_argument("--rtf", type=float, default=1.0,
                   help="recorded sim seconds per wall second (default 1; 0 = as fast as possible)")
    p.add_argument("--no-dashboard", action="store_true", help="do not start the dashboard")
    p.add_argument("--dashboard-port", type=int, default=8000, help="dashboard HTTP port (default 8000)")
    p.add_argument("--evaluator", action="store_true",
                   help="start an evaluator on the replayed bus (instead of replaying the recorded metrics)")
    p.add_argument("--exit-when-done", action="store_true",
                   help="exit once the recording is played (default: hold until Ctrl-C)")
    p.set_defaults(func=replay_command)


def replay_command(args: argparse.Namespace) -> int:
    """Check the flags and the recording, then replay it."""
    from services.process import setup_logging
    from services.recording.mcap_file import RecordingError, RecordingReader
    from services.recording.replay import ReplayConfig, main

    if not (math.isfinite(args.rtf) and args.rtf >= 0):
        raise CliError(f"--rtf must be >= 0, got {args.rtf}")
    if not 0 < args.dashboard_port <= 65535:
        raise CliError(f"--dashboard-port out of range: {args.dashboard_port}")
    try:
        rec = RecordingReader(args.recording)
    except RecordingError as exc:
        raise CliError(str(exc)) from None
    setup_logging()
    return main(ReplayConfig(args.recording, rtf=args.rtf, dashboard=not args.no_dashboard,
                             dashboard_port=args.dashboard_port, evaluator=args.evaluator,
                             exit_when_done=args.exit_when_done), rec)
