"""Stored summaries that a refactoring must reproduce byte for byte (apart from wall time and the fields a
change adds): record them from a bench run, and check a later bench run against them.

    octofleet bench --suite thesis --runs 3 --out DIR
    python -m services.bench.golden record DIR FILE   # before the change
    python -m services.bench.golden check FILE DIR    # after it: exit 1 and the differences if any

``make golden`` runs the suite and the check against the stored copy in tests/services/bench/golden/.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# Fields that differ between identical runs (wall and CPU time), that the bench adds, or that a change added
# to the summary contract after the summaries were stored.
IGNORED_FIELDS = (
    "wall_s", "cpu_s", "table", "run_dir", "strategy_settings", "goals_dropped", "compute_charged",
    "merge", "collisions_robot_total", "collisions_world_total", "collisions_robot", "collisions_world",
)


def comparable(summary: dict) -> dict:
    """Return the summary without the fields that may differ between equal runs (in per_robot's rows too)."""
    out = {k: v for k, v in summary.items() if k not in IGNORED_FIELDS}
    if isinstance(out.get("per_robot"), list):
        out["per_robot"] = [
            {k: v for k, v in row.items() if k not in IGNORED_FIELDS} if isinstance(row, dict) else row
            for row in out["per_robot"]
        ]
    return out


def run_key(summary: dict) -> str:
    """Return the key of a run: world/strategy-Nr/seedK."""
    return f"{summary['world']}/{summary['strategy']}-{summary['robots']}r/seed{summary['seed']}"


def collect(bench_dir: Path) -> dict[str, dict]:
    """Return every run's comparable summary under a bench output folder, by run key."""
    out = {}
    for path in sorted(Path(bench_dir).glob("runs/**/summary.json")):
        summary = json.loads(path.read_text())
        out[run_key(summary)] = comparable(summary)
    return out


def differences(stored: dict[str, dict], fresh: dict[str, dict]) -> list[str]:
    """Return one line per run of ``stored`` that ``fresh`` lacks or reproduces differently."""
    lines = []
    for key, want in sorted(stored.items()):
        got = fresh.get(key)
        if got is None:
            lines.append(f"{key}: not run")
            continue
        want, got = comparable(want), comparable(got)  # a copy stored before a field was ignored holds it
        for field in sorted(set(want) | set(got)):
            if want.get(field) != got.get(field):
                lines.append(f"{key}: {field}: stored {want.get(field)!r}, now {got.get(field)!r}")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Record or check stored summaries; return 0 when they match, 1 when not, 2 for bad input."""
    p = argparse.ArgumentParser(prog="python -m services.bench.golden", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="store the summaries of a bench run")
    rec.add_argument("bench_dir", type=Path)
    rec.add_argument("file", type=Path)
    chk = sub.add_parser("check", help="compare a bench run with stored summaries")
    chk.add_argument("file", type=Path)
    chk.add_argument("bench_dir", type=Path)
    args = p.parse_args(argv)
    fresh = collect(args.bench_dir)
    if not fresh:
        print(f"golden: no runs/**/summary.json under {args.bench_dir}", file=sys.stderr)
        return 2
    if args.command == "record":
        args.file.parent.mkdir(parents=True, exist_ok=True)
        args.file.write_text(json.dumps(fresh, indent=1, sort_keys=True) + "\n")
        print(f"golden: stored {len(fresh)} summaries in {args.file}")
        return 0
    stored = json.loads(args.file.read_text())
    diffs = differences(stored, fresh)
    for line in diffs:
        print(line)
    print(f"golden: {len(stored) - len({d.split(':')[0] for d in diffs})} of {len(stored)} runs identical")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
