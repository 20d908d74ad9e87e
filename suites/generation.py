"""What the suites that generate their own data share: per-episode seeds, parallel episode workers with a
progress bar, and the cache under $HARNESS_HOME with OGBench-format npz files beside it.

A generating suite writes a worker `worker(job) -> dict of arrays` over a list of episodes (one row per
stored state, `terminals` True on each episode's last one); `run_episode_jobs` runs the jobs in worker
processes (or in this one) and concatenates their arrays in job order, so the result does not depend on
the number of workers as long as every episode draws its randomness from `episode_seed` alone.
`cached_dataset` returns the cached harness npz, or makes the data, writes the OGBench-format file of
every split (`<stem>-ogbench.npz`, `<stem>-ogbench-val.npz`, ...) and then the harness npz; a damaged
cached file is named in one line and generated again.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from harness.data.dataset import GoalDataset, from_trajectory_arrays
from harness.errors import DatasetError

OGBENCH_KEYS = ("observations", "actions", "terminals")  # the rest of a split's arrays are per-state extras
Arrays = dict[str, np.ndarray]


def episode_seed(task: str, seed: int, episode: int, attempt: int = 0) -> int:
    """The seed of one episode of `task` (of data seed `seed`); `attempt` > 0: a retry of that episode."""
    text = f"{task}|{seed}|{episode}" + (f"|{attempt}" if attempt else "")
    return int.from_bytes(text.encode(), "little") % (2**32 - 1)


def worker_count(workers: int | None) -> int:
    return workers or min(os.cpu_count() or 1, 8)


def episode_chunks(num_episodes: int, workers: int, most: int = 50) -> list[list[int]]:
    """Episode indices in jobs of at most `most`, about 4 jobs per worker (so a slow job does not hold the rest)."""
    chunk = max(1, min(most, num_episodes // (4 * workers) or 1))
    return [list(range(s, min(s + chunk, num_episodes))) for s in range(0, num_episodes, chunk)]


def run_episode_jobs(
    worker: Callable[[Any], Arrays],
    jobs: Sequence[Any],
    total_steps: int,
    desc: str,
    workers: int,
    progress: bool = True,
    initializer: Callable[[], None] | None = None,
) -> Arrays:
    """Run `worker` on every job (in `workers` spawned processes, or here if 1), with a progress bar in
    stored states; the jobs' arrays concatenated in job order."""
    bar = tqdm(total=total_steps, desc=desc, unit="step", disable=not progress)
    parts = []
    with ExitStack() as stack:
        if workers == 1:
            results = map(worker, jobs)
        else:
            context = multiprocessing.get_context("spawn")
            pool = stack.enter_context(ProcessPoolExecutor(workers, mp_context=context, initializer=initializer))
            results = pool.map(worker, jobs)
        for part in results:
            parts.append(part)
            bar.update(len(part["terminals"]))
    bar.close()
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def ogbench_path(path: Path, split: str = "") -> Path:
    """The OGBench-format file beside the harness cache file `path` (`split` "-val": its validation file;
    OGBench finds it by replacing `.npz` with `-val.npz`)."""
    return path.with_name(f"{path.stem}-ogbench{split}.npz")


def cached_dataset(
    path: Path,
    meta: dict[str, Any],
    goal_dims: tuple[int, ...] | None,
    make: Callable[[], dict[str, Arrays]],
) -> GoalDataset:
    """The cached dataset at `path`, else `make()`'s: {split: OGBench-format arrays}, "" the training split
    (the dataset returned; its arrays other than OGBENCH_KEYS become extras), others written beside it only."""
    if path.exists():
        try:
            return GoalDataset.load_npz(path, meta=meta)
        except DatasetError as exc:  # a file we generated: make it again (a user's file is never deleted)
            print(f"harness: {exc}; regenerating it", file=sys.stderr)
            path.unlink()
    from harness.data.loaders import write_ogbench_npz

    splits = make()
    for split, arrays in splits.items():
        write_ogbench_npz(ogbench_path(path, split), **arrays)  # loadable by OGBench tools
    train = splits[""]
    dataset = from_trajectory_arrays(
        train["observations"],
        train["actions"],
        train["terminals"],
        goal_dims=goal_dims,
        extras={k: v for k, v in train.items() if k not in OGBENCH_KEYS},
        meta=meta,
    )
    dataset.save_npz(path)  # last: the harness file marks a complete generation
    return dataset
