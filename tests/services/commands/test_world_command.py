"""``octofleet world``: validate, show and list, in-process and once as a real console command."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from services.cli import EXIT_BAD_INPUT, main
from services.worlds import shipped_world_names, shipped_worlds_dir

BAD_WORLD = """\
format: octofleet-world/1
name: broken
arena: {min: [-1.0, -1.0], max: [1.0, 1.0]}
evaluation: {min: [-1.0, -1.0, 0.0], max: [1.0, 1.0, 0.5]}
obstacles:
  - {shape: cylinder, center: [0.0, 0.0, 0.3], radius: -0.2, height: 0.6}
starts:
  - [0.5, 0.5, 0]
"""


@pytest.fixture
def bad_world(tmp_path: Path) -> Path:
    """Return the path of a world file whose first obstacle has a negative radius."""
    path = tmp_path / "broken.yaml"
    path.write_text(BAD_WORLD, encoding="utf-8")
    return path


def test_validate_shipped_world(capsys: pytest.CaptureFixture[str]) -> None:
    """A good world prints its summary and exits 0."""
    assert main(["world", "validate", "thesis-single"]) == 0
    assert capsys.readouterr().out.strip() == "ok: thesis-single (8 obstacles, 3 starts)"


def test_validate_by_path(capsys: pytest.CaptureFixture[str]) -> None:
    """A world can be named by its file path."""
    path = shipped_worlds_dir() / "example-format.yaml"
    assert main(["world", "validate", str(path)]) == 0
    assert capsys.readouterr().out.strip() == "ok: example-format (3 obstacles, 2 starts)"


def test_validate_bad_world_exits_2(bad_world: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad world exits 2 and prints the file, key path and fault on stderr."""
    assert main(["world", "validate", str(bad_world)]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.out == ""
    assert f"{bad_world}: obstacles[0].radius: must be > 0" in captured.err


def test_validate_missing_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A missing file exits 2 with a clear message."""
    missing = tmp_path / "absent.yaml"
    assert main(["world", "validate", str(missing)]) == EXIT_BAD_INPUT
    assert f"{missing}: no such file" in capsys.readouterr().err


def test_list_prints_shipped_worlds(capsys: pytest.CaptureFixture[str]) -> None:
    """``world list`` prints every shipped world, one a line."""
    assert main(["world", "list"]) == 0
    assert capsys.readouterr().out.split() == shipped_world_names()


def test_show_writes_png(tmp_path: Path) -> None:
    """``world show --png`` writes a non-empty PNG."""
    out = tmp_path / "office.png"
    assert main(["world", "show", "office", "--png", str(out)]) == 0
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000


def test_show_bad_world_exits_2(bad_world: Path, tmp_path: Path) -> None:
    """``world show`` on a bad world exits 2 and writes nothing."""
    out = tmp_path / "x.png"
    assert main(["world", "show", str(bad_world), "--png", str(out)]) == EXIT_BAD_INPUT
    assert not out.exists()


def test_show_unwritable_png_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An output path in a missing directory exits 2."""
    out = tmp_path / "no-such-dir" / "x.png"
    assert main(["world", "show", "thesis-single", "--png", str(out)]) == EXIT_BAD_INPUT
    assert "cannot write" in capsys.readouterr().err


def test_world_needs_a_subcommand() -> None:
    """``octofleet world`` alone is a usage error (argparse exits 2)."""
    with pytest.raises(SystemExit) as caught:
        main(["world"])
    assert caught.value.code == 2


def _run_console(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the installed ``octofleet`` script (next to this Python) with ``args``."""
    octofleet = Path(sys.executable).parent / "octofleet"
    return subprocess.run([str(octofleet), *args], capture_output=True, text=True, timeout=120, check=False)


def test_console_command_exit_codes(bad_world: Path) -> None:
    """The installed ``octofleet`` script exits 0 on a good world and 2 on a bad one."""
    good = _run_console("world", "validate", "thesis-multi")
    assert good.returncode == 0 and good.stdout.startswith("ok: thesis-multi")
    bad = _run_console("world", "validate", str(bad_world))
    assert bad.returncode == EXIT_BAD_INPUT and "obstacles[0].radius" in bad.stderr
