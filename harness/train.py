"""The training engine: K updates fused into one jitted `lax.scan`, batches sampled on device,
optional `vmap` over seeds, NaN/Inf detection at the step it happens, checkpoints.

Plugins only state the math (`sample`, `update`); this module decides how it runs. A plugin with
`jax=False` runs one host-side update per batch, with numpy batches.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from harness.data.samplers import Tables, numpy_batch
from harness.errors import HarnessError
from harness.paths import atomic_path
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
    """Runs `algo.update` many times per call. `seeds` > 1 trains that many seeds in one program."""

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

        Returns the new state and key and the mean of each metric over the last chunk. Raises
        `Diverged` naming the first step and metric that became non-finite.
        """
        if not self.algo.jax:
            return self._run_host(state, key, step, num_steps)
        if num_steps % self.chunk:
            raise ValueError(f"num_steps {num_steps} is not a multiple of the chunk size {self.chunk}")
        summary: dict[str, float] = {}
        for offset in range(0, num_steps, self.chunk):
            state, key, metrics = self._compiled(state, key, self.tables)
            metrics = jax.device_get(metrics)
            check_finite(metrics, step + offset, axis=1 if self.vmap_seeds else 0)
            summary = {k: float(np.mean(v)) for k, v in metrics.items()}
        check_params_finite(state, step + num_steps)
        return state, key, summary

    def _run_host(self, state: Any, key: jax.Array, step: int, num_steps: int) -> tuple[Any, jax.Array, dict]:
        sample = jax.jit(self.algo.sample, static_argnums=(2,))
        metrics: dict[str, float] = {}
        for i in range(num_steps):
            key, k_batch = jax.random.split(key)
            state, metrics = self.algo.update(state, numpy_batch(sample(k_batch, self.tables, self.config)))
            metrics = {k: float(v) for k, v in metrics.items()}
            check_finite({k: np.asarray([v]) for k, v in metrics.items()}, step + i, axis=0)
        return state, key, metrics


def check_finite(metrics: dict[str, np.ndarray], first_step: int, axis: int) -> None:
    """Raise Diverged at the earliest update (1-based global step) whose metric is NaN/Inf."""
    worst: tuple[int, str, float] | None = None
    for name, values in metrics.items():
        values = np.asarray(values)
        bad = ~np.isfinite(values)
        if bad.any():
            per_step = bad.any(axis=tuple(i for i in range(values.ndim) if i != axis)) if values.ndim > 1 else bad
            k = int(np.argmax(per_step))
            if worst is None or k < worst[0]:
                worst = (k, name, float(np.take(values, k, axis=axis).ravel()[0]))
    if worst is not None:
        raise Diverged(first_step + worst[0] + 1, worst[1], worst[2])


def check_params_finite(state: Any, step: int) -> None:
    leaves = jax.tree.leaves(getattr(state, "params", {}))
    if leaves and not all(bool(jnp.isfinite(x).all()) for x in leaves):
        raise Diverged(step, "parameters", float("nan"))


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


def load_checkpoint(path: Path) -> tuple[Any, jax.Array, int] | None:
    path = Path(path)
    if not path.exists():
        return None
    payload = pickle.loads(path.read_bytes())
    return payload["state"], jnp.asarray(payload["key"]), int(payload["step"])


_JITTED_ACT: dict[str, tuple[Callable[..., Any], Callable[..., Any]]] = {}


class Policy:
    """A batched policy at evaluation temperature 0 for one episode per row: `reset(obs, goals)` at
    the start of the episodes, then `policy(obs, goals, key) -> actions` every step. `targets` holds
    the last step's intermediate targets (the plugin's `act_step` hook; empty without it)."""

    def __init__(self, algo: Algorithm, state: Any) -> None:
        self.algo, self.state = algo, state
        self.memory: Any = None
        self.targets: dict[str, np.ndarray] = {}
        if algo.act_step is None:
            step = lambda s, m, o, g, k: (algo.act(s, o, g, k, 0.0), m, {})  # noqa: E731
            init = lambda s, o, g: None  # noqa: E731
        else:
            step = lambda s, m, o, g, k: algo.act_step(s, m, o, g, k, 0.0)  # noqa: E731
            init = algo.act_init
        if algo.jax:
            if algo.name not in _JITTED_ACT:
                _JITTED_ACT[algo.name] = (jax.jit(init), jax.jit(step))
            init, step = _JITTED_ACT[algo.name]
        self._init, self._step = init, step

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None:
        self.memory = self._init(self.state, obs, goals)

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key: jax.Array) -> np.ndarray:
        actions, self.memory, targets = self._step(self.state, self.memory, obs, goals, key)
        self.targets = {k: np.asarray(v) for k, v in targets.items()}
        return np.asarray(actions)


def make_policy(algo: Algorithm, state: Any) -> Policy:
    """The evaluation policy of a trained state (compiled once per algorithm)."""
    return Policy(algo, state)
