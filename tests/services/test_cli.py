"""The ``octofleet`` command as users meet it: the top-level help, and no PyBullet banner on stderr."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from services.cli import DESCRIPTION, build_parser

REPO = Path(__file__).resolve().parents[2]
TIMEOUT_S = 120
BANNER = "pybullet build time"


def _octofleet(*args: str, cache: Path) -> subprocess.CompletedProcess:
    """Run the installed console script (``python -m services.cli`` if there is none)."""
    script = Path(sys.executable).with_name("octofleet")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "services.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=TIMEOUT_S, cwd=REPO,
                          env={**os.environ, "OCTOFLEET_CACHE": str(cache)})


def test_help_describes_octofleet_for_users(tmp_path) -> None:
    out = _octofleet("--help", cache=tmp_path)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "OctoFleet explores unknown worlds with a fleet of robots." in text
    assert "main commands:" in text
    for where in ("README.md", "docs/fleet.md", "docs/world-format.md"):
        assert where in text
    # The developer note stays in the source; the old cut-off docstring is gone.
    assert "services/commands" not in text and "``" not in text and "and exposes" not in text
    # The paragraphs keep their lines (no re-wrapping into one block), and fit a terminal.
    assert "\nmain commands:\n  run --world office --robots 2\n" in text
    assert max(len(line) for line in DESCRIPTION.splitlines()) <= 79


@pytest.mark.parametrize(
    "example",
    [
        "run --world office --robots 2",
        "up --world thesis-multi --robots 3",
        "world list",
        "world validate FILE",
        "world show WORLD --png OUT.png",
        "bench --suite thesis",
        "deploy credentials --robots 3 --out deploy/secrets",
    ],
)
def test_every_command_line_in_the_help_is_a_real_one(example: str) -> None:
    assert example in DESCRIPTION
    args = build_parser().parse_args(example.split())
    assert callable(args.func)


@pytest.mark.parametrize(
    ("args", "code"),
    [(("world", "list"), 0), (("run", "--world", "no-such-world"), 2)],
    ids=["world-list", "run-bad-world"],
)
def test_no_pybullet_banner_on_stderr(tmp_path, args: tuple[str, ...], code: int) -> None:
    out = _octofleet(*args, cache=tmp_path)
    assert out.returncode == code, out.stderr
    assert BANNER not in out.stderr and BANNER not in out.stdout, out.stderr
    if code == 2:  # bad input: exactly one line on stderr
        assert out.stderr.splitlines() == [out.stderr.strip()] and out.stderr.startswith("octofleet: error: ")
    else:
        assert out.stderr == ""
        assert "office" in out.stdout.split()
