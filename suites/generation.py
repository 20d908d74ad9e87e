"""What the suites that generate their own data share: per-episode seeds, parallel episode workers with a
progress bar, and the cache under $HARNESS_HOME with OGBench-format npz files beside it.

A generating suite writes a worker `worker(job) -> dict of arrays` over a list of episodes (one row per
stored state, `terminals` True on each episode's last one); `run_episode_jobs` runs the jobs in worker
processes (or in this one) and concatenates their arrays in job order, so the result does not depend on
the number of workers as long as every episode draws its randomness from `episode_seed` alone.
`cached_dataset` returns the cached harness npz, or makes the data, writes the OGBench-format file of
every split (`<stem>-ogbench.npz`, `<stem>-ogbench-val.npz`, ...) and then the harness npz; a damaged
cached file is named in one line and generated again. While it makes the data, each finished job's arrays
wait in a spool folder beside the cache file (`<stem>-partial/`), so a generation that is interrupted (a
killed process, a session's end) starts again from the jobs it had finished, with the same result.

The result is the same bits only under the same numerical code paths (`numerics`: OpenBLAS's kernel and
numpy's SIMD dispatch, which differ between machines): under others an episode's floats differ in their last
bits and its contacts then diverge. The cache file records the ones it was made under (`meta["made_with"]`).
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import sys
import zipfile
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from harness.data.dataset import GoalDataset, from_trajectory_arrays
from harness.environment import numerics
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
    spool: Path | None = None,
) -> Arrays:
    """Run `worker` on every job (in `workers` spawned processes, or here if 1), with a progress bar in
    stored states; the jobs' arrays concatenated in job order. With `spool`, each finished job's arrays are
    kept there (written atomically) and a job found there already is not run again; the folder is removed
    once every job has finished."""
    made = numerics()
    keys = [(job, made) for job in jobs]  # a part spooled under other numerical code paths is made again
    done = spooled_parts(spool, keys) if spool else {}
    todo = [i for i in range(len(jobs)) if i not in done]
    initial = sum(len(p["terminals"]) for p in done.values())
    bar = tqdm(total=total_steps, initial=initial, desc=desc, unit="step", disable=not progress)
    with ExitStack() as stack:
        if workers == 1:
            results = map(worker, [jobs[i] for i in todo])
        else:
            context = multiprocessing.get_context("spawn")
            pool = stack.enter_context(ProcessPoolExecutor(workers, mp_context=context, initializer=initializer))
            results = pool.map(worker, [jobs[i] for i in todo])
        for i, part in zip(todo, results):
            if spool:
                spool_part(spool, i, keys[i], part)
            done[i] = part
            bar.update(len(part["terminals"]))
    bar.close()
    if spool:
        shutil.rmtree(spool, ignore_errors=True)
    parts = [done[i] for i in range(len(jobs))]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


JOB_KEY = "__job__"  # a spooled part's job and numerics, as repr: a part made for another job list is not reused


def spool_part(spool: Path, index: int, job: Any, part: Arrays) -> None:
    """Job `index`'s arrays into `spool`, written to a temporary name first and then renamed."""
    spool.mkdir(parents=True, exist_ok=True)
    final = spool / f"job-{index:05d}.npz"
    tmp = final.with_suffix(".tmp.npz")
    np.savez(tmp, **part, **{JOB_KEY: np.array(repr(job))})
    os.replace(tmp, final)


def spooled_parts(spool: Path, jobs: Sequence[Any]) -> dict[int, Arrays]:
    """The parts in `spool` made for these very jobs (same index and job); others, and damaged files, ignored."""
    parts = {}
    for i, job in enumerate(jobs):
        path = spool / f"job-{i:05d}.npz"
        try:
            with np.load(path) as f:
                if str(f[JOB_KEY]) == repr(job):
                    parts[i] = {k: f[k] for k in f.files if k != JOB_KEY}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            continue  # absent, damaged (e.g. a zip cut short) or without its job key: the job runs again
    return parts


def ogbench_path(path: Path, split: str = "") -> Path:
    """The OGBench-format file beside the harness cache file `path` (`split` "-val": its validation file;
    OGBench finds it by replacing `.npz` with `-val.npz`)."""
    return path.with_name(f"{path.stem}-ogbench{split}.npz")


def cached_dataset(
    path: Path,
    meta: dict[str, Any],
    goal_dims: tuple[int, ...] | None,
    make: Callable[[Path], dict[str, Arrays]],
) -> GoalDataset:
    """The cached dataset at `path`, else `make(spool)`'s: {split: OGBench-format arrays}, "" the training split
    (the dataset returned; its arrays other than OGBENCH_KEYS become extras), others written beside it only.
    `spool` (`<stem>-partial/` beside `path`) is the folder `make` gives `run_episode_jobs`."""
    if path.exists():
        try:
            return GoalDataset.load_npz(path, meta=meta)
        except DatasetError as exc:  # a file we generated: make it again (a user's file is never deleted)
            print(f"harness: {exc}; regenerating it", file=sys.stderr)
            path.unlink()
    from harness.data.loaders import write_ogbench_npz

    splits = make(path.with_name(f"{path.stem}-partial"))
    meta = {**meta, "made_with": numerics()}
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
