"""`harness report --pair A,B`: a paired decision between arms (columns of `harness report`, e.g. `hiql` or
`rdhrl[ti_head=categorical]`), seeds paired by seed id, as one Markdown document.

It holds the runs' provenance; for the final evaluation and for the mean over evaluations, each (task, seed)'s
score per arm, then per task each arm's mean ± std and each pair's paired difference with its 95 % CI and p
(paired t-test, `stats.paired_comparison`) per task and over every task's pairs pooled, and beside each the
seed pairs that would resolve a difference of that size (`power.seed_pairs_needed`) and their cell time at the
cost model's rates (`harness.cost`); each evaluation goal's success at the end; the learning curves; training
metrics asked for. Only finished cells are scored; unfinished ones are counted.

A run dir may be given as `DIR:algo,...` (those algorithms' cells only) and may end in `@task,...` (those tasks'
cells only). Each dir is read on its own, so a cell re-run in a second dir (to prove a committed seed
reproduces) is allowed and counts once, if its rows agree (`without_reruns`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from harness.cost import Rates, hours, load_rates, run_measurements
from harness.errors import HarnessError
from harness.report.assemble import check_metrics, only_tasks
from harness.report.columns import display_label, with_keys
from harness.report.power import ALPHA, POWER, seed_pairs_needed
from harness.report.provenance import provenance
from harness.report.scores import final_scores
from harness.report.stats import POOLED, paired_comparison
from harness.results import load_results

MODE_TITLES = (("final", "the final evaluation"), ("mean", "the mean over the evaluations"))
CellSeconds = Mapping[tuple[str, str], float]  # (task, column key) -> a cell's predicted seconds


@dataclass(frozen=True)
class PairOptions:
    """What `pair_report` shows. pairs: (A, B) of the differences A − B, each an arm's label or column key.
    arms: (column key, label) in column order; empty: the pairs' keys, labelled by their display names.
    tasks: only these (and the curves in this order); None: every task of the rows. metrics: training metrics
    (no "metric/" prefix) tabulated per evaluation. seeds_needed: the seed pairs for 80 % power beside each
    paired difference, and their cost."""

    pairs: tuple[tuple[str, str], ...]
    arms: tuple[tuple[str, str], ...] = ()
    title: str = "Paired differences"
    note: str = ""
    tasks: tuple[str, ...] | None = None
    metrics: tuple[str, ...] = ()
    seeds_needed: bool = True


def source_and_tasks(arg: str) -> tuple[str, list[str] | None]:
    """`DIR[:algo,...][@task,...]` -> the run source and the tasks to take from it (None: all)."""
    source, sep, tasks = arg.partition("@")
    return source, tasks.split(",") if sep else None


def present(dirs: Sequence[str]) -> list[str]:
    """The run sources of `dirs` (`DIR`, `DIR:algo,...`, either with `@task,...`) that have rows so far."""
    return [s for s, _ in map(source_and_tasks, dirs) if (Path(s.split(":")[0]) / "rows").is_dir()]


def dir_rows(arg: str) -> pd.DataFrame:
    """One `DIR[:algo,...][@task,...]`'s rows (of those tasks only, where given)."""
    source, tasks = source_and_tasks(arg)
    rows = load_results([source])
    return rows if tasks is None else rows[rows["task"].isin(tasks)]


def without_reruns(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (cell, step), the first dir's: a cell found in two dirs must agree in every field but the
    timings, the node and the dir, or this stops."""
    ident = ["cell_id", "step"]
    ignored = {"node", "run_dir", "wall_time_s", *(c for c in rows.columns if c.startswith("time/"))}
    compared = [c for c in rows.columns if c not in ignored]
    dup = rows[rows.duplicated(ident, keep=False)]
    differ = dup.astype(str).groupby(ident)[compared].nunique().gt(1).any(axis=1)
    if differ.any():
        raise HarnessError(f"a re-run cell's rows differ from its first run's: {sorted(set(differ[differ].index))}")
    return rows.drop_duplicates(ident, keep="first")


def keyed_rows(dirs: Sequence[str], tasks: Sequence[str] | None, arms: Sequence[str]) -> pd.DataFrame:
    """The rows of `dirs` (those that have rows) on `tasks` (None: all), with their column key, of the arms
    asked for, a re-run cell counted once (`without_reruns`). A task or an arm without rows is a HarnessError."""
    read = [dir_rows(d) for d in dirs if present([d])]
    if not read:
        raise HarnessError(f"no results in {', '.join(dirs)}: no run dir there has rows yet")
    rows = pd.concat(read, ignore_index=True)
    rows = with_keys(rows if tasks is None else only_tasks(rows, tasks))
    missing = [a for a in arms if a not in set(rows["key"])]
    if missing:
        raise HarnessError(
            f"no rows of {', '.join(missing)} in these run dirs; their columns: {', '.join(sorted(set(rows['key'])))}"
        )
    return without_reruns(rows[rows["key"].isin(arms)])


def cell_seconds(rows: pd.DataFrame, rates: Rates) -> dict[tuple[str, str], float]:
    """Each (task, column key)'s mean predicted seconds per finished cell of `rows` (with `key`): the cost
    model's (`Rates.cell_cost`) at the budget and network size each cell ran with (`run_measurements`)."""
    finished = rows[rows["final"].astype(bool)]
    measured = {
        (run_dir, m.cell_id): m for run_dir in finished["run_dir"].unique() for m in run_measurements(Path(run_dir))
    }
    costs: dict[tuple[str, str], list[float]] = {}
    for r in finished[["run_dir", "cell_id", "task", "key"]].drop_duplicates().itertuples():
        m = measured.get((r.run_dir, r.cell_id))
        if m is not None:
            cost = rates.cell_cost(m.suite, m.task, m.algo, m.size, m.step, m.evals, m.episodes)
            costs.setdefault((r.task, r.key), []).append(cost.total_s)
    return {k: sum(v) / len(v) for k, v in costs.items()}


def _num(value: float) -> str:
    return "–" if pd.isna(value) else f"{value:.1f}"


def _seed_lines(scores: pd.DataFrame, arms: Mapping[str, str]) -> list[str]:
    """Each (task, seed)'s score per arm."""
    out = ["| task | seed | " + " | ".join(arms.values()) + " |", "|---|---:|" + "---:|" * len(arms)]
    wide = scores.pivot_table(index=["task", "seed"], columns="key", values="score").reindex(columns=list(arms))
    return out + [f"| {t} | {s} | " + " | ".join(_num(v) for v in r) + " |" for (t, s), r in wide.iterrows()]


def _arm_lines(scores: pd.DataFrame, arms: Mapping[str, str], pooled: bool) -> list[str]:
    """Per task (and over every task, with `pooled`) each arm's mean ± std (n)."""
    out = ["| task | " + " | ".join(f"{lab} (mean ± std, n)" for lab in arms.values()) + " |"]
    out += ["|---|" + "---:|" * len(arms)]
    parts = [*scores.groupby("task"), *([(POOLED, scores)] if pooled and scores["task"].nunique() > 1 else [])]
    for task, part in parts:
        stats = [part.loc[part["key"] == k, "score"].agg(["mean", "std", "count"]) for k in arms]
        out.append(
            f"| {task} | "
            + " | ".join(f"{_num(s['mean'])} ± {_num(s['std'])} ({s['count']:.0f})" for s in stats)
            + " |"
        )
    return out


def _needed_cells(mean_diff: float, sd_diff: float, pairs: int, per_pair_s: float | None) -> list[str]:
    """The seed pairs for POWER beside one paired difference, and their cell time ("–" where undefined)."""
    needed = seed_pairs_needed(mean_diff, sd_diff, pairs)
    if needed is None:
        return ["–", "–"]
    return [str(needed), "–" if per_pair_s is None else hours(needed * per_pair_s)]


def _per_pair_s(paired: pd.DataFrame, a: str, b: str, costs: CellSeconds) -> dict[str, float | None]:
    """Task (and POOLED) -> the predicted seconds of one seed pair (a cell of each arm; None where one's cost is
    unknown); the pooled line's is the mean over its pairs."""

    def pair_s(task: str) -> float | None:
        return costs[(task, a)] + costs[(task, b)] if (task, a) in costs and (task, b) in costs else None

    by_task = paired[paired["task"] != POOLED]
    out = {t: pair_s(t) for t in by_task["task"]}
    known = [out[t] for t in by_task["task"]]
    pooled = sum(s * n for s, n in zip(known, by_task["pairs"])) / by_task["pairs"].sum() if None not in known else None
    return {**out, POOLED: pooled}


def _pair_lines(
    scores: pd.DataFrame, arms: Mapping[str, str], pairs: Sequence[tuple[str, str]], costs: CellSeconds | None
) -> list[str]:
    """Each pair's paired difference per task (and pooled), with the seeds it needs where `costs` is given."""
    extra = costs is not None
    head = "| task | pair | pairs | mean difference (95% CI) | p |"
    out = [head + (" seed pairs for 80% power | their cell time |" if extra else "")]
    out += ["|---|---|---:|---:|---:|" + ("---:|---:|" if extra else "")]
    for a, b in pairs:
        if not {a, b} <= set(scores["key"]):
            continue
        paired = paired_comparison(scores, a, b)
        per_pair = _per_pair_s(paired, a, b, costs) if costs is not None else {}
        for r in paired.itertuples():
            ci = "" if pd.isna(r.ci_low) else f" [{r.ci_low:+.1f}, {r.ci_high:+.1f}]"
            p = "–" if pd.isna(r.p_value) else f"{r.p_value:.3f}"
            cells = [r.task, f"{arms[a]} − {arms[b]}", str(r.pairs), f"{r.mean_diff:+.1f}{ci}", p]
            cells += _needed_cells(r.mean_diff, r.sd_diff, r.pairs, per_pair[r.task]) if extra else []
            out.append("| " + " | ".join(cells) + " |")
    if extra:
        out += ["", NEEDED_NOTE]
    return out


NEEDED_NOTE = (
    f"Seed pairs for {POWER:.0%} power: the fewest seed pairs whose paired t-test (two-sided, p < {ALPHA}) finds a "
    f"true difference of the observed mean with probability {POWER}, if the differences spread as observed "
    "(effect = mean / sd of the paired differences; statsmodels' TTestPower); their cell time: that many pairs "
    "of both arms' cells at the cost model's rates (harness/cost_rates.json), one CPU per cell; – where the "
    "pairs have no spread or no difference."
)


def _score_lines(
    scores: pd.DataFrame,
    arms: Mapping[str, str],
    pairs: Sequence[tuple[str, str]],
    pooled: bool,
    costs: CellSeconds | None,
) -> list[str]:
    return [
        *_seed_lines(scores, arms),
        "",
        *_arm_lines(scores, arms, pooled),
        "",
        *_pair_lines(scores, arms, pairs, costs),
    ]


def _mode_lines(
    rows: pd.DataFrame,
    arms: Mapping[str, str],
    pairs: Sequence[tuple[str, str]],
    pooled: bool,
    costs: CellSeconds | None,
) -> list[str]:
    """The score tables of the final evaluation, then of the mean over evaluations (finished cells only)."""
    out = []
    for mode, title in MODE_TITLES:
        scores = with_keys(final_scores(rows.drop(columns="key"), mode))
        unfinished = scores[~scores["finished"].astype(bool)]
        out += [f"\n## Scored by {title}\n"]
        if len(unfinished):
            out += [f"Unfinished cells left out: {len(unfinished)} ({', '.join(sorted(set(unfinished['key'])))}).\n"]
        out += _score_lines(scores[scores["finished"].astype(bool)], arms, pairs, pooled, costs)
    return out


def _goal_lines(rows: pd.DataFrame, arms: Mapping[str, str]) -> list[str]:
    """Each evaluation goal's mean success over seeds at the final evaluation, per task and arm."""
    final = rows[rows["final"].astype(bool)]
    goals = sorted(c for c in rows.columns if c.startswith("task/"))
    out = ["\n## Per evaluation goal at the final evaluation (mean success over seeds, %)\n"]
    out += ["| task | arm | seeds | " + " | ".join(g.removeprefix("task/") for g in goals) + " |"]
    out += ["|---|---|---:|" + "---:|" * len(goals)]
    for (task, key), part in final.groupby(["task", "key"]):
        out.append(f"| {task} | {arms[key]} | {len(part)} | " + " | ".join(_num(part[g].mean()) for g in goals) + " |")
    return out


def _curve_lines(rows: pd.DataFrame, arms: Mapping[str, str], tasks: Sequence[str]) -> list[str]:
    """Per task (in `tasks`' order) the mean score over seeds at each evaluation (n seeds), a column per arm."""
    out = ["\n## Learning curves (mean over seeds at each evaluation; n seeds)\n"]
    curve = rows.groupby(["task", "key", "step"])["score"].agg(["mean", "count"]).reset_index()
    for task in tasks:
        part = curve[curve["task"] == task]
        if part.empty:
            continue
        wide = part.pivot_table(index="step", columns="key", values=["mean", "count"]).sort_index()
        keys = [k for k in arms if ("mean", k) in wide.columns]
        out += [f"{task}:\n", "| step | " + " | ".join(arms[k] for k in keys) + " |", "|---:|" + "---:|" * len(keys)]
        for step, r in wide.iterrows():
            cells = [f"{_num(r[('mean', k)])} ({_num(r[('count', k)]).removesuffix('.0')})" for k in keys]
            out.append(f"| {step} | " + " | ".join(cells) + " |")
        out.append("")
    return out


def tables(
    rows: pd.DataFrame,
    arms: Mapping[str, str],
    pairs: Sequence[tuple[str, str]],
    tasks: Sequence[str],
    pooled: bool = False,
    costs: CellSeconds | None = None,
) -> str:
    """The score, goal and curve tables of `rows` (with their `key`); arms: column key -> label, in column order;
    pairs: (a, b) keys of the differences a − b. `pooled`: each arm's mean ± std over every task too, beside the
    pooled pairs' line (fit where the arms ran the same tasks and seeds). `costs` (`cell_seconds`): the seed
    pairs each difference needs and their cell time beside it; None: not shown."""
    out = _mode_lines(rows, arms, pairs, pooled, costs) + _goal_lines(rows, arms) + _curve_lines(rows, arms, tasks)
    return "\n".join(out)


def _metric_cell(by_key: pd.DataFrame, key: str) -> str:
    if key in by_key.index and by_key.loc[key, "count"] > 0:
        return f"{by_key.loc[key, 'mean']:.2f} ± {by_key.loc[key, 'std']:.2f} ({by_key.loc[key, 'count']:.0f})"
    return "–"


def metric_tables(rows: pd.DataFrame, arms: Mapping[str, str], metrics: Sequence[str]) -> str:
    """Each training metric (a row column without its "metric/" prefix; one in no row is a HarnessError) per task
    and arm: mean ± std over seeds at each evaluation step (n seeds), so a diagnostic is read beside the scores."""
    check_metrics(rows, metrics)
    out = ["\n## Training metrics (mean ± std over seeds at each evaluation; n seeds)\n"]
    for metric in metrics:
        stats = rows.groupby(["task", "key", "step"])[f"metric/{metric}"].agg(["mean", "std", "count"]).reset_index()
        for task, part in stats.groupby("task"):
            keys = [k for k in arms if (part["key"] == k).any() and part.loc[part["key"] == k, "count"].sum() > 0]
            out += [f"{metric}, {task}:\n", "| step | " + " | ".join(arms[k] for k in keys) + " |"]
            out += ["|---:|" + "---:|" * len(keys)]
            for step, at in part.groupby("step"):
                out.append(f"| {step} | " + " | ".join(_metric_cell(at.set_index("key"), k) for k in keys) + " |")
            out.append("")
    return "\n".join(out)


def document(title: str, note: str, dirs: Sequence[str], body: str) -> str:
    """The whole Markdown: the title, the note, the provenance of `dirs` (those with rows), then `body` (`tables`)."""
    runs = "\n".join(f"- {line}" for line in provenance(present(dirs)))
    head = f"# {title}\n\n" + (note + "\n" if note else "") + "Runs (command, profile, revision, versions):\n\n"
    return head + runs + "\n" + body


def resolve_arms(options: PairOptions) -> tuple[dict[str, str], list[tuple[str, str]]]:
    """(column key -> label, in column order; the pairs as keys) of `options`: a pair names an arm by its label
    or its key; one that names neither is a HarnessError."""
    arms = dict(options.arms) or {k: display_label(k) for pair in options.pairs for k in pair}
    by_name = {**{key: key for key in arms}, **{label: key for key, label in arms.items()}}
    unknown = [n for pair in options.pairs for n in pair if n not in by_name]
    if unknown:
        raise HarnessError(
            f"--pair names {', '.join(unknown)}, which no --arm is (labels: {', '.join(arms.values())}; "
            f"keys: {', '.join(arms)})"
        )
    return arms, [(by_name[a], by_name[b]) for a, b in options.pairs]


def pair_report(dirs: Sequence[str], options: PairOptions) -> str:
    """The paired decision's document (`document` of `tables`, then `metric_tables` where metrics are asked)."""
    arms, pairs = resolve_arms(options)
    rows = keyed_rows(dirs, options.tasks, list(arms))
    tasks = list(options.tasks) if options.tasks is not None else sorted(rows["task"].unique())
    costs = cell_seconds(rows, load_rates()) if options.seeds_needed else None
    body = tables(rows, arms, pairs, tasks, costs=costs)
    body += metric_tables(rows, arms, options.metrics) if options.metrics else ""
    return document(options.title, options.note, dirs, body)
