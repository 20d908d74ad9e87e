"""`harness report --pair`: the paired differences on hand-made rows (checked against the t distribution by
hand), the rerun rule, the seeds a question needs (against textbook power values and the noncentral t), their
cost at the cost model's rates, and the command's one-line errors."""

from __future__ import annotations

import math
import re
from dataclasses import asdict
from pathlib import Path

import pytest
import scipy.stats

from harness.cli import main
from harness.cost import Rates, hours
from harness.errors import HarnessError
from harness.report.pair import PairOptions, cell_seconds, keyed_rows, pair_report, tables
from harness.report.power import pairs_for_power, seed_pairs_needed
from harness.results import Cell, ResultsStore, Row

T1, T2 = "pointmaze-medium-navigate", "pointmaze-large-navigate"
# final scores per (task, algo), seeds 0, 1, 2: hiql − gcbc is [10, 5, 15] on T1 (mean 10, sd 5) and
# [10, 20, 0] on T2 (mean 10, sd 10); every cell's first evaluation (step 500) scores half its final one
SCORES = {
    (T1, "hiql"): [60.0, 70.0, 85.0],
    (T1, "gcbc"): [50.0, 65.0, 70.0],
    (T2, "hiql"): [30.0, 40.0, 20.0],
    (T2, "gcbc"): [20.0, 20.0, 20.0],
}
TIMING = {"setup": 1.0, "train": 5.0, "eval": 1.0}


def build_run(root: Path, scores: dict[tuple[str, str], list[float]] = SCORES, episodes: int = 2) -> Path:
    """A run dir with a manifest that records each cell's budget (evaluations at 500 and 1000)."""
    cells = {(t, a, s): Cell("pointmaze", t, a, s, "smoke") for (t, a), values in scores.items() for s in range(3)}
    budget = {"train_steps": 1000, "eval_every": 500, "eval_episodes": episodes}
    store = ResultsStore(root)
    entries = {c.cell_id: {"cell": asdict(c), "budget": budget, "config": {}} for c in cells.values()}
    store.write_manifest({"command": "harness run (test)", "cells": entries})
    for (task, algo), values in scores.items():
        for seed, value in enumerate(values):
            cell = cells[(task, algo, seed)]
            store.write_row(Row(cell, 500, value / 2, False, timing=TIMING))
            store.write_row(Row(cell, 1000, value, True, timing=TIMING))
    return root


def hand_line(diffs: list[float]) -> tuple[float, float, float, float]:
    """Mean, 95 % CI and two-sided p of the paired differences, from the t distribution by hand."""
    n = len(diffs)
    mean = sum(diffs) / n
    sd = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1))
    half = scipy.stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)
    p = 2 * scipy.stats.t.sf(abs(mean) / (sd / math.sqrt(n)), n - 1)
    return mean, mean - half, mean + half, p


def pair_line(text: str, section: str, task: str) -> list[str]:
    """The cells of the HIQL − GCBC line of `task` in the section scored by `section`."""
    part = text.split(f"## Scored by {section}")[1].split("## ")[0]
    line = next(ln for ln in part.splitlines() if ln.startswith(f"| {task} | HIQL − GCBC |"))
    return [c.strip() for c in line.strip("|").split("|")]


# ------------------------------------------------------------------------------------------- power


@pytest.mark.parametrize("effect, pairs", [(0.2, 199), (0.5, 34), (0.8, 15), (-0.5, 34)])
def test_pairs_for_power_gives_the_textbook_values(effect: float, pairs: int) -> None:
    """G*Power's matched-pairs t-test (two-sided, alpha 0.05, power 0.8): d = 0.2, 0.5, 0.8 -> 199, 34, 15 pairs."""
    assert pairs_for_power(effect) == pairs


@pytest.mark.parametrize("effect", [0.5, 1.3, 3.0])
def test_pairs_for_power_is_the_fewest_reaching_80_percent_by_the_noncentral_t(effect: float) -> None:
    """By hand: the power of n pairs is P(|T| > t_crit), T noncentral t with n - 1 df and noncentrality d √n."""

    def power(n: int) -> float:
        crit, nc = scipy.stats.t.ppf(0.975, n - 1), effect * math.sqrt(n)
        return scipy.stats.nct.sf(crit, n - 1, nc) + scipy.stats.nct.cdf(-crit, n - 1, nc)

    n = pairs_for_power(effect)
    assert power(n) >= 0.8 and (n == 2 or power(n - 1) < 0.8)


def test_seed_pairs_needed_is_undefined_without_spread_difference_or_pairs() -> None:
    assert seed_pairs_needed(10.0, 5.0, 3) == pairs_for_power(2.0) == 5
    assert seed_pairs_needed(10.0, 0.0, 3) is None  # every difference the same
    assert seed_pairs_needed(0.0, 5.0, 3) is None  # no difference to resolve
    assert seed_pairs_needed(10.0, math.nan, 1) is None  # one pair: no spread measured
    with pytest.raises(ValueError):
        pairs_for_power(0.0)


# ------------------------------------------------------------------------------------ paired tables


def test_paired_differences_per_task_and_pooled_final_and_over_the_curve(tmp_path: Path) -> None:
    run = str(build_run(tmp_path / "run"))
    text = pair_report([run], PairOptions(pairs=(("hiql", "gcbc"),), seeds_needed=False))
    t1, t2 = [10.0, 5.0, 15.0], [10.0, 20.0, 0.0]
    for section, scale in (("the final evaluation", 1.0), ("the mean over the evaluations", 0.75)):
        for task, diffs in ((T1, t1), (T2, t2), ("all tasks (pooled pairs)", t1 + t2)):
            mean, low, high, p = hand_line([d * scale for d in diffs])
            cells = pair_line(text, section, task)
            assert cells[2:] == [str(len(diffs)), f"{mean:+.1f} [{low:+.1f}, {high:+.1f}]", f"{p:.3f}"]
    assert "| pointmaze-medium-navigate | 2 | 85.0 | 70.0 |" in text  # seed 2's scores, HIQL then GCBC
    assert "| pointmaze-large-navigate | 30.0 ± 10.0 (3) | 20.0 ± 0.0 (3) |" in text
    assert "seed pairs for 80% power" not in text


def test_seeds_needed_and_their_cost_beside_each_difference(tmp_path: Path) -> None:
    """Hand rates: a hiql cell costs 10 + 1000 × 0.01 + 2 evaluations × 2 episodes × 3 = 32 s, a gcbc cell
    4 + 1000 × 0.002 + 2 × 2 × 1 = 10 s (both tasks); a seed pair, 42 s."""
    run = build_run(tmp_path / "run")
    rates = Rates(
        update_s={"pointmaze/hiql": 0.01, "pointmaze/gcbc": 0.002},
        round_s={f"pointmaze/{t}/{a}": r for t in (T1, T2) for a, r in (("hiql", 3.0), ("gcbc", 1.0))},
        setup_s={"pointmaze/hiql": 10.0, "pointmaze/gcbc": 4.0},
    )
    arms = {"hiql": "HIQL", "gcbc": "GCBC"}
    rows = keyed_rows([str(run)], None, list(arms))
    costs = cell_seconds(rows, rates)
    assert costs == {(t, a): pytest.approx(s) for t in (T1, T2) for a, s in (("hiql", 32.0), ("gcbc", 10.0))}
    text = tables(rows, arms, [("hiql", "gcbc")], [T1, T2], costs=costs)
    for task, effect in ((T1, 10 / 5), (T2, 10 / 10), ("all tasks (pooled pairs)", 10 / math.sqrt(50))):
        needed = pairs_for_power(effect)
        assert pair_line(text, "the final evaluation", task)[5:] == [str(needed), hours(needed * 42.0)]


def test_unfinished_cells_are_counted_not_scored(tmp_path: Path) -> None:
    run = build_run(tmp_path / "run")
    ResultsStore(run).write_row(Row(Cell("pointmaze", T1, "hiql", 3, "smoke"), 500, 99.0, False))
    text = pair_report([str(run)], PairOptions(pairs=(("hiql", "gcbc"),), seeds_needed=False))
    assert text.count("Unfinished cells left out: 1 (hiql).") == 2
    assert pair_line(text, "the final evaluation", T1)[2] == "3" and f"| {T1} | 3 |" not in text


def test_a_rerun_cell_counts_once_and_must_agree(tmp_path: Path) -> None:
    first = str(build_run(tmp_path / "first"))
    again = str(build_run(tmp_path / "again", {(T1, "hiql"): SCORES[(T1, "hiql")]}))
    both = pair_report([first, again], PairOptions(pairs=(("hiql", "gcbc"),), seeds_needed=False))
    alone = pair_report([first], PairOptions(pairs=(("hiql", "gcbc"),), seeds_needed=False))
    assert both.split("## Scored by")[1:] == alone.split("## Scored by")[1:]
    differ = str(build_run(tmp_path / "differ", {(T1, "hiql"): [60.0, 71.0, 85.0]}))
    with pytest.raises(HarnessError, match="re-run cell's rows differ"):
        pair_report([first, differ], PairOptions(pairs=(("hiql", "gcbc"),)))


def test_dir_at_tasks_takes_only_those_tasks_cells(tmp_path: Path) -> None:
    run = str(build_run(tmp_path / "run"))
    text = pair_report([f"{run}@{T2}"], PairOptions(pairs=(("hiql", "gcbc"),), seeds_needed=False))
    assert T2 in text and T1 not in text and "pooled" not in text


def test_arms_are_named_by_label_or_key_and_bad_names_are_one_line(tmp_path: Path) -> None:
    run = str(build_run(tmp_path / "run"))
    arms = (("gcbc", "flat"), ("hiql", "hier"))
    text = pair_report([run], PairOptions(pairs=(("hier", "gcbc"),), arms=arms, seeds_needed=False))
    assert "| task | seed | flat | hier |" in text and f"| {T1} | hier − flat | 3 |" in text
    with pytest.raises(HarnessError, match="--pair names hiqq"):
        pair_report([run], PairOptions(pairs=(("hiqq", "gcbc"),), arms=arms))
    with pytest.raises(HarnessError, match="no rows of gciql"):
        pair_report([run], PairOptions(pairs=(("gciql", "gcbc"),)))
    with pytest.raises(HarnessError, match="no results for task"):
        pair_report([run], PairOptions(pairs=(("hiql", "gcbc"),), tasks=("antmaze-large-navigate",)))


def test_the_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = str(build_run(tmp_path / "run"))
    assert main(["report", run, "--pair", "hiql,gcbc", "--title", "T", "--tasks", f"{T2},{T1}"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# T\n") and re.search(rf"\| {T2} \| HIQL − GCBC \| 3 \| .* \| 10 \| ", out)
    assert out.index(f"{T2}:\n") < out.index(f"{T1}:\n")  # the curves in --tasks' order
    for argv, message in (
        ([run, "--pair", "hiql,gcbc", "--format", "csv", "--curves"], "drop --format, --curves"),
        ([run, "--pair", "hiql"], "--pair takes A,B"),
        ([run, "--pair", "hiql,gcbc", "--arm", "hiql"], "got hiql"),
        ([run, "--arm", "hiql=H", "--no-seeds-needed"], "--arm, --seeds-needed go with --pair"),
    ):
        assert main(["report", *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
