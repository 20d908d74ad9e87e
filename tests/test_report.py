"""harness.report: the paper's bolding rule, golden Markdown/LaTeX, incomplete cells, statistics, plots."""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from harness import report
from harness.errors import HarnessError
from harness.registry import papers
from harness.report import ReportOptions
from harness.results import Cell, ResultsStore, Row, load_failures, load_results
from tests.helpers import harness

GOLDEN = Path(__file__).parent / "golden"
MEDIUM, ULTRA = "pointmaze-medium-navigate", "pointmaze-ultra-stitch"
# Final scores per (task, algo), seeds 0, 1, 2; None = the seed failed (after one partial evaluation).
# medium: HIQL's mean 87.3 is exactly 0.97 x RD-HRL's 90.0 (bold); ultra: HIQL seed 2 failed.
SCORES: dict[tuple[str, str], list[float | None]] = {
    (MEDIUM, "gcbc"): [40.0, 50.0, 60.0],
    (MEDIUM, "hiql"): [77.3, 87.3, 97.3],
    (MEDIUM, "rdhrl"): [85.0, 90.0, 95.0],
    (ULTRA, "gcbc"): [0.0, 10.0, 20.0],
    (ULTRA, "hiql"): [30.0, 40.0, None],
    (ULTRA, "rdhrl"): [60.0, 70.0, 80.0],
}


def build_store(
    root: Path, scores: dict[tuple[str, str], list[float | None]] = SCORES, suite: str = "pointmaze"
) -> Path:
    """A run dir: per cell an evaluation at step 500 (half the final score) and the final one at 1000."""
    store = ResultsStore(root)
    store.write_manifest({"command": "harness run (test)"})
    for (task, algo), values in scores.items():
        for seed, value in enumerate(values):
            cell = Cell(suite, task, algo, seed, "smoke")
            if value is None:
                store.write_row(Row(cell, 500, 99.0, False))  # a partial evaluation that must never count
                store.mark_failed(cell, "loss became NaN", {"step": 600, "attempt": 1})
                continue
            store.write_row(Row(cell, 500, value / 2, False))
            store.write_row(Row(cell, 1000, value, True))
            store.mark_done(cell, {})
    return root


@pytest.fixture
def run_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)  # relative run dir, so the caption (and the golden files) name "runs/main"
    return build_store(Path("runs/main"))


def scores_of(run: Path, mode: str = "final") -> pd.DataFrame:
    return report.final_scores(load_results([run]), mode)


# ------------------------------------------------------------------------------------------------- bold


def test_bold_mask_follows_the_papers_rule() -> None:
    means = pd.DataFrame(
        {
            "a": [100.0, 50.0, -10.0, 0.0, np.nan, np.nan, 5.0],
            "b": [97.0, 50.0, -10.3, 0.0, 80.0, np.nan, -1.0],
            "c": [96.99, 10.0, -10.31, 0.0, 77.6, np.nan, 4.85],
        },
        index=["boundary", "ties", "negative", "zeros", "nan cell", "all nan", "mixed sign"],
    )
    expected = pd.DataFrame(
        {
            "a": [True, True, True, True, False, False, True],
            "b": [True, True, True, True, True, False, False],
            "c": [False, False, False, True, True, False, True],
        },
        index=means.index,
    )
    pd.testing.assert_frame_equal(report.bold_mask(means), expected)


# ----------------------------------------------------------------------------------------------- golden


def test_markdown_and_latex_match_golden(run_dir: Path) -> None:
    markdown = report.render_report([run_dir], ReportOptions(stats=False))
    latex = report.render_report([run_dir], ReportOptions(fmt="latex", stats=False))
    assert markdown == (GOLDEN / "report_main.md").read_text()
    assert latex == (GOLDEN / "report_main.tex").read_text()


def test_failed_seed_is_excluded_and_marked(run_dir: Path) -> None:
    table = report.summary_table(scores_of(run_dir), failures=load_failures([run_dir]))
    assert table.loc[ULTRA, ("n", "hiql")] == 2 and table.loc[ULTRA, ("n_failed", "hiql")] == 1
    assert table.loc[ULTRA, ("mean", "hiql")] == 35.0  # the failed seed's 99.0 is not averaged in
    assert table.loc[MEDIUM, ("std", "rdhrl")] == pytest.approx(5.0)  # sample std, ddof=1
    assert "35.0 ± 7.1 †1" in report.to_markdown(table, "caption")


def test_missing_and_unfinished_seeds_are_marked(tmp_path: Path) -> None:
    run = build_store(tmp_path / "run", {(MEDIUM, "gcbc"): [40.0, 50.0], (MEDIUM, "hiql"): [80.0, 90.0, 70.0]})
    store = ResultsStore(run)
    store.write_row(Row(Cell("pointmaze", MEDIUM, "rdhrl", 0, "smoke"), 500, 60.0, False))  # still running
    table = report.summary_table(scores_of(run))
    assert table.loc[MEDIUM, ("n", "gcbc")] == 2 and table.loc[MEDIUM, ("n_expected", "gcbc")] == 3
    markdown = report.to_markdown(table, "caption")
    assert "45.0 ± 7.1 †1" in markdown and "†1: n=2/3 seeds, 1 not run" in markdown
    assert "60.0 †2" in markdown and "†2: n=1/3 seeds, 2 not run, 1 unfinished" in markdown
    assert "†3" not in markdown and "**80.0 ± 10.0** |" in markdown  # complete: unmarked
    five = report.summary_table(scores_of(run), expected_seeds=5)
    assert "n=3/5 seeds, 2 not run" in report.to_markdown(five, "caption")


def test_final_and_best_modes(run_dir: Path) -> None:
    rows = load_results([run_dir])
    final, best = report.final_scores(rows, "final"), report.final_scores(rows, "best")
    assert len(final) == len(best) == 18
    hiql = final[(final["task"] == MEDIUM) & (final["algo"] == "hiql")]
    assert list(hiql["score"]) == [77.3, 87.3, 97.3] and set(hiql["step"]) == {1000}
    failed = best[(best["task"] == ULTRA) & (best["algo"] == "hiql") & (best["seed"] == 2)]
    assert failed["score"].item() == 99.0 and not failed["finished"].item()
    with pytest.raises(HarnessError, match="unknown mode"):
        report.final_scores(rows, "last")


def test_mean_mode_is_each_runs_mean_over_its_evaluations(run_dir: Path) -> None:
    """--mode mean: the learning curve's normalised area; every row of a cell counts, its step is the last."""
    mean = report.final_scores(load_results([run_dir]), "mean")
    rdhrl = mean[(mean["task"] == MEDIUM) & (mean["algo"] == "rdhrl")]
    assert list(rdhrl["score"]) == pytest.approx([63.75, 67.5, 71.25]) and set(rdhrl["step"]) == {1000}
    failed = mean[(mean["task"] == ULTRA) & (mean["algo"] == "hiql") & (mean["seed"] == 2)]
    assert failed["score"].item() == 99.0 and not failed["finished"].item()
    text = report.render_report([run_dir], ReportOptions(mode="mean", stats=False))
    assert "Score = mean over each run's evaluations" in text and "**67.5 ± 3.8** |" in text


def test_rows_axis_algo_is_the_transpose(run_dir: Path) -> None:
    scores, failures = scores_of(run_dir), load_failures([run_dir])
    by_task = report.summary_table(scores, failures=failures)
    by_algo = report.summary_table(scores, "algo", "task", failures=failures)
    assert list(by_algo.index) == ["gcbc", "hiql", "rdhrl"]
    assert by_algo.loc["hiql", ("mean", ULTRA)] == by_task.loc[ULTRA, ("mean", "hiql")]
    markdown = report.to_markdown(by_algo, "caption")
    assert "| HIQL | **87.3 ± 10.0** | 35.0 ± 7.1 †1 |" in markdown  # bold still per task


# -------------------------------------------------------------------------------------------- reference


def test_reference_json_transcribes_the_paper() -> None:
    ref = papers()["rdhrl"].reference  # registered through the entry-point group harness.papers
    assert ref["source"] == "RD-HRL paper, Table 1 / Table 2 / Table 6 / Table 7 / Table 8 / Table 10"
    tables = ref["tables"]
    assert tables["table1"]["scores"]["HIQL"]["antmaze-medium-diverse"] == {"mean": 86.8, "std": 4.6}
    assert tables["table1"]["scores"]["V-ADT"]["antmaze-ultra-diverse"] is None  # "-" in the paper
    assert tables["table1"]["scores"]["DiffuserLite"]["CALVIN"] == {"mean": 52.1, "std": 11.0}
    assert tables["table2"]["scores"]["RD-HRL-TE"]["antmaze-ultra-diverse"] == {"mean": 35.3, "std": 4.4}
    assert tables["table6"]["scores"]["GC-IQL"]["CALVIN"] == {"mean": 7.8, "std": 17.6}
    assert tables["table7"]["scores"]["RD-HRL-TI"]["antmaze-ultra-play"] == {"mean": 40.0, "std": 8.9}
    assert tables["table8"]["scores"]["N = 100"]["antmaze-ultra-diverse"] == {"mean": 59.7, "std": 3.3}
    assert tables["table10"]["scores"]["RD-HGCBC"]["antmaze-ultra-play"] == {"mean": 49.8, "std": None}
    assert [len(tables[t]["scores"]) for t in tables] == [10, 6, 4, 3, 6, 2]


def test_published_columns_are_labelled_and_never_bolded(tmp_path: Path) -> None:
    scores = {
        ("antmaze-ultra-play-v0", "hiql"): [40.0, 42.0],
        ("antmaze-ultra-play-v0", "rdhrl"): [50.0, 52.0],
        (MEDIUM, "hiql"): [10.0, 12.0],
        (MEDIUM, "rdhrl"): [20.0, 22.0],
    }
    table = report.summary_table(scores_of(build_store(tmp_path / "run", scores)))
    with_ref = report.add_reference(table, "main")
    assert list(with_ref["mean"].columns) == ["hiql", "rdhrl", "hiql (published)", "rdhrl (published)"]
    assert with_ref.loc["antmaze-ultra-play-v0", ("mean", "rdhrl (published)")] == 72.9
    assert with_ref.loc["antmaze-ultra-play-v0", ("std", "hiql (published)")] == 14.8
    assert np.isnan(with_ref.loc[MEDIUM, ("mean", "rdhrl (published)")])  # the paper has no pointmaze
    markdown = report.to_markdown(with_ref, "caption")
    assert "| antmaze-ultra-play-v0 | 41.0 ± 1.4 | **51.0 ± 1.4** | 39.2 ± 14.8 | 72.9 ± 5.1 |" in markdown
    assert "| task | HIQL | RD-HRL | HIQL (published) | RD-HRL (published) |" in markdown
    assert "| – | – |" in markdown
    transposed = report.add_reference(report.summary_table(scores_of(tmp_path / "run"), "algo", "task"), "main")
    assert list(transposed.index) == ["hiql", "rdhrl", "hiql (published)", "rdhrl (published)"]


def test_generated_stand_ins_get_the_published_tasks_number_and_say_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """antmaze-*-gen rows (D4RL's protocol, data made here) get the paper's number on the D4RL task they stand
    in for, and the caption names each such row with its published task; an OGBench-protocol row gets none."""
    monkeypatch.chdir(tmp_path)
    scores = {
        (t, a): [10.0, 20.0] for t in ("antmaze-ultra-play-gen", "antmaze-large-navigate") for a in ("hiql", "rdhrl")
    }
    run = build_store(Path("run"), scores, suite="antmaze")
    selected = scores_of(run)
    assert report.stand_ins(selected) == {"antmaze-ultra-play-gen": "antmaze-ultra-play"}
    table = report.add_reference(report.summary_table(selected), "main", "paper", report.stand_ins(selected))
    assert table.loc["antmaze-ultra-play-gen", ("mean", "rdhrl (published)")] == 72.9
    assert np.isnan(table.loc["antmaze-large-navigate", ("mean", "rdhrl (published)")])
    by_algo = report.summary_table(selected, "algo", "task")  # --rows algo: the tasks are the columns
    by_algo = report.add_reference(by_algo, "main", "paper", report.stand_ins(selected))
    assert by_algo.loc["hiql (published)", ("mean", "antmaze-ultra-play-gen")] == 39.2
    text = report.render_report([run], ReportOptions(reference="paper", stats=False))
    assert "Tasks antmaze-ultra-play-gen (antmaze-ultra-play): the published number is the paper's" in text
    assert "| antmaze-ultra-play-gen | **15.0 ± 7.1** | **15.0 ± 7.1** | 39.2 ± 14.8 | 72.9 ± 5.1 |" in text


def test_reference_on_tasks_the_paper_lacks_says_so(run_dir: Path) -> None:
    text = report.render_report([run_dir], ReportOptions(reference="paper", stats=False))
    assert "(published)" not in text and "reports none of these tasks" in text


def test_curves_table_has_every_evaluation_step(run_dir: Path) -> None:
    """--curves: per task, the mean ± std over seeds at each evaluation step (build_store: 500 and 1000)."""
    text = report.render_report([run_dir], ReportOptions(curves=True, stats=False))
    assert "pointmaze-medium-navigate: score at each evaluation (updates), mean ± std over seeds." in text
    assert "| algorithm | seeds | 500 | 1k |" in text
    assert "| RD-HRL | 3 | 45.0 ± 2.5 | 90.0 ± 5.0 |" in text  # final scores 85, 90, 95; half of them at 500
    assert "(n=2)" in text  # ultra: HIQL's seed 2 failed after its evaluation at 500


def test_goals_table_shows_each_evaluation_goal_per_seed(tmp_path: Path) -> None:
    """--goals: at the final evaluation, each goal's mean over seeds and each seed's value, in seed order."""
    store = ResultsStore(tmp_path / "run")
    store.write_manifest({})
    for seed, (one, two) in enumerate(((100.0, 0.0), (60.0, 30.0))):
        cell = Cell("pointmaze", MEDIUM, "hiql", seed, "smoke")
        store.write_row(Row(cell, 500, 0.0, False, per_task={"task1": 0.0, "task2": 0.0}))  # not final: unused
        store.write_row(Row(cell, 1000, (one + two) / 2, True, per_task={"task1": one, "task2": two}))
    text = report.render_report([tmp_path / "run"], ReportOptions(preset="main", stats=False, goals=True))
    assert f"{MEDIUM}: success (%) on each evaluation goal at the final evaluation" in text
    assert "| algorithm | seeds | task1 | task2 |" in text
    assert "| HIQL | 2 | 80 (100 / 60) | 15 (0 / 30) |" in text


def test_tasks_keeps_only_those_tasks(run_dir: Path) -> None:
    text = report.render_report([run_dir], ReportOptions(tasks=(ULTRA,), stats=False))
    assert ULTRA in text and MEDIUM not in text
    text = report.render_report([run_dir], ReportOptions(tasks=(MEDIUM,), stats=False))
    assert MEDIUM in text and ULTRA not in text  # nor a row for ULTRA's failed seed
    with pytest.raises(HarnessError, match="no results for task.s. pointmaze-giant-stitch; the run dirs hold "):
        report.render_report([run_dir], ReportOptions(tasks=("pointmaze-giant-stitch",)))


def test_a_cell_comes_from_one_run_dir_and_dir_algos_selects(tmp_path: Path) -> None:
    """A cell in two run dirs (e.g. rerun at a newer default) is refused, not scored best-of-two;
    DIR:ALGO,ALGO takes only those algorithms' cells (and failures) from DIR."""
    old = build_store(tmp_path / "old", {(MEDIUM, "hiql"): [10.0, 20.0], (MEDIUM, "rdhrl"): [10.0, None]})
    rerun = build_store(tmp_path / "rerun", {(MEDIUM, "rdhrl"): [50.0, 70.0]})
    with pytest.raises(
        HarnessError, match=r"cell pointmaze-medium-navigate__rdhrl__seed0 has rows in .*old and .*rerun"
    ):
        report.render_report([old, rerun], ReportOptions(stats=False))
    rows = load_results([f"{old}:hiql", rerun])
    assert sorted(rows.groupby("algo")["run_dir"].unique().map(list).items()) == [
        ("hiql", [str(old)]),
        ("rdhrl", [str(rerun)]),
    ]
    text = report.render_report([f"{old}:hiql", rerun], ReportOptions(stats=False))
    assert "| pointmaze-medium-navigate | 15.0 ± 7.1 | **60.0 ± 14.1** |" in text  # HIQL: old; RD-HRL: rerun
    assert f"Run {old}:hiql: `harness run (test)`" in text
    assert f"Run dirs: {old} (hiql), {rerun} (rdhrl)." in text  # the caption names each dir's algorithms
    assert len(load_failures([old])) == 1 and load_failures([f"{old}:hiql"]).empty
    with pytest.raises(HarnessError, match=r"old:hiqI: .*old has no hiqI cells \(it has hiql, rdhrl\)"):
        load_results([f"{old}:hiqI"])
    with pytest.raises(HarnessError, match="run dir .*old is given more than once"):
        load_results([old, f"{old}:hiql"])
    with pytest.raises(HarnessError, match="is not a run directory"):
        load_results([f"{old}:"])  # not a selector: the path "old:", which does not exist


def trained_on(root: Path, task: str, algo: str, seeds: list[int], digest: str | None) -> Path:
    """A run dir whose cells (final score 50) were trained on the data of hash `digest` (None: a manifest from
    before fingerprints were recorded), with a manifest as `harness run` writes it."""
    store = ResultsStore(root)
    cells = [Cell("pointmaze", task, algo, seed, "smoke") for seed in seeds]
    data = {} if digest is None else {"data": {"arrays": digest, "inputs": {"ant_expert.npz": "blake2b:feedc0de"}}}
    store.write_manifest(
        {"command": "harness run (test)", "cells": {c.cell_id: {"cell": {"task": task}, **data} for c in cells}}
    )
    for cell in cells:
        store.write_row(Row(cell, 1000, 50.0, True))
        store.mark_done(cell, {})
    return root


def test_cells_of_one_column_trained_on_different_data_are_not_pooled(tmp_path: Path) -> None:
    """Seeds of one (task, column) from two run dirs whose data differ (e.g. regenerated with another expert)
    are refused in one line unless asked; same data, or data not recorded (older runs), pool as before."""
    a = trained_on(tmp_path / "a", MEDIUM, "hiql", [0, 1], "blake2b:" + "1" * 32)
    b = trained_on(tmp_path / "b", MEDIUM, "hiql", [2, 3], "blake2b:" + "2" * 32)
    with pytest.raises(
        HarnessError,
        match=r"pointmaze-medium-navigate, column hiql: its cells were trained on "
        r"different data \(dataset 111111111111 \(2 cells, .*a\); 222222222222 \(2 cells, .*b\)\); "
        r".*--allow-mixed-data",
    ):
        report.render_report([a, b], ReportOptions(stats=False))
    assert "| pointmaze-medium-navigate | **50.0 ± 0.0** |" in report.render_report(
        [a, b], ReportOptions(stats=False, allow_mixed_data=True)
    )
    same = trained_on(tmp_path / "same", MEDIUM, "hiql", [2, 3], "blake2b:" + "1" * 32)
    old = trained_on(tmp_path / "old", MEDIUM, "hiql", [2, 3], None)
    other_column = trained_on(tmp_path / "other", MEDIUM, "gcbc", [0, 1], "blake2b:" + "2" * 32)
    for pooled in ([a, same], [a, old], [a, other_column]):
        report.render_report(pooled, ReportOptions(stats=False))
    text = report.render_report([a], ReportOptions(stats=False))
    assert f"Run {a}: `harness run (test)`" in text
    assert "CPUs; data: pointmaze-medium-navigate 111111111111 (ant_expert.npz feedc0de)." in text
    cli = harness("report", str(a), str(b))
    lines = [line for line in cli.stderr.splitlines() if line.strip()]
    assert cli.returncode == 2 and len(lines) == 1 and "trained on different data" in lines[0], cli.stderr
    allowed = harness("report", str(a), str(b), "--allow-mixed-data")
    assert allowed.returncode == 0, allowed.stderr


def test_provenance_names_the_numerics_the_data_were_made_under_and_the_cells_ran(tmp_path: Path) -> None:
    run = trained_on(tmp_path / "a", MEDIUM, "hiql", [0], "blake2b:" + "1" * 32)
    manifest = json.loads((run / "manifest.json").read_text())
    for entry in manifest["cells"].values():
        entry["data"] = {
            "arrays": entry["data"]["arrays"],
            "inputs": {},
            "made_with": {"openblas": "Haswell", "numpy_simd": "X86_V3"},
        }
    manifest["machine"] = {
        "platform": "Linux-x",
        "cpus": 2,
        "numerics": {"openblas": "SkylakeX", "numpy_simd": "X86_V4"},
    }
    manifest["machine"]["xla_flags"] = "--xla_cpu_max_isa=AVX2"
    (run / "manifest.json").write_text(json.dumps(manifest))
    text = report.render_report([run], ReportOptions(stats=False))
    assert "data: pointmaze-medium-navigate 111111111111 (made under numpy_simd X86_V3, openblas Haswell)." in text
    assert "Linux-x, 2 CPUs (numpy_simd X86_V4, openblas SkylakeX, XLA_FLAGS --xla_cpu_max_isa=AVX2);" in text


def test_provenance_names_paths_relative_to_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A run started with an absolute --out under the working directory reads relative in the provenance."""
    run = trained_on(tmp_path / "a", MEDIUM, "hiql", [0], "blake2b:" + "1" * 32)
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["command"] = f"harness run --suite pointmaze --out {tmp_path}/runs/x"
    (run / "manifest.json").write_text(json.dumps(manifest))
    monkeypatch.chdir(tmp_path)
    text = report.render_report([run], ReportOptions(stats=False))
    assert "`harness run --suite pointmaze --out runs/x`" in text and str(tmp_path) + "/runs" not in text


def test_ogbench_reference_adds_its_published_columns(tmp_path: Path) -> None:
    """--reference ogbench: OGBench's 1M-update numbers beside any preset, for the algorithms it reports."""
    scores = {("pointmaze-large-stitch", a): [10.0, 20.0] for a in ("gcbc", "hiql", "rdhrl")}
    run = build_store(tmp_path / "run", scores)
    with_ref = report.add_reference(report.summary_table(scores_of(run)), "main", "ogbench")
    assert list(with_ref["mean"].columns) == ["gcbc", "hiql", "rdhrl", "gcbc (published)", "hiql (published)"]
    assert with_ref.loc["pointmaze-large-stitch", ("mean", "hiql (published)")] == 13.0
    assert with_ref.loc["pointmaze-large-stitch", ("std", "gcbc (published)")] == 5.0
    text = report.render_report([run], ReportOptions(reference="ogbench", stats=False))
    assert "Published columns: OGBench (8 seeds, 1M updates" in text and "| 13.0 ± 6.0 |" in text
    with pytest.raises(HarnessError, match="unknown reference 'ogbenchh'; valid choices: paper, "):
        report.render_report([run], ReportOptions(reference="ogbenchh"))


# ------------------------------------------------------------------------------------------------ latex


def _latex_tables(text: str) -> list[str]:
    return re.findall(r"\\begin\{table\}.*?\\end\{table\}", text, flags=re.S)


def test_latex_structure(run_dir: Path, tmp_path: Path) -> None:
    text = report.render_report([run_dir], ReportOptions(fmt="latex", reference="paper", reps=200))
    assert len(re.findall(r"\\begin\{(\w+)\}", text)) == len(re.findall(r"\\end\{(\w+)\}", text))
    assert re.findall(r"\\begin\{(\w+)\}", text) == ["table", "tabular"] * len(_latex_tables(text))
    assert len(_latex_tables(text)) == 4  # the results, aggregate, probability of improvement, paired
    for table in _latex_tables(text):
        assert all(rule in table for rule in ("\\toprule", "\\midrule", "\\bottomrule"))
        columns = len(re.search(r"\\begin\{tabular\}\{(l[c]*)\}", table)[1])
        body = table.split("\\toprule")[1].split("\\bottomrule")[0]
        rows = [line for line in body.splitlines() if line.endswith("\\\\")]
        assert rows and all(len(re.findall(r"(?<!\\)&", row)) == columns - 1 for row in rows)
    assert "n\\_clusters" not in text and "ttest\\_rel" in text and "_" not in text.replace("\\_", "")
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex not on PATH: compiled check skipped")
    doc = tmp_path / "doc.tex"
    doc.write_text("\\documentclass{article}\n\\usepackage{booktabs}\n\\begin{document}\n" + text + "\\end{document}\n")
    result = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", doc.name],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout[-2000:]


# ------------------------------------------------------------------------------------------- statistics


def test_aggregate_intervals_match_direct_computation(run_dir: Path) -> None:
    scores = report.drop_failed(scores_of(run_dir), load_failures([run_dir]))
    intervals = report.aggregate_intervals(scores, ["gcbc", "hiql", "rdhrl"], reps=500, seed=3)
    again = report.aggregate_intervals(scores, ["gcbc", "hiql", "rdhrl"], reps=500, seed=3)
    pd.testing.assert_frame_equal(intervals, again)  # seeded: reproducible
    est = intervals.set_index(["algo", "metric"])
    rdhrl = np.array([SCORES[(MEDIUM, "rdhrl")], SCORES[(ULTRA, "rdhrl")]]).T  # (runs, tasks)
    assert est.loc[("rdhrl", "IQM"), "estimate"] == pytest.approx(scipy.stats.trim_mean(rdhrl.ravel(), 0.25))
    assert est.loc[("rdhrl", "Mean"), "estimate"] == pytest.approx(np.mean(rdhrl))
    # HIQL has 3 seeds on medium, 2 on ultra (one failed): both tasks use seeds 0 and 1
    hiql = np.array([[77.3, 30.0], [87.3, 40.0]])
    assert est.loc[("hiql", "Mean"), "estimate"] == pytest.approx(hiql.mean())
    assert est.loc[("hiql", "IQM"), "runs"] == 2 and est.loc[("gcbc", "IQM"), "runs"] == 3
    assert (est["ci_low"] <= est["estimate"] + 1e-9).all() and (est["estimate"] <= est["ci_high"] + 1e-9).all()


def test_probability_of_improvement_matches_pairwise_count() -> None:
    x = {"t1": [3.0, 5.0, 7.0], "t2": [1.0, 2.0, 2.0]}
    y = {"t1": [4.0, 5.0, 1.0], "t2": [2.0, 0.0, 3.0]}
    rows = [
        {"task": t, "algo": algo, "overrides": "", "seed": s, "score": v, "finished": True}
        for algo, data in (("rdhrl", x), ("hiql", y))
        for t, values in data.items()
        for s, v in enumerate(values)
    ]
    poi = report.probability_of_improvement(pd.DataFrame(rows), "rdhrl", ["hiql"], reps=300)

    def direct(a: list[float], b: list[float]) -> float:
        return np.mean([(ai > bi) + 0.5 * (ai == bi) for ai in a for bi in b])

    assert poi["estimate"].item() == pytest.approx(np.mean([direct(x[t], y[t]) for t in ("t1", "t2")]))
    assert 0.0 <= poi["ci_low"].item() <= poi["estimate"].item() <= poi["ci_high"].item() <= 1.0


def test_paired_comparison_is_a_paired_t_test(run_dir: Path) -> None:
    scores = report.drop_failed(scores_of(run_dir), load_failures([run_dir]))
    paired = report.paired_comparison(scores, "rdhrl", "hiql").set_index("task")
    test = scipy.stats.ttest_rel(SCORES[(MEDIUM, "rdhrl")], SCORES[(MEDIUM, "hiql")])
    assert paired.loc[MEDIUM, "mean_diff"] == pytest.approx(2.7)
    assert (paired.loc[MEDIUM, "ci_low"], paired.loc[MEDIUM, "ci_high"]) == pytest.approx(
        tuple(test.confidence_interval(0.95))
    )
    assert paired.loc[MEDIUM, "p_value"] == pytest.approx(test.pvalue)
    # ultra: seeds 0 and 1 pair (HIQL's seed 2 failed); identical differences give a point CI, no p-value
    assert paired.loc[ULTRA, "pairs"] == 2 and paired.loc[ULTRA, "ci_low"] == paired.loc[ULTRA, "ci_high"] == 30.0
    assert np.isnan(paired.loc[ULTRA, "p_value"])
    pooled = paired.loc[report.POOLED]  # every (task, seed) pair of both tasks in one paired t-test
    both = scores.pivot_table(index=["task", "seed"], columns="algo", values="score").dropna(subset=["hiql", "rdhrl"])
    assert pooled["pairs"] == 5 and pooled["p_value"] == pytest.approx(
        scipy.stats.ttest_rel(both.rdhrl, both.hiql).pvalue
    )


def test_statistics_leave_unfinished_cells_out(run_dir: Path) -> None:
    store = ResultsStore(run_dir)
    for algo, score in (("rdhrl", 0.0), ("hiql", 100.0), ("gciql", 50.0)):  # seed 3 still running
        store.write_row(Row(Cell("pointmaze", MEDIUM, algo, 3, "smoke"), 500, score, False))
    text = report.render_report([run_dir], ReportOptions(reps=200))
    assert "| pointmaze-medium-navigate | 3 | 2.7 [" in text  # seeds 0-2 paired, not the running seed 3
    assert "Finished cells only: 3 unfinished cell(s) (†) left out of these statistics." in text
    aggregate = text.split("Aggregate over")[1].split("Probability of improvement")[0]
    assert "GC-IQL" not in aggregate and "| HIQL | 2 |" in aggregate  # no finished GC-IQL cell: no statistics
    assert "| GC-IQL" in text.split("Aggregate over")[0]  # ... but its running cell is in the table, marked


# -------------------------------------------------------------------------------------- report and plots


def test_render_report_errors(run_dir: Path, tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    ResultsStore(empty).write_manifest({})
    with pytest.raises(HarnessError, match="no results in"):
        report.render_report([empty])
    with pytest.raises(HarnessError, match="unknown preset 'nope'"):
        report.render_report([run_dir], ReportOptions(preset="nope"))
    with pytest.raises(HarnessError, match="unknown format 'html'"):
        report.render_report([run_dir], ReportOptions(fmt="html"))
    with pytest.raises(HarnessError, match="preset 'sweep:gciql' shows gciql but the results hold gcbc, hiql, rdhrl"):
        report.render_report([run_dir], ReportOptions(preset="sweep:gciql"))
    with pytest.raises(HarnessError, match="preset sweep needs exactly one algorithm"):
        report.render_report([run_dir], ReportOptions(preset="sweep"))


def test_csv_has_one_line_per_cell(run_dir: Path) -> None:
    cells = pd.read_csv(io.StringIO(report.render_report([run_dir], ReportOptions(fmt="csv"))))
    assert list(cells.columns) == ["task", "algo", *report.STATS, "bold"] and len(cells) == 6
    assert cells.loc[(cells["task"] == MEDIUM) & cells["bold"], "algo"].tolist() == ["hiql", "rdhrl"]


def test_plots_are_written(run_dir: Path, tmp_path: Path) -> None:
    text = report.render_report([run_dir], ReportOptions(reps=100, plots_dir=tmp_path / "plots"))
    names = {"learning_curves", "per_task", "aggregate"}
    assert {p.name for p in (tmp_path / "plots").iterdir()} == {f"{n}.{e}" for n in names for e in ("png", "pdf")}
    assert "Plots: " in text
    first = {p.name: p.read_bytes() for p in (tmp_path / "plots").iterdir()}
    report.render_report([run_dir], ReportOptions(reps=100, plots_dir=tmp_path / "plots"))
    assert {p.name: p.read_bytes() for p in (tmp_path / "plots").iterdir()} == first  # regenerated: same bytes
    sweep = report.plot_sweep(
        pd.DataFrame(
            {
                "task": ["t"] * 4,
                "algo": ["rdhrl"] * 2 + ["hiql"] * 2,
                "seed": [0] * 4,
                "overrides": ["waysteps=10", "waysteps=50"] * 2,
                "score": [1.0, 2.0, 3.0, 4.0],
            }
        ),
        ["hiql", "rdhrl"],
        "waysteps",
        tmp_path / "plots",
    )
    assert [p.name for p in sweep] == ["sweep_hiql-rdhrl_waysteps.png", "sweep_hiql-rdhrl_waysteps.pdf"]
    with pytest.raises(HarnessError, match="no gcbc result has a numeric value for override 'waysteps'"):
        report.plot_sweep(
            pd.DataFrame(columns=["task", "algo", "seed", "overrides", "score"]), ["gcbc"], "waysteps", "."
        )


def test_metrics_grid_tabulates_final_training_metrics() -> None:
    from harness.report import metrics_grid

    rows = pd.DataFrame(
        {
            "task": ["t"] * 4,
            "algo": ["rdhrl"] * 4,
            "overrides": ["", "", "", "x=1"],
            "final": [True, True, False, True],
            "metric/ti_error": [1.0, 3.0, 99.0, 5.0],
        }
    )
    caption, header, body = metrics_grid(rows, ["rdhrl"], ["ti_error"])
    assert header == ["task", "algorithm", "seeds", "ti_error"]
    assert body == [["t", "RD-HRL", "2", "2 ± 1.4"], ["t", "RD-HRL[x=1]", "1", "5 ± 0"]]  # non-final rows ignored
    with pytest.raises(HarnessError, match="no training metric nope in these rows; logged: ti_error"):
        metrics_grid(rows, ["rdhrl"], ["nope"])


def test_costs_table_reads_the_final_rows_timings(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "run")
    store.write_manifest({"command": "harness run (test)"})
    for seed, train_s in enumerate([100.0, 300.0]):
        cell = Cell("pointmaze", MEDIUM, "hiql", seed, "cpu")
        timing = {"setup": 10.0, "train": train_s / 2, "eval": 5.0, "save": 0.0}
        store.write_row(Row(cell, 500, 10.0, False, wall_time_s=60.0, timing=timing))
        timing = {"setup": 10.0, "train": train_s, "eval": 20.0, "save": 0.0}
        store.write_row(Row(cell, 1000, 20.0, True, wall_time_s=6 * train_s / 5, timing=timing))
        store.mark_done(cell, {})
    text = report.render_report([tmp_path / "run"], ReportOptions(costs=True, stats=False))
    # means over the 2 cells of the final rows: wall 240 s, train 200 s -> 1000 / 200 = 5 updates/s
    assert f"| {MEDIUM} | HIQL | 2 | 1,000 | 4.0 | 10 | 200 | 20 | 5 |" in text


def test_a_row_is_written_once_and_a_second_write_leaves_it_untouched(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path)
    cell = Cell("pointmaze", MEDIUM, "gcbc", 0, "smoke")
    store.write_row(Row(cell, 500, 40.0, False, wall_time_s=1.0))
    first = store.row_path(cell, 500).read_bytes()
    store.write_row(Row(cell, 500, 70.0, True, wall_time_s=2.0))  # a resume re-evaluating the same step
    assert store.row_path(cell, 500).read_bytes() == first
    assert load_results([tmp_path])["score"].tolist() == [40.0]
