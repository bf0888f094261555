"""A broken, truncated, random or missing .mcap: ``score`` and ``replay`` print one line naming the file and
exit 2, never a traceback; bad replay flags too."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

OCTOFLEET = str(Path(sys.executable).with_name("octofleet"))


@pytest.fixture(scope="module")
def broken(recorded_runs, tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("broken")
    data = recorded_runs["single"].path.read_bytes()
    files = {"half": d / "half.mcap", "random": d / "random.mcap", "missing": d / "missing.mcap"}
    files["half"].write_bytes(data[: len(data) // 2])
    files["random"].write_bytes(os.urandom(len(data) // 4))
    return files


REPLAY = ["replay", "--no-dashboard", "--exit-when-done", "--rtf", "0"]
# One case per command runs as a real process (its whole stderr, the console script's exit code); the
# others call services.cli.main in-process, where a traceback would fail the test as an exception.
IN_A_PROCESS = "half"


def _octofleet(argv: list[str], capsys: pytest.CaptureFixture[str], process: bool) -> tuple[int, str, str]:
    """Run ``octofleet argv`` as a process or in-process; return (exit code, stdout, stderr)."""
    if process:
        proc = subprocess.run([OCTOFLEET, *argv], capture_output=True, text=True, timeout=120)
        return proc.returncode, proc.stdout, proc.stderr
    from services.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("command", [["score"], REPLAY])
@pytest.mark.parametrize("which", ["half", "random", "missing"])
def test_a_bad_recording_exits_2_naming_the_file(broken, command: list[str], which: str, capsys) -> None:
    path = broken[which]
    code, out, err = _octofleet([command[0], str(path), *command[1:]], capsys, which == IN_A_PROCESS)
    lines = [line for line in err.splitlines() if not line.startswith("pybullet build time")]
    assert code == 2, err[-2000:]
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in err, err
    assert out == ""
    reason = {"half": "truncated", "random": "not a valid MCAP", "missing": "no such file"}[which]
    assert reason in lines[0]


@pytest.mark.parametrize("flags", [["--rtf", "-1"], ["--rtf", "nan"], ["--dashboard-port", "70000"]])
def test_bad_replay_flags_exit_2(recorded_runs, flags: list[str], capsys) -> None:
    code, _, err = _octofleet(["replay", str(recorded_runs["single"].path), *flags], capsys,
                              process=flags[0] == "--rtf" and flags[1] == "-1")
    assert code == 2 and "Traceback" not in err, err[-2000:]


def test_bad_record_paths_exit_2(tmp_path: Path, capsys) -> None:
    for target in (tmp_path, tmp_path / "no" / "dir" / "x.mcap"):
        for cmd in (["run", "--world", "thesis-single", "--max-sim-s", "1"],
                    ["up", "--world", "thesis-single", "--robots", "1", "--no-dashboard"]):
            # up as a process: if the check were lost, an in-process up would start a fleet in the test
            code, _, err = _octofleet([*cmd, "--record", str(target)], capsys, process=cmd[0] == "up")
            assert code == 2 and str(target) in err and "Traceback" not in err
    code, _, err = _octofleet(["up", "--world", "thesis-single", "--foxglove-port", "0"], capsys, True)
    assert code == 2 and "--foxglove-port" in err
