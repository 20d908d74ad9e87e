"""Wall time of the TRE module on 1M random 2-D states (python benchmarks/tre_timing.py)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from algorithms.common.transition_regions import (
    build_region_index,
    choose_n_clusters,
    cluster_states,
    extract_skeletons,
    future_diversity_index,
    transition_region_mask,
)

N_STATES = 1_000_000
EPISODE_LENGTH = 1000
CANDIDATES = [10, 20, 30, 40, 50, 60, 80, 100]


def random_walks(n: int, episode_length: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounded 2-D random walks, so that FDI and skeletons see realistic consecutive labels."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(scale=0.05, size=(n // episode_length, episode_length, 2))
    starts = rng.uniform(-10, 10, size=(n // episode_length, 1, 2))
    xy = np.clip(starts + np.cumsum(steps, axis=1), -10, 10).reshape(-1, 2)
    ends = np.zeros(n, dtype=bool)
    ends[episode_length - 1 :: episode_length] = True
    return xy, ends


T = TypeVar("T")


def timed(name: str, fn: Callable[[], T]) -> T:
    start = time.perf_counter()
    out = fn()
    print(f"{name:<58s} {time.perf_counter() - start:8.2f} s", flush=True)
    return out


def main() -> None:
    uniform = np.random.default_rng(0).uniform(-10, 10, size=(N_STATES, 2))
    timed("cluster_states uniform 1M, N=60 (minibatch)", lambda: cluster_states(uniform, 60, seed=0))
    timed(
        "cluster_states uniform 1M, N=60 (full KMeans)",
        lambda: cluster_states(uniform, 60, 0, minibatch=False),
    )

    xy, ends = random_walks(N_STATES, EPISODE_LENGTH, seed=0)
    clustering = timed("cluster_states random walks 1M, N=60 (minibatch)", lambda: cluster_states(xy, 60, seed=0))
    fdi = timed("future_diversity_index", lambda: future_diversity_index(clustering.labels, ends, 60))
    mask = transition_region_mask(fdi, 60)
    skeleton = timed("extract_skeletons", lambda: extract_skeletons(clustering.labels, mask, ends))
    timed("build_region_index", lambda: build_region_index(clustering.labels, skeleton, 60))
    print(f"  {int(mask.sum())} regions, {len(skeleton.entry_index)} entry steps")

    n, wcss = timed(
        f"choose_n_clusters uniform 1M, candidates {CANDIDATES}",
        lambda: choose_n_clusters(uniform, CANDIDATES, 0),
    )
    print(f"  chosen N = {n}; WCSS = {np.array2string(wcss, precision=0, separator=', ')}")


if __name__ == "__main__":
    main()
