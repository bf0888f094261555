"""The layer contracts in pyproject.toml ([tool.importlinter]), as `make lint` runs them.

shared/ imports neither sim/ nor services/; sim/ imports shared/ only. Each test copies the packages and
pyproject.toml into tmp_path and runs lint-imports there, with the copy first on PYTHONPATH so that the
copy's packages are the ones analysed, never the work tree's (nor the editable install's).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("shared", "sim", "services")
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
# The head of each listed chain: "-   importer -> imported (l.N)".
CHAIN_HEAD = re.compile(r"^-\s+(\S+) -> (\S+)", re.MULTILINE)


def _copy_tree(dest: Path) -> Path:
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, dest / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")
    return dest


def _lint_imports(tree: Path) -> subprocess.CompletedProcess[str]:
    if not LINT_IMPORTS.exists():
        pytest.fail(f"{LINT_IMPORTS} is missing: install the dev extras (pip install -e '.[dev]')")
    env = {**os.environ, "PYTHONPATH": str(tree), "COLUMNS": "200", "NO_COLOR": "1"}
    return subprocess.run([str(LINT_IMPORTS), "--no-cache", "--no-logo"], cwd=tree, env=env,
                          capture_output=True, text=True, timeout=120)


def _plant(tree: Path, module: str, line: str) -> None:
    path = tree.joinpath(*module.split(".")).with_suffix(".py")
    assert path.is_file(), path
    path.write_text(path.read_text() + f"\n{line}\n")


@pytest.mark.parametrize(("importer", "contract"), [
    ("shared.geometry", "shared imports neither sim nor services"),
    ("sim.raycast", "sim imports shared only, never services"),
])
def test_an_upward_import_breaks_the_lint(tmp_path: Path, importer: str, contract: str) -> None:
    tree = _copy_tree(tmp_path)
    _plant(tree, importer, "import services.cli  # planted")
    out = _lint_imports(tree)
    report = out.stdout + out.stderr
    assert out.returncode != 0, report
    assert f"{contract} BROKEN" in report, report
    assert (importer, "services.cli") in CHAIN_HEAD.findall(report), report


def test_the_unmodified_tree_keeps_every_contract(tmp_path: Path) -> None:
    out = _lint_imports(_copy_tree(tmp_path))
    report = out.stdout + out.stderr
    assert out.returncode == 0, report
    assert "0 broken" in report, report
