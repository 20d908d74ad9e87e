"""Which sub-tasks the agents of a manipspace grid finish: every evaluation episode of each finished cell, replayed.

  nice -n 10 .venv/bin/python reports/studies/manipspace_subtasks.py replay reports/runs/main-manipspace
  .venv/bin/python reports/studies/manipspace_subtasks.py table

`replay` replays each finished cell's final checkpoint on all its final evaluation's episodes (`harness rollouts`'
replay: the evaluation's own env seeds and batch rows, in the suite's waves), checks that the replay's successes
are the cell's final row's score, and writes one record per cell to reports/manipspace-subtasks/CELL.json: for
every episode, its evaluation task, whether it succeeded, and each goal condition (a cube at its target, a button
in its goal state, the drawer, the window) at the start and at the end. Cells with a record are skipped, so it
runs as cells finish; checkpoints are not committed, so it runs where the grid ran. `table` reads the records.

A condition the task starts with met is not the agent's doing: "needed" counts the conditions unmet at the
start, "made" those of them met at the end, "undone" those met at the start and not at the end.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from harness.grid import git_revision  # noqa: E402
from harness.registry import get_algorithm  # noqa: E402
from harness.report import paired_comparison  # noqa: E402
from harness.results import ResultsStore, cell_of, recorded_cells  # noqa: E402
from harness.rollouts import Episode, replay  # noqa: E402

RECORDS = ROOT / "reports" / "manipspace-subtasks"
ALGOS = ("gcbc", "gciql", "hiql", "rdhrl")  # the main table's order


def final_row(run_dir: Path, cell_id: str) -> dict:
    """The cell's last evaluation row."""
    last = max((run_dir / "rows" / cell_id).glob("*.json"))
    return json.loads(last.read_text())


def replay_cell(run_dir: Path, cell_id: str) -> dict:
    """Every episode of the cell's final evaluation, with its goal conditions at the start and the end."""
    row = final_row(run_dir, cell_id)
    episodes, _, step = replay(run_dir, cell_id, row["step"])
    successes = 100.0 * sum(e.success_step is not None for e in episodes) / len(episodes)
    if abs(successes - row["score"]) > 1e-9:
        raise SystemExit(f"{cell_id}: the replay scores {successes} at step {step}, its row {row['score']}")
    return record(run_dir, cell_id, row, step, episodes)


def record(run_dir: Path, cell_id: str, row: dict, step: int, episodes: list[Episode]) -> dict:
    """A replay's record: each episode's evaluation task, success step and goal conditions at the start and end."""
    return {
        "cell_id": cell_id,
        "run": run_dir.name,  # under reports/runs/
        "step": step,
        "row_score": row["score"],
        "git_revision": git_revision(ROOT),
        "episodes": [
            {"task": e.task, "success_step": e.success_step, "start": e.sub_tasks_start, "end": e.sub_tasks}
            for e in episodes
        ],
    }


def cmd_replay(run_dir: Path) -> None:
    store, cells = ResultsStore(run_dir), recorded_cells(run_dir)
    RECORDS.mkdir(exist_ok=True)
    for cell_id, spec in sorted(cells.items()):
        out = RECORDS / f"{cell_id}.json"
        if out.exists() or not store.is_done(cell_of(spec)):
            continue
        record = replay_cell(run_dir.resolve(), cell_id)
        out.write_text(json.dumps(record, indent=1) + "\n")
        print(f"{cell_id}: {record['row_score']:.0f} % at step {record['step']}, wrote {out.relative_to(ROOT)}")


def episodes_frame(records: list[dict]) -> pd.DataFrame:
    """One row per episode: task, algorithm, seed, evaluation task, success, and its needed / made / undone counts."""
    rows = []
    for rec in records:
        task, algo, seed = rec["cell_id"].split("__")
        for e in rec["episodes"]:
            start, end = e["start"], e["end"]
            rows.append(
                {
                    "task": task,
                    "algo": algo,
                    "seed": seed,
                    "eval_task": e["task"],
                    "success": 100.0 * (e["success_step"] is not None),
                    "needed": sum(not ok for ok in start.values()),
                    "made": sum(end[n] and not ok for n, ok in start.items()),
                    "undone": sum(ok and not end[n] for n, ok in start.items()),
                }
            )
    return pd.DataFrame(rows)


def markdown(frame: pd.DataFrame, index: list[str]) -> str:
    """Per `index`: success %, and per episode the needed, made and undone conditions (means over episodes)."""
    g = frame.groupby(index, sort=False, observed=True)
    table = pd.DataFrame(
        {
            "seeds": g["seed"].nunique(),
            "episodes": g.size(),
            "success %": g["success"].mean().round(1),
            "needed": g["needed"].mean().round(2),
            "made": g["made"].mean().round(2),
            "made / needed %": (100 * g["made"].sum() / g["needed"].sum()).round(1),
            "undone": g["undone"].mean().round(2),
        }
    ).reset_index()
    table["algo"] = [get_algorithm(a).display_name for a in table["algo"]]
    head = "| " + " | ".join(table.columns) + " |"
    rule = "|" + "|".join("---" if c in index else "---:" for c in table.columns) + "|"
    body = ["| " + " | ".join(str(v) for v in r) + " |" for r in table.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def conditions_markdown(records: list[dict]) -> str:
    """Per task, algorithm and goal condition: episodes needing it (unmet at the start), made, undone."""
    rows = []
    for rec in records:
        task, algo, _ = rec["cell_id"].split("__")
        for e in rec["episodes"]:
            for name, ok in e["start"].items():
                end = e["end"][name]
                made, undone = end and not ok, ok and not end
                rows.append(
                    {"task": task, "algo": algo, "condition": name, "needed": not ok, "made": made, "undone": undone}
                )
    frame = pd.DataFrame(rows)
    frame["algo"] = pd.Categorical(frame["algo"], [a for a in ALGOS if a in set(frame["algo"])])
    table = frame.groupby(["task", "algo", "condition"], sort=True, observed=True)[["needed", "made", "undone"]].sum()
    body = [
        f"| {t} | {get_algorithm(a).display_name} | {c} | {r.needed} | {r.made} | {r.undone} |"
        for (t, a, c), r in table.iterrows()
    ]
    return "\n".join(
        ["| task | algo | condition | episodes needing it | made | undone |", "|---|---|---|---:|---:|---:|", *body]
    )


def paired_markdown(frame: pd.DataFrame) -> str:
    """Each pair of algorithms, per task: the per-seed means of made and undone conditions, paired by seed
    (`harness.report.paired_comparison`: mean difference, 95 % CI and p of a paired t-test)."""
    per_seed = frame.groupby(["task", "algo", "seed"], observed=True)[["made", "undone"]].mean().reset_index()
    per_seed["overrides"] = ""
    algos = [a for a in ALGOS if a in set(per_seed["algo"])]
    lines = ["| task | a - b | pairs | made: difference (95 % CI), p | undone: difference (95 % CI), p |"]
    lines.append("|---|---|---:|---:|---:|")
    for i, a in enumerate(algos):
        for b in algos[i + 1 :]:
            both = per_seed[per_seed["algo"].isin([a, b])]
            made, undone = (paired_comparison(both.rename(columns={m: "score"}), a, b) for m in ("made", "undone"))
            for m, u in zip(made.itertuples(), undone.itertuples()):
                name = f"{get_algorithm(a).display_name} - {get_algorithm(b).display_name}"
                lines.append(f"| {m.task} | {name} | {m.pairs} | {paired_text(m)} | {paired_text(u)} |")
    return "\n".join(lines)


def paired_text(line: object) -> str:
    """One `paired_comparison` line as "+d [low, high], p = P", or why there is no test."""
    if pd.isna(line.p_value):  # paired_comparison: one pair, or every difference the same
        why = "1 pair" if line.pairs < 2 else "every difference the same"
        return f"{line.mean_diff:+.2f} ({why}: no test)"
    return f"{line.mean_diff:+.2f} [{line.ci_low:+.2f}, {line.ci_high:+.2f}], p = {line.p_value:.3f}"


def cmd_table() -> None:
    records = [json.loads(p.read_text()) for p in sorted(RECORDS.glob("*.json"))]
    if not records:
        raise SystemExit(f"no records under {RECORDS.relative_to(ROOT)}: run `replay RUN_DIR` first")
    frame = episodes_frame(records)
    frame["algo"] = pd.Categorical(frame["algo"], [a for a in ALGOS if a in set(frame["algo"])])
    frame = frame.sort_values(["task", "algo", "eval_task"], kind="stable")
    print("Per task and algorithm (every final-evaluation episode of every seed):\n")
    print(markdown(frame, ["task", "algo"]))
    print("\nPer evaluation task:\n")
    print(markdown(frame, ["task", "eval_task", "algo"]))
    print("\nPer goal condition (counts over every final-evaluation episode of every seed):\n")
    print(conditions_markdown(records))
    print("\nMade and undone conditions per episode, per-seed means paired by seed:\n")
    print(paired_markdown(frame.assign(algo=frame["algo"].astype(str))))
    revs = sorted({r["git_revision"] for r in records})
    print(f"\nReplayed at {', '.join(revs)} from {', '.join(sorted({'reports/runs/' + r['run'] for r in records}))}.")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    sub.add_parser("replay").add_argument("run_dir", type=Path)
    sub.add_parser("table")
    args = parser.parse_args()
    if args.cmd == "replay":
        cmd_replay(args.run_dir)
    else:
        cmd_table()


if __name__ == "__main__":
    main()
