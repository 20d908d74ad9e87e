"""`harness report --rows algo`: the summary table with one row per algorithm and a column per task, as a user
asks for it on the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.cli import main
from tests.test_report import MEDIUM, ULTRA, build_store


def test_report_rows_algo_puts_an_algorithm_on_each_row(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The transpose of the default table: the same cells (bold still per task, the failed seed's mark kept): the
    default table's cells, tests/golden/report_main.md."""
    monkeypatch.chdir(tmp_path)
    build_store(Path("runs/main"))
    assert main(["report", "runs/main", "--rows", "algo"]) == 0
    text = capsys.readouterr().out
    table = text[text.index("\n|") + 1 :].split("\n\n")[0].splitlines()  # the first table
    assert table[0] == f"| algo | {MEDIUM} | {ULTRA} |"
    assert table[2:] == [
        "| GCBC | 50.0 ± 10.0 | 10.0 ± 10.0 |",
        "| HIQL | **87.3 ± 10.0** | 35.0 ± 7.1 †1 |",
        "| RD-HRL | **90.0 ± 5.0** | **70.0 ± 10.0** |",
    ]
