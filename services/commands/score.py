"""``octofleet score FILE.mcap``: recompute a run's summary from its recording (the last stdout line)."""

from __future__ import annotations

import argparse
import json

from services.errors import CliError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``score`` command."""
    p = sub.add_parser("score", help="recompute a run's summary from its MCAP recording")
    p.add_argument("recording", metavar="FILE.mcap", help="a recording made with run/up --record")
    p.set_defaults(func=score_command)


def score_command(args: argparse.Namespace) -> int:
    """Score the recording and print the summary as ``run`` printed it."""
    from services.recording.mcap_file import RecordingError
    from services.recording.score import score_recording

    try:
        summary = score_recording(args.recording)
    except RecordingError as exc:
        raise CliError(str(exc)) from None
    print(json.dumps(summary, sort_keys=False), flush=True)
    return 0
