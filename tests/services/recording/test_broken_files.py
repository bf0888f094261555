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


@pytest.mark.parametrize("command", [["score"], REPLAY])
@pytest.mark.parametrize("which", ["half", "random", "missing"])
def test_a_bad_recording_exits_2_naming_the_file(broken, command: list[str], which: str) -> None:
    path = broken[which]
    proc = subprocess.run([OCTOFLEET, command[0], str(path), *command[1:]], capture_output=True, text=True,
                          timeout=120)
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("pybullet build time")]
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stdout == ""
    reason = {"half": "truncated", "random": "not a valid MCAP", "missing": "no such file"}[which]
    assert reason in lines[0]


@pytest.mark.parametrize("flags", [["--rtf", "-1"], ["--rtf", "nan"], ["--dashboard-port", "70000"]])
def test_bad_replay_flags_exit_2(recorded_runs, flags: list[str]) -> None:
    proc = subprocess.run([OCTOFLEET, "replay", str(recorded_runs["single"].path), *flags],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-2000:]


def test_bad_record_paths_exit_2(tmp_path: Path) -> None:
    for target in (tmp_path, tmp_path / "no" / "dir" / "x.mcap"):
        for cmd in (["run", "--world", "thesis-single", "--max-sim-s", "1"],
                    ["up", "--world", "thesis-single", "--robots", "1", "--no-dashboard"]):
            proc = subprocess.run([OCTOFLEET, *cmd, "--record", str(target)], capture_output=True, text=True,
                                  timeout=120)
            assert proc.returncode == 2 and str(target) in proc.stderr and "Traceback" not in proc.stderr
    proc = subprocess.run([OCTOFLEET, "up", "--world", "thesis-single", "--foxglove-port", "0"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--foxglove-port" in proc.stderr
