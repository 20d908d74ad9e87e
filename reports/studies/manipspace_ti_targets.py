"""What RD-HRL's decision-level target g^TI is on a manipspace task, beside the data, and how much each agent moves.

  nice -n 10 .venv/bin/python reports/studies/manipspace_ti_targets.py reports/runs/main-manipspace \\
      scene-play__rdhrl__seed0 --step 200000 --episodes 50 --compare scene-play__hiql__seed0

Replays the cell's evaluation episodes at `--step` (`harness.rollouts.replay`, every observation dim kept) and
writes reports/manipspace-ti-targets/CELL-STEP.json and prints it as Markdown:

- whether g^TI is a state the data holds: the distance from a point to its nearest of 50,000 dataset states
  (each dim divided by its std over the data; sklearn's NearestNeighbors), median and 90th percentile, over the
  goal dims (`task` of the dataset's feature sets: what success is judged on) and over every dim, for 1,000
  held-out dataset states, the episodes' goals, the agent's states and g^TI (every 10th step of each);
- the dims on which g^TI is farthest from the state it was set in (mean |g^TI - s| / std);
- per cell (the RD-HRL cell and each `--compare` cell, the same episodes): the effector's path length and how
  much each object moved (summed absolute change of the cube's xyz, the button states, drawer and window), and
  the RD-HRL cell minus each `--compare` cell paired by episode (mean difference, 95% CI, paired t-test p).
Checkpoints are not committed, so it runs where the grid ran.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.neighbors import NearestNeighbors

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from harness.grid import git_revision  # noqa: E402
from harness.registry import get_suite  # noqa: E402
from harness.report import POOLED, paired_comparison  # noqa: E402
from harness.rollouts import Episode, load_cell, replay  # noqa: E402
from suites.manipspace import parse_task  # noqa: E402

RECORDS = ROOT / "reports" / "manipspace-ti-targets"
REFERENCE, HELD_OUT, EVERY = 50_000, 1_000, 10
ARM = [f"joint{i} pos" for i in range(6)] + [f"joint{i} vel" for i in range(6)]
ARM += ["effector x", "effector y", "effector z", "effector yaw cos", "effector yaw sin", "gripper opening"]
ARM += ["gripper contact"]
EFFECTOR = [12, 13, 14]


def dim_names(task: str) -> list[str]:
    """A name per observation dim, in `suites.manipspace.observation_layout`'s order."""
    env, _ = parse_task(task)
    names = list(ARM)
    for c in range(env.cubes):
        names += [f"cube{c} {p}" for p in ("x", "y", "z", "qw", "qx", "qy", "qz", "yaw cos", "yaw sin")]
    for b in range(env.buttons):
        names += [f"button{b} {p}" for p in ("state 0", "state 1", "pos", "vel")]
    if env.drawer_and_window:
        names += ["drawer pos", "drawer vel", "window pos", "window vel"]
    return names


def object_groups(task: str) -> dict[str, list[int]]:
    """The dims each object's motion is summed over: cube xyz, button state one-hots, drawer and window positions."""
    names = dim_names(task)
    wanted = {
        "cubes": lambda n: n.startswith("cube") and n[-1] in "xyz" and " q" not in n,
        "buttons": lambda n: n.startswith("button") and "state" in n,
        "drawer": lambda n: n == "drawer pos",
        "window": lambda n: n == "window pos",
    }
    groups = {g: [i for i, n in enumerate(names) if test(n)] for g, test in wanted.items()}
    return {g: d for g, d in groups.items() if d}


def nearest(
    reference: np.ndarray, dims: list[int], scale: np.ndarray, points: dict[str, np.ndarray]
) -> dict[str, list[float]]:
    """Per set of points: the median and 90th percentile of each point's distance to its nearest reference
    state on `dims` (std units); one index over the reference for all of them."""
    index = NearestNeighbors(n_neighbors=1).fit(reference[:, dims] / scale[dims])
    return {
        name: [round(float(v), 2) for v in np.percentile(index.kneighbors(p[:, dims] / scale[dims])[0][:, 0], [50, 90])]
        for name, p in points.items()
    }


def per_episode(episodes: list[Episode], groups: dict[str, list[int]]) -> dict[str, np.ndarray]:
    """Per episode: success, the effector's path length and each object group's summed absolute change."""

    def moved(e: Episode, dims: list[int]) -> float:
        return float(np.abs(np.diff(e.xy[:, dims], axis=0)).sum())

    out = {"success %": np.array([100.0 * (e.success_step is not None) for e in episodes])}
    out["effector path"] = np.array(
        [np.linalg.norm(np.diff(e.xy[:, EFFECTOR], axis=0), axis=1).sum() for e in episodes]
    )
    return out | {g: np.array([moved(e, d) for e in episodes]) for g, d in groups.items()}


def activity(measures: dict[str, np.ndarray]) -> dict[str, float]:
    """Means per episode of `per_episode`'s measures, and in how many episodes each object group moved."""
    out = {k: float(v.mean()) for k, v in measures.items()}
    groups = [k for k in measures if k not in ("success %", "effector path")]
    out |= {f"episodes moving {g}": int((measures[g] > 1e-3).sum()) for g in groups}
    return {k: round(v, 3) for k, v in out.items()}


def paired_by_episode(mine: dict[str, np.ndarray], theirs: dict[str, np.ndarray]) -> dict[str, list[float]]:
    """Per measure, mine - theirs over the same episodes (same evaluation task and env seed): the mean
    difference, its 95% CI and the p-value of a paired t-test (`harness.report.paired_comparison`)."""
    rows = [
        {"task": m, "algo": who, "overrides": "", "seed": k, "score": float(v)}
        for who, measures in (("a", mine), ("b", theirs))
        for m, values in measures.items()
        for k, v in enumerate(values)
    ]
    lines = paired_comparison(pd.DataFrame(rows), "a", "b")
    lines = lines[lines["task"] != POOLED].set_index("task")
    return {m: [round(float(x), 4) for x in lines.loc[m, ["mean_diff", "ci_low", "ci_high", "p_value"]]] for m in mine}


def target_record(episodes: list[Episode], observations: np.ndarray, goal_dims: list[int], task: str) -> dict:
    """The nearest-neighbour distances of held-out states, goals, agent states and g^TI, and g^TI's largest gaps."""
    rng = np.random.default_rng(0)
    pick = rng.choice(len(observations), REFERENCE + HELD_OUT, replace=False)
    reference, held_out = observations[pick[:REFERENCE]], observations[pick[REFERENCE:]]
    scale = observations.std(axis=0) + 1e-6
    points = {
        "held-out dataset states": held_out,
        "goals": np.stack([e.goal_xy for e in episodes]),
        "agent states": np.concatenate([e.xy[::EVERY] for e in episodes]),
        "g^TI": np.concatenate([e.targets["g^TI"][::EVERY] for e in episodes]),
    }
    every = list(range(observations.shape[1]))
    on_goal, on_all = nearest(reference, goal_dims, scale, points), nearest(reference, every, scale, points)
    distances = {name: {"goal dims": on_goal[name], "all dims": on_all[name]} for name in points}
    targets = np.concatenate([e.targets["g^TI"] for e in episodes])
    states = np.concatenate([e.xy for e in episodes])
    gap = np.abs(targets - states).mean(axis=0) / scale
    names = dim_names(task)
    return {
        "nearest_dataset_state": distances,
        "largest_gaps": [[names[i], round(float(gap[i]), 2)] for i in np.argsort(-gap)[:8]],
    }


def paired_text(diff: float, low: float, high: float, p: float) -> str:
    """ "+1.00 [+0.20, +1.80], p = 0.0123"; without a p-value (every episode's difference the same): no test."""
    if np.isnan(p):
        return f"{diff:+.2f} (every difference the same: no test)"
    return f"{diff:+.2f} [{low:+.2f}, {high:+.2f}], " + ("p < 0.0001" if p < 1e-4 else f"p = {p:.3g}")


def markdown(record: dict) -> str:
    lines = [f"{record['cell_id']} at step {record['step']}, {record['episodes']} evaluation episodes", ""]
    lines += ["| points | goal dims: median | goal dims: 90th pct | all dims: median | all dims: 90th pct |"]
    lines += ["|---|---:|---:|---:|---:|"]
    for name, d in record["nearest_dataset_state"].items():
        lines += [f"| {name} | {d['goal dims'][0]} | {d['goal dims'][1]} | {d['all dims'][0]} | {d['all dims'][1]} |"]
    lines += ["", "g^TI's largest mean |g^TI - s| / std: " + ", ".join(f"{n} {v}" for n, v in record["largest_gaps"])]
    columns = list(next(iter(record["activity"].values())))
    lines += ["", "| cell | " + " | ".join(columns) + " |", "|---|" + "---:|" * len(columns)]
    lines += [f"| {c} | " + " | ".join(str(a[k]) for k in columns) + " |" for c, a in record["activity"].items()]
    for other, tests in record["paired_by_episode"].items():
        lines += ["", f"{record['cell_id']} - {other}, paired by episode: mean difference [95% CI], p (paired t-test)"]
        lines += [f"- {m}: " + paired_text(d, lo, hi, p) for m, (d, lo, hi, p) in tests.items()]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("cell")
    parser.add_argument("--step", type=int, required=True)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--compare", nargs="*", default=[], help="cells replayed on the same episodes for activity")
    args = parser.parse_args()
    run_dir = args.run_dir.resolve()
    cell, _ = load_cell(run_dir, args.cell)
    every = slice(None)
    episodes, _, step = replay(run_dir, args.cell, args.step, args.episodes, dims=every)
    dataset = get_suite(cell.suite).dataset(cell.task, cell.profile)
    groups = object_groups(cell.task)
    record = {
        "cell_id": args.cell,
        "run": run_dir.name,
        "step": step,
        "episodes": len(episodes),
        "git_revision": git_revision(ROOT),
        **target_record(episodes, np.asarray(dataset.observations), dataset.meta["feature_sets"]["task"], cell.task),
        "activity": {args.cell: activity(mine := per_episode(episodes, groups))},
        "paired_by_episode": {},
    }
    for other in args.compare:
        theirs, _, their_step = replay(run_dir, other, args.step, args.episodes, dims=every)
        name = f"{other} (step {their_step})"
        record["activity"][name] = activity(measures := per_episode(theirs, groups))
        record["paired_by_episode"][name] = paired_by_episode(mine, measures)
    RECORDS.mkdir(exist_ok=True)
    out = RECORDS / f"{args.cell}-{step}.json"
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(markdown(record))
    print(f"\nwrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
