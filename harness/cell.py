"""One cell of a grid, or a seed group of cells, end to end: config -> data -> prepare -> train (resumable)
-> evaluate -> rows."""

from __future__ import annotations

import math
import socket
import time
import traceback
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from harness.data.dataset import GoalDataset
from harness.data.samplers import device_tables
from harness.errors import HarnessError
from harness.evaluate import Evaluation, Evaluator
from harness.plugin import Algorithm, Prepared, Spec
from harness.registry import get_algorithm, get_suite
from harness.results import Cell, ResultsStore, Row
from harness.train import (
    Trainer,
    enable_compilation_cache,
    init_state,
    load_checkpoint,
    make_policy,
    save_checkpoint,
    seed_slice,
    stack_seeds,
)


@dataclass(frozen=True)
class Budget:
    """Training and evaluation budget of a cell (the suite profile's, unless overridden)."""

    train_steps: int
    eval_every: int
    eval_episodes: int
    chunk: int = 1000

    def __post_init__(self) -> None:
        problem = budget_problem(self.train_steps, self.eval_every, self.eval_episodes)
        if problem:
            raise HarnessError(problem)

    def eval_steps(self) -> list[int]:
        steps = list(range(self.eval_every, self.train_steps + 1, self.eval_every))
        return steps if steps and steps[-1] == self.train_steps else [*steps, self.train_steps]

    def chunk_for(self) -> int:
        return math.gcd(self.chunk, *self.eval_steps())


def budget_problem(train_steps: int | None, eval_every: int | None, eval_episodes: int | None) -> str | None:
    """What is wrong with a budget (`--steps`, `--eval-every`, `--eval-episodes`; None: the profile's), or None:
    a number that cannot mean anything (no training step to evaluate, no episode to score)."""
    if train_steps is not None and train_steps < 1:
        return f"--steps {train_steps}: training takes at least 1 step (a cell is scored at its evaluations)"
    if eval_every is not None and eval_every < 1:
        return f"--eval-every {eval_every}: evaluations are at least 1 training step apart"
    if eval_episodes is not None and eval_episodes < 1:
        return f"--eval-episodes {eval_episodes}: a score needs at least 1 episode per evaluation task"
    return None


def budget_for(
    cell: Cell, train_steps: int | None = None, eval_every: int | None = None, eval_episodes: int | None = None
) -> Budget:
    profile = get_suite(cell.suite).profiles[cell.profile]
    steps, every = profile.steps_for(cell.task)
    return Budget(
        train_steps=steps if train_steps is None else train_steps,
        eval_every=every if eval_every is None else eval_every,
        eval_episodes=profile.eval_episodes if eval_episodes is None else eval_episodes,
    )


def resolve_config(cell: Cell) -> Any:
    """Plugin defaults of the profile, then the suite's per-task settings, then the cell's overrides."""
    algo = get_algorithm(cell.algo)
    suite = get_suite(cell.suite)
    config = algo.config(cell.profile, suite.algo_overrides(cell.task, cell.algo))
    return algo.config(cell.profile, {**asdict(config), **dict(cell.overrides)}) if cell.overrides else config


def prepare(algo: Algorithm, dataset: GoalDataset, config: Any) -> Prepared:
    return algo.prepare(dataset, config) if algo.prepare is not None else Prepared()


def record_failure(store: ResultsStore, cell: Cell, exc: BaseException) -> None:
    """Mark `cell` failed with the first line of `exc`, keeping the whole exception in its log."""
    reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    with open(store.log_path(cell), "a") as log:
        log.write("".join(traceback.format_exception(exc)))
    store.mark_failed(cell, reason, {"error_type": type(exc).__name__, "step": getattr(exc, "step", None)})


def node_name() -> str:
    """Where this process runs: the hostname, plus "/<Ray node id>" when Ray is initialised (a cell's Ray task)."""
    import ray

    host = socket.gethostname()
    return f"{host}/{ray.get_runtime_context().get_node_id()}" if ray.is_initialized() else host


def common_step(checkpointed: Sequence[set[int]]) -> int:
    """The latest step every seed of a group has a checkpoint at (0: start afresh)."""
    return max(set.intersection(*map(set, checkpointed)) | {0})


def start_state(
    store: ResultsStore, cells: Sequence[Cell], algo: Algorithm, spec: Spec, config: Any, grouped: bool
) -> tuple[Any, jax.Array, int]:
    """The group's state, key and step to resume from: every seed's checkpoint at the latest step all
    have one (a seed that got further restarts from its own checkpoint at that step), else a fresh
    start; stacked over the seeds for a group, one seed's otherwise."""
    step = common_step([set(store.checkpoint_steps(c.cell_id)) for c in cells])
    if step == 0:
        return (*init_state(algo, spec, config, [c.seed for c in cells] if grouped else cells[0].seed), 0)
    saved = [load_checkpoint(store.step_checkpoint_path(c.cell_id, step)) for c in cells]
    if not grouped:
        return saved[0]
    return stack_seeds([s for s, _, _ in saved]), jnp.asarray(stack_seeds([k for _, k, _ in saved])), step


def drop_diverged(
    store: ResultsStore,
    live: list[Cell],
    diverged: Sequence[Exception | None],
    state: Any,
    key: jax.Array,
    grouped: bool,
) -> tuple[list[Cell], Any, jax.Array, list[int]]:
    """Mark each diverged seed failed; the seeds left, the group's state and key without the others
    and the indices kept."""
    for cell, exc in zip(live, diverged):
        if exc is not None:
            record_failure(store, cell, exc)
    keep = [i for i, exc in enumerate(diverged) if exc is None]
    if grouped and keep and len(keep) < len(live):
        state, key = seed_slice(state, keep), seed_slice(key, keep)
    return [live[i] for i in keep], state, key, keep


def seed_states(state: Any, key: jax.Array, grouped: bool) -> list[tuple[Any, np.ndarray]]:
    """Each seed's (state, key) on the host: one entry per seed of a group, or the one seed's."""
    state, key = jax.device_get(state), np.asarray(key)
    return [(seed_slice(state, i), key[i]) for i in range(len(key))] if grouped else [(state, key)]


def save_evaluation(store: ResultsStore, row: Row, state: Any, key: jax.Array) -> None:
    """One seed's row and checkpoints at an evaluation step. The row and the step's checkpoint are
    written once (a resumed seed keeps the ones it wrote first); the latest checkpoint follows."""
    store.write_row(row)
    step_path = store.step_checkpoint_path(row.cell.cell_id, row.step)
    if not step_path.exists():
        save_checkpoint(step_path, state, key, row.step)
    save_checkpoint(store.checkpoint_path(row.cell), state, key, row.step)


class Stopwatch:
    """Where a cell's time goes (reports/benchmarks.md), in seconds per phase: setup = program, evaluator and
    state construction; train includes compiling (or loading from the cache) the update program; eval; save =
    rows and checkpoints (a row carries the figures up to the evaluation before it)."""

    def __init__(self) -> None:
        self.started = self.clock = time.time()
        self.totals = dict.fromkeys(("setup", "train", "eval", "save"), 0.0)

    def lap(self, phase: str) -> None:
        """Add the time since the last lap (or the start) to `phase`."""
        now = time.time()
        self.totals[phase] += now - self.clock
        self.clock = now

    def elapsed(self) -> float:
        return time.time() - self.started


def log_resumed(store: ResultsStore, cells: Sequence[Cell], step: int, node: str) -> None:
    """A resumed cell's log says from where, and on which node (nothing for a fresh start, `step` 0)."""
    if not step:
        return
    for cell in cells:
        with open(store.log_path(cell), "a") as log:
            log.write(f"resumed from its step-{step} checkpoint on {node}\n")


def seed_row(
    cell: Cell,
    step: int,
    result: Evaluation,
    metrics: dict[str, float],
    budget: Budget,
    watch: Stopwatch,
    carried: tuple[dict[str, float], float],
    node: str,
) -> Row:
    """One seed's row at an evaluation; its times carry on from `carried` (a resumed seed's (phase times, wall
    time) at its checkpoint, `ResultsStore.row_times`), so a row holds the cell's whole cost."""
    times, wall = carried
    return Row(
        cell,
        step,
        result.score,
        final=step == budget.train_steps,
        per_task=result.per_task,
        metrics=metrics,
        wall_time_s=watch.elapsed() + wall,
        timing={k: v + times.get(k, 0.0) for k, v in watch.totals.items()},
        node=node,
    )


def run_group(
    cells: Sequence[Cell], store: ResultsStore, dataset: GoalDataset, prepared: Prepared, budget: Budget
) -> None:
    """Train and evaluate seeds of one (task, algorithm, config): a seed group of K > 1 in one vmapped
    program and one lockstep evaluator, a single seed with the plain ones. Each seed gets exactly the
    rows, checkpoints and done/failed markers of a cell run alone; a seed that diverges is marked
    failed and dropped, the others go on. Never raises: a failure marks the seeds still running."""
    live = list(cells)
    try:
        watch = Stopwatch()
        enable_compilation_cache()
        algo, config, grouped = get_algorithm(cells[0].algo), resolve_config(cells[0]), len(cells) > 1
        trainer = Trainer(
            algo, config, device_tables(dataset, dict(prepared.tables)), chunk=budget.chunk_for(), vmap_seeds=grouped
        )
        evaluator = Evaluator(get_suite(cells[0].suite), cells[0].task, budget.eval_episodes, [c.seed for c in cells])
        spec = Spec(dataset.obs_dim, dataset.action_dim, prepared.info)
        state, key, step = start_state(store, cells, algo, spec, config, grouped)
        node = node_name()
        log_resumed(store, cells, step, node)
        watch.lap("setup")
        carried = {c.cell_id: store.row_times(c, step) if step else ({}, 0.0) for c in cells}
        last: dict[str, dict[str, Any]] = {}
        for index, eval_step in enumerate(budget.eval_steps()):
            if eval_step <= step:  # a resumed group's evaluations before its checkpoint are done
                continue
            state, key, metrics, diverged = trainer.run_seeds(state, key, step, eval_step - step)
            watch.lap("train")
            live, state, key, kept = drop_diverged(store, live, diverged, state, key, grouped)
            if not live:
                return
            step, policy = eval_step, make_policy(algo, state, len(live) if grouped else None)
            results = evaluator.evaluate(policy, [c.seed for c in live], index)
            watch.lap("eval")
            for cell, i, result, one in zip(live, kept, results, seed_states(state, key, grouped)):
                row = seed_row(cell, step, result, metrics[i], budget, watch, carried[cell.cell_id], node)
                save_evaluation(store, row, *one)
                last[cell.cell_id] = {"step": step, "score": result.score}
            watch.lap("save")
        for cell in live:
            store.mark_done(cell, last.get(cell.cell_id, {}))
    except Exception as exc:  # the grid goes on; the reason and traceback are kept
        for cell in live:
            record_failure(store, cell, exc)
