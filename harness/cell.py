"""One cell of a grid, end to end: config -> data -> prepare -> train (resumable) -> evaluate -> rows."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from harness.data.dataset import GoalDataset
from harness.data.samplers import device_tables
from harness.evaluate import Evaluator
from harness.plugin import Algorithm, Prepared, Spec
from harness.registry import get_algorithm, get_suite
from harness.results import Cell, ResultsStore, Row
from harness.train import Trainer, enable_compilation_cache, init_state, load_checkpoint, make_policy, save_checkpoint


@dataclass(frozen=True)
class Budget:
    """Training and evaluation budget of a cell (the suite profile's, unless overridden)."""

    train_steps: int
    eval_every: int
    eval_episodes: int
    chunk: int = 1000

    def eval_steps(self) -> list[int]:
        steps = list(range(self.eval_every, self.train_steps + 1, self.eval_every))
        return steps if steps and steps[-1] == self.train_steps else [*steps, self.train_steps]

    def chunk_for(self) -> int:
        return math.gcd(self.chunk, *self.eval_steps())


def budget_for(cell: Cell, train_steps: int | None = None, eval_every: int | None = None,
               eval_episodes: int | None = None) -> Budget:
    profile = get_suite(cell.suite).profiles[cell.profile]
    return Budget(
        train_steps=train_steps or profile.train_steps,
        eval_every=eval_every or profile.eval_every,
        eval_episodes=eval_episodes or profile.eval_episodes,
    )


def resolve_config(cell: Cell) -> Any:
    """Plugin defaults of the profile, then the suite's per-task settings, then the cell's overrides."""
    algo = get_algorithm(cell.algo)
    suite = get_suite(cell.suite)
    config = algo.config(cell.profile, suite.algo_overrides(cell.task, cell.algo))
    return algo.config(cell.profile, {**asdict(config), **dict(cell.overrides)}) if cell.overrides else config


def prepare(algo: Algorithm, dataset: GoalDataset, config: Any) -> Prepared:
    return algo.prepare(dataset, config) if algo.prepare is not None else Prepared()


Progress = Callable[[dict[str, Any]], None]


def run_cell(cell: Cell, store: ResultsStore, dataset: GoalDataset, prepared: Prepared, budget: Budget,
             progress: Progress | None = None) -> dict[str, Any]:
    """Train and evaluate one cell, resuming from its checkpoint; rows already written are kept."""
    started = time.time()
    enable_compilation_cache()
    algo = get_algorithm(cell.algo)
    suite = get_suite(cell.suite)
    config = resolve_config(cell)
    spec = Spec(dataset.obs_dim, dataset.action_dim, prepared.info)
    trainer = Trainer(algo, config, device_tables(dataset, dict(prepared.tables)), chunk=budget.chunk_for())
    evaluator = Evaluator(suite, cell.task, budget.eval_episodes, cell.seed)
    ckpt = load_checkpoint(store.checkpoint_path(cell))
    state, key, step = ckpt if ckpt is not None else (*init_state(algo, spec, config, cell.seed), 0)
    written = store.written_steps(cell)
    last: dict[str, Any] = {}
    for eval_step in budget.eval_steps():
        if eval_step <= step:
            continue
        state, key, metrics = trainer.run(state, key, step, eval_step - step)
        step = eval_step
        evaluator.count = budget.eval_steps().index(eval_step)  # same env seeds whether resumed or not
        result = evaluator(make_policy(algo, state))
        row = Row(cell, step, result.score, final=step == budget.train_steps, per_task=result.per_task,
                  metrics=metrics, wall_time_s=time.time() - started)
        if step not in written:
            store.write_row(row)
        save_checkpoint(store.checkpoint_path(cell), state, key, step)
        save_checkpoint(store.step_checkpoint_path(cell.cell_id, step), state, key, step)
        last = {"step": step, "score": result.score}
        if progress is not None:
            progress({"cell_id": cell.cell_id, **last, "total": budget.train_steps})
    return last
