"""The training engine: K updates fused into one jitted `lax.scan`, batches sampled on device,
optional `vmap` over seeds, NaN/Inf detection at the step it happens, checkpoints.

Plugins only state the math (`sample`, `update`); this module decides how it runs. A plugin with
`jax=False` runs one host-side update per batch, with numpy batches.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from harness.data.samplers import Tables, numpy_batch
from harness.errors import HarnessError
from harness.paths import atomic_path, damaged, reading_problem
from harness.plugin import Algorithm, Spec, check_sample, check_state

_COMPILED: dict[tuple, Callable[..., Any]] = {}


def enable_compilation_cache() -> None:
    """Keep compiled XLA programs under $HARNESS_HOME/jax-cache, so repeated cells skip compilation."""
    from harness.paths import harness_home

    jax.config.update("jax_compilation_cache_dir", str(harness_home() / "jax-cache"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


class Diverged(HarnessError):
    """A training metric or parameter became NaN/Inf."""

    def __init__(self, step: int, metric: str, value: float) -> None:
        super().__init__(f"training diverged: {metric} = {value} at step {step}")
        self.step, self.metric, self.value = step, metric, value


@dataclass
class Trainer:
    """Runs `algo.update` many times per call. `vmap_seeds` trains a seed group (state, key and
    metrics with a leading seed axis) in one program."""

    algo: Algorithm
    config: Any
    tables: Tables
    chunk: int = 1000
    vmap_seeds: bool = False

    def __post_init__(self) -> None:
        check_sample(self.algo, self.tables, self.config)
        if self.algo.jax:
            key = (self.algo.name, self.config, self.chunk, self.vmap_seeds)
            if key not in _COMPILED:  # cells of the same config in one process share the program
                fn = self._chunk_fn
                if self.vmap_seeds:
                    fn = jax.vmap(fn, in_axes=(0, 0, None))
                _COMPILED[key] = jax.jit(fn, donate_argnums=(0,))
            self._compiled = _COMPILED[key]

    def _chunk_fn(self, state: Any, key: jax.Array, tables: Tables) -> tuple[Any, jax.Array, dict]:
        def one_update(carry: tuple[Any, jax.Array], _: None) -> tuple[tuple[Any, jax.Array], dict]:
            state, key = carry
            key, k_batch = jax.random.split(key)
            state, metrics = self.algo.update(state, self.algo.sample(k_batch, tables, self.config))
            return (state, key), metrics

        (state, key), metrics = jax.lax.scan(one_update, (state, key), None, length=self.chunk)
        return state, key, metrics

    def run(self, state: Any, key: jax.Array, step: int, num_steps: int) -> tuple[Any, jax.Array, dict[str, float]]:
        """Advance `num_steps` updates (a multiple of `chunk` for JAX plugins) from global `step`.

        Returns the new state and key and the mean of each metric over the last chunk (and over the
        seeds of a group). Raises `Diverged` naming the first step and metric that became non-finite.
        """
        state, key, summaries, diverged = self.run_seeds(state, key, step, num_steps)
        failed = [d for d in diverged if d is not None]
        if failed:
            raise min(failed, key=lambda d: d.step)
        return state, key, {k: float(np.mean([s[k] for s in summaries])) for k in summaries[0]}

    def run_seeds(
        self, state: Any, key: jax.Array, step: int, num_steps: int
    ) -> tuple[Any, jax.Array, list[dict[str, float]], list[Diverged | None]]:
        """`run`, seed by seed: the new state and key, then for each seed (the one seed of an
        ungrouped trainer) the mean of each metric over the last chunk and its divergence (first
        non-finite step and metric) or None. A diverged seed trains on beside the others (vmap keeps
        seeds independent); the call stops early once every seed has diverged."""
        if not self.algo.jax:
            return self._run_host(state, key, step, num_steps)
        if num_steps % self.chunk:
            raise ValueError(f"num_steps {num_steps} is not a multiple of the chunk size {self.chunk}")
        seeds = len(key) if self.vmap_seeds else 1
        diverged: list[Diverged | None] = [None] * seeds
        per_seed: list[dict[str, np.ndarray]] = []
        for offset in range(0, num_steps, self.chunk):
            state, key, metrics = self._compiled(state, key, self.tables)
            metrics = jax.device_get(metrics)
            per_seed = [seed_slice(metrics, i) for i in range(seeds)] if self.vmap_seeds else [metrics]
            diverged = [d or first_divergence(m, step + offset) for d, m in zip(diverged, per_seed)]
            if all(diverged):
                break
        diverged = [
            d or (None if ok else Diverged(step + num_steps, "parameters", float("nan")))
            for d, ok in zip(diverged, params_finite(state, seeds))
        ]
        return state, key, [chunk_means(m) for m in per_seed], diverged

    def _run_host(
        self, state: Any, key: jax.Array, step: int, num_steps: int
    ) -> tuple[Any, jax.Array, list[dict[str, float]], list[Diverged | None]]:
        sample = jax.jit(self.algo.sample, static_argnums=(2,))
        metrics: dict[str, float] = {}
        for i in range(num_steps):
            key, k_batch = jax.random.split(key)
            state, metrics = self.algo.update(state, numpy_batch(sample(k_batch, self.tables, self.config)))
            metrics = {k: float(v) for k, v in metrics.items()}
            diverged = first_divergence({k: np.asarray([v]) for k, v in metrics.items()}, step + i)
            if diverged is not None:
                return state, key, [metrics], [diverged]
        return state, key, [metrics], [None]


def chunk_means(metrics: dict[str, np.ndarray]) -> dict[str, float]:
    """One seed's metrics over a chunk -> the mean of each."""
    return {k: float(np.mean(v)) for k, v in metrics.items()}


def first_divergence(metrics: dict[str, np.ndarray], first_step: int) -> Diverged | None:
    """The earliest update (1-based global step) whose metric is NaN/Inf in one seed's metrics
    (leading axis: the updates after global step `first_step`), or None if all are finite."""
    worst: tuple[int, str, float] | None = None
    for name, values in metrics.items():
        values = np.asarray(values)
        bad = ~np.isfinite(values).reshape(len(values), -1).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            if worst is None or k < worst[0]:
                worst = (k, name, float(values[k].ravel()[0]))
    return None if worst is None else Diverged(first_step + worst[0] + 1, worst[1], worst[2])


def params_finite(state: Any, seeds: int) -> list[bool]:
    """For each of `seeds` seeds (the leading axis of a group's state; 1: an ungrouped state), are
    all its parameters finite?"""
    leaves = jax.tree.leaves(getattr(state, "params", {}))
    if not leaves:
        return [True] * seeds
    ok = jnp.stack([jnp.isfinite(x).reshape(seeds, -1).all(axis=1) for x in leaves]).all(axis=0)
    return [bool(v) for v in np.asarray(ok)]


def seed_slice(tree: Any, index: int | Sequence[int]) -> Any:
    """Seed `index` (or the seeds listed, in that order) of a group's stacked pytree."""
    index = index if isinstance(index, int) else np.asarray(index)
    return jax.tree.map(lambda x: x[index], tree)


def stack_seeds(trees: list[Any]) -> Any:
    """Single-seed pytrees -> one group pytree with a leading seed axis."""
    return jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *trees)


def init_state(algo: Algorithm, spec: Spec, config: Any, seed: int | list[int]) -> tuple[Any, jax.Array]:
    """Initial state and training key for one seed, or a stacked (vmapped) state for a list of seeds."""
    if isinstance(seed, list):
        keys = jnp.stack([jax.random.PRNGKey(s) for s in seed])
        init_keys, train_keys = jax.vmap(jax.random.split, out_axes=1)(keys)
        return check_state(algo, jax.vmap(lambda k: algo.init(k, spec, config))(init_keys)), train_keys
    init_key, train_key = jax.random.split(jax.random.PRNGKey(seed))
    return check_state(algo, algo.init(init_key, spec, config)), train_key


def save_checkpoint(path: Path, state: Any, key: jax.Array, step: int) -> None:
    payload = pickle.dumps({"state": jax.device_get(state), "key": np.asarray(key), "step": step})
    with atomic_path(Path(path)) as tmp:
        tmp.write_bytes(payload)


def checkpoint_fix(path: Path) -> str:
    """What to do about a damaged checkpoint (checkpoints/<cell_id>/step-S.pkl or checkpoints/<cell_id>.pkl)."""
    cell_id = path.parent.name if path.parent.name != "checkpoints" else path.stem
    return (
        f"remove it (and done/{cell_id}.json if the cell finished) and re-run the same command: "
        "the cell resumes from its checkpoint before it, its rows kept"
    )


def load_checkpoint(path: Path) -> tuple[Any, jax.Array, int] | None:
    """(state, key, step) of the checkpoint at `path` (`save_checkpoint`), None where there is none; a damaged
    one (cut short, not a pickle, not a checkpoint) is one line naming it."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        payload = pickle.loads(path.read_bytes())
        return payload["state"], jnp.asarray(payload["key"]), int(payload["step"])
    except Exception as exc:  # unpickling runs arbitrary constructors: any error means the file is not one
        raise damaged(path, "checkpoint", reading_problem(exc), checkpoint_fix(path)) from exc


_JITTED_ACT: dict[tuple[str, bool], tuple[Callable[..., Any], Callable[..., Any]]] = {}


class Policy:
    """A batched policy at evaluation temperature 0 for one episode per row: `reset(obs, goals)` at
    the start of the episodes, then `policy(obs, goals, key) -> actions` every step. `targets` holds
    the last step's intermediate targets (the plugin's `act_step` hook; empty without it).

    A seed group's policy (`seeds` = K, the state stacked over K seeds) acts for K equal blocks of
    rows, block i with seed i's parameters and with `key[i]` (`key` holds one key per seed)."""

    def __init__(self, algo: Algorithm, state: Any, seeds: int | None = None) -> None:
        self.algo, self.state, self.seeds = algo, state, seeds
        self.memory: Any = None
        self.targets: dict[str, np.ndarray] = {}
        if algo.act_step is None:
            step = lambda s, m, o, g, k: (algo.act(s, o, g, k, 0.0), m, {})  # noqa: E731
            init = lambda s, o, g: None  # noqa: E731
        else:
            step = lambda s, m, o, g, k: algo.act_step(s, m, o, g, k, 0.0)  # noqa: E731
            init = algo.act_init
        if algo.jax:
            cache = (algo.name, seeds is not None)
            if cache not in _JITTED_ACT:
                grouped = (jax.vmap(init), jax.vmap(step)) if seeds is not None else (init, step)
                _JITTED_ACT[cache] = (jax.jit(grouped[0]), jax.jit(grouped[1]))
            init, step = _JITTED_ACT[cache]
        self._init, self._step = init, step

    def _blocks(self, rows: np.ndarray) -> np.ndarray:
        return rows if self.seeds is None else rows.reshape(self.seeds, -1, *rows.shape[1:])

    def _rows(self, blocks: Any) -> np.ndarray:
        blocks = np.asarray(blocks)
        return blocks if self.seeds is None else blocks.reshape(-1, *blocks.shape[2:])

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None:
        self.memory = self._init(self.state, self._blocks(obs), self._blocks(goals))

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key: jax.Array) -> np.ndarray:
        actions, self.memory, targets = self._step(self.state, self.memory, self._blocks(obs), self._blocks(goals), key)
        self.targets = {k: self._rows(v) for k, v in targets.items()}
        return self._rows(actions)


def make_policy(algo: Algorithm, state: Any, seeds: int | None = None) -> Policy:
    """The evaluation policy of a trained state, or of a seed group's stacked state of `seeds` seeds
    (compiled once per algorithm)."""
    return Policy(algo, state, seeds)
