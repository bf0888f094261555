"""``octofleet bench``: argument errors exit 2, and a tiny suite run writes report.md, CSVs and PNGs."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from services.cli import EXIT_BAD_INPUT, main


@pytest.mark.parametrize(
    "argv",
    [
        ["bench"],
        ["bench", "sim", "--suite", "thesis"],
        ["bench", "--suite", "thesis", "--world", "thesis-single", "--out", "x"],
        ["bench", "--suite", "thesis", "--runs", "0", "--out", "x"],
        ["bench", "--suite", "thesis", "--workers", "0", "--out", "x"],
        ["bench", "--suite", "thesis", "--max-sim-s", "0", "--out", "x"],
        ["bench", "--suite", "thesis"],
        ["bench", "--world", "no-such-world", "--out", "x"],
        ["bench", "--world", "thesis-single", "--strategies", "oens,nope", "--out", "x"],
        ["bench", "--world", "thesis-single", "--robots", "9", "--out", "x"],
        ["bench", "--world", "thesis-single", "--robots", "one", "--out", "x"],
    ],
)
def test_bad_arguments_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """Bad input prints one error line on stderr and exits 2, before running anything."""
    assert main(argv) == EXIT_BAD_INPUT
    assert capsys.readouterr().err.startswith("octofleet: error:")


@pytest.mark.parametrize("argv", [["bench", "fly"], ["bench", "--suite", "none"], ["bench", "--runs", "two"]])
def test_argparse_errors_exit_2(argv: list[str]) -> None:
    """Unknown targets, suites and non-numbers are argparse errors: exit 2."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == EXIT_BAD_INPUT


def test_tiny_suite_writes_report_csv_and_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One short run per system: report.md with the table, runs.csv with a row per run, the figures."""
    out = tmp_path / "bench"
    out.mkdir()
    (out / "FINDINGS.md").write_text("# hand-written\n")
    argv = ["bench", "--world", "thesis-single", "--strategies", "explore-lite", "--runs", "1"]
    argv += ["--max-sim-s", "4", "--workers", "2", "--no-progress", "--out", str(out)]
    assert main(argv) == 0
    assert "report:" in capsys.readouterr().out
    report = (out / "report.md").read_text()
    assert "explore-lite (1 robot)" in report and "oracle (1 robot)" in report
    assert "Time / oracle time" in report
    assert "Time to 95 % explored (s)" in report
    assert "[FINDINGS.md](FINDINGS.md)" in report  # the hand-written analysis beside it is linked
    with (out / "runs.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert sorted(r["strategy"] for r in rows) == ["explore-lite", "oracle"]
    assert (out / "cells.csv").stat().st_size > 0
    for kind in ("fastest", "highest_ep"):
        png = out / f"fig_thesis-single_{kind}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
