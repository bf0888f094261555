"""The README's example strategy file, written into shared/strategies of a copy of the package tree, is
found by the registry with no other edit, takes its settings by key, and drives a robot in an episode."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = re.compile(r"<!-- example-strategy -->\n```python\n(.*?)```\n<!-- /example-strategy -->", re.S)
RUN_TIMEOUT_S = 300
ROOM_YAML = """\
format: octofleet-world/1
name: example-room
arena: {min: [0.0, 0.0], max: [3.0, 3.0]}
evaluation: {min: [0.2, 0.2, 0.0], max: [2.8, 2.8, 0.5]}
obstacles:
  - {shape: box, center: [1.9, 1.9, 0.2], size: [0.4, 0.4, 0.4]}
starts:
  - [0.6, 0.6, 30]
"""


def example_source() -> str:
    """Return the example strategy file as the README shows it."""
    match = EXAMPLE.search((ROOT / "README.md").read_text())
    assert match, "README lost its example strategy block"
    return match.group(1)


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    """Return a copy of the packages with the README's file added as shared/strategies/farthest_first.py."""
    root = tmp_path_factory.mktemp("tree")
    for pkg in ("shared", "sim", "services"):
        # __pycache__ too (copy2 keeps the sources' times): numba's compiled kernels are found again rather
        # than compiled anew for the copy, most of this file's time before
        shutil.copytree(ROOT / pkg, root / pkg)
    (root / "shared" / "strategies" / "farthest_first.py").write_text(example_source())
    (root / "room.yaml").write_text(ROOM_YAML)
    return root


def _octofleet(tree: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "services.cli", *args],
        cwd=tree, capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())},
    )


def test_the_example_is_one_file_that_the_registry_finds(tree):
    out = _octofleet(tree, "run", "--world", "nope", "--strategy", "farthest-first")
    assert "farthest-first" not in out.stderr  # the world is refused, not the strategy
    code = (
        "from shared.strategies import available_strategies, make_strategy, strategy_class;"
        "from shared.strategies.base import STRATEGIES;"
        "print(available_strategies());"
        "s = make_strategy('farthest-first', STRATEGIES.settings('farthest-first', {'max_goals': '2'}));"
        "print(s.settings.max_goals)"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=tree, capture_output=True, text=True,
                         timeout=RUN_TIMEOUT_S, env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr
    names, max_goals = res.stdout.split("\n")[:2]
    assert "'farthest-first'" in names and max_goals == "2"


@pytest.mark.slow
def test_the_example_drives_a_robot(tree):
    out = _octofleet(tree, "run", "--world", "room.yaml", "--strategy", "farthest-first", "--seed", "1",
                     "--max-sim-s", "15", "--strategy-set", "max_goals=2")
    assert out.returncode == 0, out.stderr[-2000:]
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary["strategy"] == "farthest-first"
    assert summary["strategy_settings"]["settings"] == {"max_goals": 2, "unknown_fraction": 0.5}
    assert summary["path_length_total_m"] > 0.5  # it chose goals and the robot drove to them
    bad = _octofleet(tree, "run", "--world", "room.yaml", "--strategy", "farthest-first",
                     "--strategy-set", "max_goal=2")
    assert bad.returncode == 2 and "max_goal" in bad.stderr
