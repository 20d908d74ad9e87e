"""Where the categorical TI's concrete g^TI lands for the region it should choose, by entry rule.

Usage: .venv/bin/python reports/studies/ti-entry-placement.py TASK [TASK ...] [--suite S] [--profile cpu] [--batches 8]

For RD-HRL's categorical head at the task's resolved config, it draws training batches with
`rdhrl.sample` and takes the rows whose TI target s_z is a region entry (not the goal). For the
*true* region of each such row (its label), it places g^TI by each rule, `rdhrl.nearest_entry` (the
region's entry in the data nearest s_t in the cluster features) and `rdhrl.medoid_entry` (the
region's one representative entry), and prints, in the maze plane: the mean distance of each from
s_z, from s_t, and the share of each inside a wall cell. No training: it measures the placement
rule alone, given the right region. TRE runs with the task's settings (as `harness data view`).
"""

from __future__ import annotations

import argparse
import dataclasses

import jax
import numpy as np

from algorithms import rdhrl
from harness.cell import prepare, resolve_config
from harness.data.maze import maze_of, plane_dims
from harness.data.samplers import device_tables
from harness.data.views import in_wall
from harness.plugin import Spec
from harness.registry import get_algorithm, get_suite
from harness.results import Cell


def placement(task: str, suite: str, profile: str, batches: int) -> list[str]:
    config = dataclasses.replace(resolve_config(Cell(suite, task, "rdhrl", 0, profile)), ti_head="categorical")
    data = get_suite(suite).dataset(task, profile)
    prep = prepare(get_algorithm("rdhrl"), data, config)
    state = rdhrl.init(jax.random.PRNGKey(0), Spec(data.obs_dim, data.action_dim, prep.info), config)
    tables = device_tables(data, dict(prep.tables))
    dims, maze = plane_dims(data), maze_of(data.meta)
    rows: dict[str, list[np.ndarray]] = {"s_t": [], "s_z": [], "nearest": [], "medoid": []}
    for k in range(batches):
        batch = rdhrl.sample(jax.random.PRNGKey(k), tables, config)
        keep = np.asarray((batch["ti_valid"] > 0) & (batch["ti_to_goal"] == 0))
        obs, label = batch["observations"][keep], batch["ti_label"][keep]
        rows["s_t"].append(np.asarray(obs))
        rows["s_z"].append(np.asarray(batch["ti_targets"][keep]))
        rows["nearest"].append(np.asarray(rdhrl.nearest_entry(state, obs, label)))
        rows["medoid"].append(np.asarray(rdhrl.medoid_entry(state, label)))
    xy = {k: np.concatenate(v)[:, dims] for k, v in rows.items()}
    lines = [
        f"{task} ({profile}): {prep.info['n_regions']} regions, {prep.info['n_entries']} entries; "
        f"{len(xy['s_t'])} region-target rows of {batches} batches; mean |s_z - s_t| = "
        f"{np.linalg.norm(xy['s_z'] - xy['s_t'], axis=1).mean():.2f}",
        "| rule | mean distance from s_z | median | mean distance from s_t | in a wall cell |",
        "|---|---:|---:|---:|---:|",
    ]
    for rule in ("nearest", "medoid"):
        err = np.linalg.norm(xy[rule] - xy["s_z"], axis=1)
        walls = f"{in_wall(xy[rule], maze).mean():.1%}" if maze is not None else "n/a"
        far = np.linalg.norm(xy[rule] - xy["s_t"], axis=1).mean()
        lines.append(f"| {rule} | {err.mean():.2f} | {np.median(err):.2f} | {far:.2f} | {walls} |")
    return lines


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("tasks", nargs="+")
    p.add_argument("--suite", default="pointmaze")
    p.add_argument("--profile", default="cpu")
    p.add_argument("--batches", type=int, default=8)
    args = p.parse_args()
    for task in args.tasks:
        print("\n".join(placement(task, args.suite, args.profile, args.batches)), flush=True)


if __name__ == "__main__":
    main()
