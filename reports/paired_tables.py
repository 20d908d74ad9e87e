"""Tables of a paired decision for the reports/make-*.sh scripts: arms (columns of `harness report`,
e.g. `hiql` or `rdhrl[ti_head=categorical]`) from committed run dirs, seeds paired by seed id.

  python reports/paired_tables.py --title T --arm KEY=LABEL ... --pair A,B ... --tasks t1,t2 [--metric M ...] DIR ...

A DIR may be `DIR:algo,...` (those algorithms' cells only) and may end in `@task,...` (those tasks' cells only).

Prints Markdown: the runs' provenance; for the final evaluation and for the mean over evaluations,
each (task, seed)'s score per arm, then per task each arm's mean ± std and each pair's paired
difference with its 95 % CI and p (paired t-test); each evaluation goal's success at the end; the
learning curves. Only finished cells are scored; unfinished ones are counted.

reports/make-hiql-target.sh calls `document` and `tables` itself: its arms are the dirs its rows come from, not
configs, so it keys its rows before the tables are drawn.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from harness.report import POOLED, final_scores, paired_comparison  # noqa: E402
from harness.report.columns import with_keys  # noqa: E402
from harness.report.provenance import provenance  # noqa: E402
from harness.results import load_results  # noqa: E402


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


def keyed_rows(dirs: Sequence[str], tasks: Sequence[str], arms: Sequence[str]) -> pd.DataFrame:
    """The rows of `dirs` (those that exist) on `tasks`, with their column key, of the arms asked for. Each dir
    is read on its own, so a cell re-run in a second dir (to prove a committed seed reproduces) is allowed
    and counts once (`without_reruns`); `DIR@task,...` takes only those tasks' cells from DIR."""
    rows = pd.concat([dir_rows(d) for d in dirs if present([d])], ignore_index=True)
    rows = with_keys(rows[rows["task"].isin(tasks)])
    return without_reruns(rows[rows["key"].isin(arms)])


def without_reruns(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (cell, step), the first dir's: a cell found in two dirs must agree in every field but the
    timings, the node and the dir, or this stops."""
    ident = ["cell_id", "step"]
    ignored = {"node", "run_dir", "wall_time_s", *(c for c in rows.columns if c.startswith("time/"))}
    compared = [c for c in rows.columns if c not in ignored]
    dup = rows[rows.duplicated(ident, keep=False)]
    differ = dup.astype(str).groupby(ident)[compared].nunique().gt(1).any(axis=1)
    if differ.any():
        raise SystemExit(f"a re-run cell's rows differ from its first run's: {sorted(set(differ[differ].index))}")
    return rows.drop_duplicates(ident, keep="first")


def _score_lines(
    scores: pd.DataFrame, arms: dict[str, str], pairs: Sequence[tuple[str, str]], pooled: bool
) -> list[str]:
    out = ["| task | seed | " + " | ".join(arms.values()) + " |", "|---|---:|" + "---:|" * len(arms)]
    wide = scores.pivot_table(index=["task", "seed"], columns="key", values="score").reindex(columns=list(arms))
    out += [f"| {t} | {s} | " + " | ".join(_num(v) for v in r) + " |" for (t, s), r in wide.iterrows()]
    out += ["", "| task | " + " | ".join(f"{lab} (mean ± std, n)" for lab in arms.values()) + " |"]
    out += ["|---|" + "---:|" * len(arms)]
    parts = [*scores.groupby("task"), *([(POOLED, scores)] if pooled and scores["task"].nunique() > 1 else [])]
    for task, part in parts:
        stats = [part.loc[part["key"] == k, "score"].agg(["mean", "std", "count"]) for k in arms]
        out.append(
            f"| {task} | "
            + " | ".join(f"{_num(s['mean'])} ± {_num(s['std'])} ({s['count']:.0f})" for s in stats)
            + " |"
        )
    out += ["", "| task | pair | pairs | mean difference (95% CI) | p |", "|---|---|---:|---:|---:|"]
    for a, b in pairs:
        if not {a, b} <= set(scores["key"]):
            continue
        for r in paired_comparison(scores, a, b).itertuples():
            ci = "" if pd.isna(r.ci_low) else f" [{r.ci_low:+.1f}, {r.ci_high:+.1f}]"
            p = "–" if pd.isna(r.p_value) else f"{r.p_value:.3f}"
            out.append(f"| {r.task} | {arms[a]} − {arms[b]} | {r.pairs} | {r.mean_diff:+.1f}{ci} | {p} |")
    return out


def _num(value: float) -> str:
    return "–" if pd.isna(value) else f"{value:.1f}"


def tables(
    rows: pd.DataFrame,
    arms: dict[str, str],
    pairs: Sequence[tuple[str, str]],
    tasks: Sequence[str],
    pooled: bool = False,
) -> str:
    """The score, goal and curve tables of `rows` (with their `key`); `pooled`: each arm's mean ± std over every
    task too, beside the pooled pairs' line (fit where the arms ran the same tasks and seeds)."""
    out = []
    for mode, title in (("final", "the final evaluation"), ("mean", "the mean over the evaluations")):
        scores = with_keys(final_scores(rows.drop(columns="key"), mode))
        unfinished = scores[~scores["finished"].astype(bool)]
        out += [f"\n## Scored by {title}\n"]
        if len(unfinished):
            out += [f"Unfinished cells left out: {len(unfinished)} ({', '.join(sorted(set(unfinished['key'])))}).\n"]
        out += _score_lines(scores[scores["finished"].astype(bool)], arms, pairs, pooled)
    final = rows[rows["final"].astype(bool)]
    goals = sorted(c for c in rows.columns if c.startswith("task/"))
    out += ["\n## Per evaluation goal at the final evaluation (mean success over seeds, %)\n"]
    out += ["| task | arm | seeds | " + " | ".join(g.removeprefix("task/") for g in goals) + " |"]
    out += ["|---|---|---:|" + "---:|" * len(goals)]
    for (task, key), part in final.groupby(["task", "key"]):
        out.append(f"| {task} | {arms[key]} | {len(part)} | " + " | ".join(_num(part[g].mean()) for g in goals) + " |")
    out += ["\n## Learning curves (mean over seeds at each evaluation; n seeds)\n"]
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
    return "\n".join(out)


def metric_tables(rows: pd.DataFrame, arms: dict[str, str], metrics: Sequence[str]) -> str:
    """Each training metric (a row column without its "metric/" prefix) per task and arm: mean ± std over seeds at
    each evaluation step (n seeds), so a diagnostic is read beside the scores."""
    out = ["\n## Training metrics (mean ± std over seeds at each evaluation; n seeds)\n"]
    for metric in metrics:
        column = f"metric/{metric}"
        if column not in rows.columns:
            out += [f"{metric}: in no row.\n"]
            continue
        stats = rows.groupby(["task", "key", "step"])[column].agg(["mean", "std", "count"]).reset_index()
        for task, part in stats.groupby("task"):
            keys = [k for k in arms if (part["key"] == k).any() and part.loc[part["key"] == k, "count"].sum() > 0]
            out += [f"{metric}, {task}:\n", "| step | " + " | ".join(arms[k] for k in keys) + " |"]
            out += ["|---:|" + "---:|" * len(keys)]
            for step, at in part.groupby("step"):
                by_key = at.set_index("key")
                cells = [
                    f"{by_key.loc[k, 'mean']:.2f} ± {by_key.loc[k, 'std']:.2f} ({by_key.loc[k, 'count']:.0f})"
                    if k in by_key.index and by_key.loc[k, "count"] > 0
                    else "–"
                    for k in keys
                ]
                out.append(f"| {step} | " + " | ".join(cells) + " |")
            out.append("")
    return "\n".join(out)


def document(title: str, note: str, dirs: Sequence[str], body: str) -> str:
    """The whole Markdown: the title, the note, the provenance of `dirs` (those with rows), then `body` (`tables`)."""
    runs = "\n".join(f"- {line}" for line in provenance(present(dirs)))
    head = f"# {title}\n\n" + (note + "\n" if note else "") + "Runs (command, profile, revision, versions):\n\n"
    return head + runs + "\n" + body


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dirs", nargs="+")
    p.add_argument("--title", required=True)
    p.add_argument("--note", default="")
    p.add_argument("--arm", action="append", required=True, help="KEY=LABEL, in column order")
    p.add_argument("--pair", action="append", default=[], help="A,B: the paired difference A - B (labels)")
    p.add_argument("--tasks", required=True)
    p.add_argument("--metric", action="append", default=[], help="a training metric to tabulate (no metric/ prefix)")
    args = p.parse_args()
    arms = {a.rsplit("=", 1)[0]: a.rsplit("=", 1)[1] for a in args.arm}
    by_label = {label: key for key, label in arms.items()}
    pairs = [tuple(by_label[x] for x in pair.split(",")) for pair in args.pair]
    tasks = args.tasks.split(",")
    rows = keyed_rows(args.dirs, tasks, list(arms))
    body = tables(rows, arms, pairs, tasks) + (metric_tables(rows, arms, args.metric) if args.metric else "")
    print(document(args.title, args.note, args.dirs, body))


if __name__ == "__main__":
    main()
