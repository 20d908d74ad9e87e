"""Does RD-HRL fail on a manipspace task because g^TI is not a state the data holds? Its g^TI moved onto the data.

  nice -n 10 .venv/bin/python reports/studies/manipspace_ti_projection.py replay reports/runs/main-manipspace \\
      scene-play__rdhrl__seed0 --compare scene-play__hiql__seed0
  .venv/bin/python reports/studies/manipspace_ti_projection.py table

`manipspace_ti_targets.py` finds the TI head's g^TI (a Gaussian mean) off the data. This replays the cell's final
evaluation episodes (`harness.rollouts.replay`: the evaluation's env seeds and batch rows) with every g^TI replaced,
as it is planned, by the nearest region entry state of the data (the states TI is trained to predict, Eq. 10; each
dim divided by its std over the entries): RD-HRL's acting-only `ti_project=nearest-entry`, on the trained
parameters (`harness reevaluate ... --set rdhrl.ti_project=nearest-entry` gives the same agent's whole curve), and
writes reports/manipspace-ti-projection/CELL-STEP.json in `manipspace_subtasks.py`'s record format. It prints,
paired by episode (`harness.report.paired_comparison`: mean difference, 95 % CI, paired t-test p), success and the
goal conditions made and undone of the projected agent minus the cell as it acted (its `manipspace-subtasks/`
record) and minus each `--compare` cell's record. Checkpoints are not committed, so `replay` runs where the grid
ran; `table` reads the records: success per seed, projected minus as acted and minus HIQL's same seed, paired by seed;
and, where reports/runs/manipspace-rdhrl-ti-project has rows, the same comparisons of the whole curve.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import manipspace_subtasks as subtasks  # noqa: E402  (siblings in reports/studies/, the script's dir)
import manipspace_ti_targets as targets  # noqa: E402

from harness.report import final_scores, paired_comparison  # noqa: E402
from harness.results import load_results  # noqa: E402
from harness.rollouts import replay  # noqa: E402

RECORDS = ROOT / "reports" / "manipspace-ti-projection"
SUBTASKS = ROOT / "reports" / "manipspace-subtasks"
MEASURES = ("success", "made", "undone")
PROJECTED = {"ti_project": "nearest-entry"}  # RD-HRL's acting-only field (algorithms.rdhrl.acting)
RUNS = ROOT / "reports" / "runs"
REEVALUATED = RUNS / "manipspace-rdhrl-ti-project"  # harness reevaluate RUNS/main-manipspace --set rdhrl.ti_project=...
VARIANT = "rdhrl[ti_project=nearest-entry]"


def replay_projected(run_dir: Path, cell_id: str) -> dict:
    """The cell's final evaluation episodes acted with the projected g^TI, as a `manipspace-subtasks` record."""
    row = subtasks.final_row(run_dir, cell_id)
    episodes, _, step = replay(run_dir, cell_id, row["step"], acting=PROJECTED)
    projected = {"projected": "g^TI -> nearest region entry state (std units over the entries)"}
    return {**subtasks.record(run_dir, cell_id, row, step, episodes), **projected}


def paired_lines(projected: dict, other: dict, name: str) -> list[str]:
    """Projected minus `other`, paired by episode (the same evaluation episodes, in the same order;
    `manipspace_ti_targets.py`'s `paired_by_episode`)."""
    a, b = subtasks.episodes_frame([projected]), subtasks.episodes_frame([other])
    if list(a["eval_task"]) != list(b["eval_task"]):
        raise SystemExit(f"{other['cell_id']}'s record holds other episodes than the replay's")
    tests = targets.paired_by_episode({m: a[m].to_numpy() for m in MEASURES}, {m: b[m].to_numpy() for m in MEASURES})
    return [
        f"| {name} | {m} | {a[m].mean():.2f} | {b[m].mean():.2f} | {len(a)} | {targets.paired_text(*tests[m])} |"
        for m in MEASURES
    ]


def per_seed_lines(records: list[dict]) -> list[str]:
    """Success of the projected agent minus the cell as it acted and minus HIQL's same seed, per seed means
    paired by seed (the unit of a method comparison)."""
    rows = []
    for rec in records:
        task, _, seed = rec["cell_id"].split("__")
        hiql = SUBTASKS / f"{task}__hiql__{seed}.json"
        named = [("projected", rec), ("as acted", json.loads((SUBTASKS / f"{rec['cell_id']}.json").read_text()))]
        named += [("HIQL", json.loads(hiql.read_text()))] if hiql.exists() else []
        for label, r in named:
            success = subtasks.episodes_frame([r])["success"].mean()
            rows.append({"algo": label, "task": task, "seed": seed, "overrides": "", "score": success})
    frame = pd.DataFrame(rows)
    lines = []
    for other in ("as acted", "HIQL"):
        for line in paired_comparison(frame, "projected", other).itertuples():
            lines.append(f"| {line.task} | projected - {other} | {line.pairs} | {subtasks.paired_text(line)} |")
    return lines


def reevaluated_lines() -> list[str]:
    """The projected agent at every evaluation step (REEVALUATED's rows, finished cells only): its final score and
    its mean over the evaluations minus the cells as they acted and minus HIQL's, per-seed scores paired by seed."""
    rows = load_results([REEVALUATED, f"{RUNS / 'main-manipspace'}:rdhrl,hiql"])
    rows = rows[rows["task"].isin(set(rows.loc[rows["overrides"] != "", "task"]))]  # the tasks REEVALUATED has
    lines = []
    for mode in ("final", "mean"):
        scores = final_scores(rows, mode)
        scores = scores[scores["finished"]]
        for other, name in (("rdhrl", "as acted"), ("hiql", "HIQL")):
            for line in paired_comparison(scores, VARIANT, other).itertuples():
                lines.append(
                    f"| {line.task} | {mode} | projected - {name} | {line.pairs} | {subtasks.paired_text(line)} |"
                )
    return lines


def cmd_replay(run_dir: Path, cell_id: str, compare: list[str]) -> None:
    record = replay_projected(run_dir.resolve(), cell_id)
    RECORDS.mkdir(exist_ok=True)
    out = RECORDS / f"{cell_id}-{record['step']}.json"
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"{cell_id} at step {record['step']}, g^TI projected onto the data: wrote {out.relative_to(ROOT)}\n")
    print("| projected minus | measure | projected | other | pairs | difference (95 % CI), p |")
    print("|---|---|---:|---:|---:|---:|")
    for other_id in [cell_id, *compare]:
        other = json.loads((SUBTASKS / f"{other_id}.json").read_text())
        print("\n".join(paired_lines(record, other, other_id + (" as it acted" if other_id == cell_id else ""))))
    print(f"\nReplayed at {record['git_revision']} from reports/runs/{record['run']}.")


def cmd_table() -> None:
    records = [json.loads(p.read_text()) for p in sorted(RECORDS.glob("*.json"))]
    if not records:
        raise SystemExit(f"no records under {RECORDS.relative_to(ROOT)}: run `replay RUN_DIR CELL` first")
    print("Success (%) of the projected agent, per-seed means paired by seed:\n")
    print("| task | a - b | pairs | difference (95 % CI), p |\n|---|---|---:|---:|")
    print("\n".join(per_seed_lines(records)))
    revs = sorted({r["git_revision"] for r in records})
    print(f"\nReplayed at {', '.join(revs)} from {', '.join(sorted({'reports/runs/' + r['run'] for r in records}))}.")
    if (REEVALUATED / "rows").is_dir():
        print(
            f"\nThe same agent at every evaluation ({REEVALUATED.relative_to(ROOT)}, `harness reevaluate`): its final"
        )
        print("score and its mean over the evaluations (`--mode mean`), per-seed scores paired by seed:\n")
        print("| task | score | a - b | pairs | difference (95 % CI), p |\n|---|---|---|---:|---:|")
        print("\n".join(reevaluated_lines()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    replay_args = sub.add_parser("replay")
    replay_args.add_argument("run_dir", type=Path)
    replay_args.add_argument("cell_id")
    replay_args.add_argument("--compare", action="append", default=[], help="a cell with a manipspace-subtasks record")
    sub.add_parser("table")
    args = parser.parse_args()
    if args.cmd == "replay":
        cmd_replay(args.run_dir, args.cell_id, args.compare)
    else:
        cmd_table()


if __name__ == "__main__":
    main()
