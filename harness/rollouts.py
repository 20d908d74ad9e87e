"""`harness rollouts`: replay evaluation episodes of a saved checkpoint and draw what the agent did.

For each episode: the maze, the agent's path (coloured by time), start and goal, and every
intermediate target the policy reports through the plugin's `act_step` hook (RD-HRL: g^TI,
paper Fig. 5/6), drawn where the agent was heading at each step. The episodes are the cell's own
evaluation episodes at that step (same env seeds), so a figure shows exactly what a row measured.

`--summary` draws nothing: per cell, one Markdown line of its episodes' figures aggregated
(`summarize`): how many succeeded, the failed episodes' steps, the share of those steps whose target
(each the policy reports) lies in a wall, and how many failures stalled.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import numpy as np

from harness.cell import Budget
from harness.data.dataset import GoalDataset
from harness.data.maze import Maze, maze_of, plane_dims
from harness.data.views import draw_maze_walls, in_wall
from harness.errors import HarnessError
from harness.evaluate import episode_plan, episode_seed, rollout_steps, wave_size
from harness.registry import get_algorithm, get_suite
from harness.results import Cell, ResultsStore, cell_of, recorded_cells
from harness.suite import EvalTask, ReportsSubTasks, eval_env_cap
from harness.train import load_checkpoint, make_policy

STALL_WINDOW = 200  # steps over which a position std of ~0 means the agent is stuck
STALL_CELLS = 0.5  # a stall: position std over the last STALL_WINDOW steps below this many maze cells
AT_GOAL_CELLS = 0.1  # a target "is g" within this many maze cells of the episode's goal (x-y)


@dataclass
class Episode:
    task: str
    xy: np.ndarray  # (T, 2) positions, one per step before acting (record_episodes' dims: (T, len(dims)))
    goal_xy: np.ndarray  # (2,)
    targets: dict[str, np.ndarray]  # name -> (T, 2)
    success_step: int | None
    sub_tasks: dict[str, bool] = field(default_factory=dict)  # a ReportsSubTasks suite's conditions at the end
    sub_tasks_start: dict[str, bool] = field(default_factory=dict)  # ... and at the start

    def summary(self, maze: Maze | None) -> str:
        tail = self.xy[-STALL_WINDOW:]
        parts = [
            f"{self.task}: "
            + (
                f"success at step {self.success_step}"
                if self.success_step is not None
                else f"failed after {len(self.xy)} steps"
            ),
            f"final distance {np.linalg.norm(self.xy[-1] - self.goal_xy):.2f}",
            f"position std over the last {len(tail)} steps {tail.std(0).max():.2f}",
        ]
        for name, t in self.targets.items():
            distinct = len(np.unique(np.round(t, 2), axis=0))
            text = f"{name}: {distinct} distinct"
            if maze is not None:
                text += f", {in_wall(t, maze).mean():.0%} in walls"
            parts.append(text)
        if self.sub_tasks:
            parts.append(sub_tasks_summary(self.sub_tasks_start, self.sub_tasks))
        return "; ".join(parts)


def sub_tasks_summary(start: dict[str, bool], end: dict[str, bool]) -> str:
    """Which of the goal's conditions held at the start and at the end, which the agent made hold and
    which it undid: a condition the task starts with met is not the agent's doing."""

    def named(which: set[str]) -> str:
        return ", ".join(name for name in end if name in which) or "none"

    before, after = {n for n, ok in start.items() if ok}, {n for n, ok in end.items() if ok}
    return (
        f"sub-tasks met at the start {len(before)}/{len(end)} ({named(before)}), at the end {len(after)}/{len(end)} "
        f"({named(after)}); made by the agent: {named(after - before)}; undone: {named(before - after)}"
    )


def load_cell(run_dir: Path, cell_id: str) -> tuple[Cell, Budget]:
    """The cell and the budget the grid recorded for it in the run's manifest."""
    cells = recorded_cells(run_dir)
    if cell_id not in cells:
        raise HarnessError(f"no cell {cell_id!r} in {run_dir}; cells: {', '.join(sorted(cells))}")
    return cell_of(cells[cell_id]), Budget(**cells[cell_id]["budget"])


def load_state(store: ResultsStore, cell: Cell, step: int | None) -> tuple[Any, int]:
    steps = store.checkpoint_steps(cell.cell_id)
    if step is None:
        found = load_checkpoint(store.checkpoint_path(cell))
    else:
        if step not in steps:
            raise HarnessError(
                f"no checkpoint of {cell.cell_id} at step {step}; saved steps: {', '.join(map(str, steps)) or 'none'}"
            )
        found = load_checkpoint(store.step_checkpoint_path(cell.cell_id, step))
    if found is None:
        raise HarnessError(f"{cell.cell_id} has no checkpoint in {store.root}; it has not trained yet")
    state, _, saved_step = found
    return state, saved_step


def success_steps(progress: np.ndarray, steps: np.ndarray) -> list[int | None]:
    """The step each episode succeeded at, None where it did not. The verdict is the env's own success
    signal, the final progress `rollout_steps` returns and the evaluator scores (1.0: goal reached),
    not when the episode ended: every episode may succeed, and one may end early without success."""
    return [int(n) if p >= 1.0 else None for p, n in zip(progress, steps)]


def goal_conditions(suite: Any, env: Any) -> dict[str, bool]:
    """A ReportsSubTasks suite's goal conditions in `env` now; none for other suites."""
    return suite.sub_tasks(env) if isinstance(suite, ReportsSubTasks) else {}


def record_episodes(
    cell: Cell,
    budget: Budget,
    state: Any,
    step: int,
    episodes: int,
    dataset: GoalDataset,
    dims: Any = None,
) -> list[Episode]:
    """Replay `episodes` evaluation episodes of `cell` at `step` (round-robin over the evaluation
    tasks, with the env seeds its evaluation at that step used, each in the row of the lockstep batch
    the evaluation ran it in: the evaluation's own episodes). A suite that caps its envs
    (`CapsEvalEnvs`) is replayed in waves of that many, as its evaluator runs them. `dims`: the observation
    dims an Episode keeps of its states, goal and targets (default: the plane's, `plane_dims`)."""
    suite = get_suite(cell.suite)
    tasks = suite.eval_tasks(cell.task)
    plan = [(k % len(tasks), k // len(tasks)) for k in range(episodes)]
    # each episode's row of the evaluation's batch, wider where more episodes are asked than it ran
    layout = episode_plan(len(tasks), max(budget.eval_episodes, -(-episodes // len(tasks))))
    evaluation = budget.eval_steps().index(step) if step in budget.eval_steps() else 0
    key = jax.random.PRNGKey(episode_seed(cell.seed, 0, 0, evaluation))  # the evaluation's (Evaluator.episodes)
    wave = wave_size(len(plan), 1, eval_env_cap(suite))
    envs = [suite.make_env(cell.task) for _ in range(wave)]
    policy, dims = make_policy(get_algorithm(cell.algo), state), plane_dims(dataset) if dims is None else dims
    out: list[Episode] = []
    for start in range(0, len(plan), wave):
        part = plan[start : start + wave]
        run = [(tasks[i], episode_seed(cell.seed, i, e, evaluation), layout.index((i, e))) for i, e in part]
        out += record_wave(suite, policy, envs[: len(part)], run, len(layout), key, dims)
    return out


def record_wave(
    suite: Any,
    policy: Any,
    envs: list[Any],
    run: list[tuple[EvalTask, int, int]],
    width: int,
    key: jax.Array,
    dims: Any,
) -> list[Episode]:
    """One lockstep wave: env k runs task, env seed and batch row `run[k]` of a `width`-row batch."""
    tasks, seeds, rows = ([r[j] for r in run] for j in range(3))
    frames: list[tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]] = []
    goals = np.stack([env.reset(t, s)[1] for env, t, s in zip(envs, tasks, seeds)])
    starts = [goal_conditions(suite, env) for env in envs]  # rollout_steps resets with the same seeds: the same start
    progress, steps = rollout_steps(
        policy,
        envs,
        tasks,
        seeds,
        key,
        recorder=lambda obs, targets, done: frames.append((obs, targets, done)),
        rows=rows,
        width=width,
    )
    ends = [goal_conditions(suite, env) for env in envs]
    out = []
    for k, (task, row, success) in enumerate(zip(tasks, rows, success_steps(progress, steps))):
        alive = [f for f in frames if not f[2][row]]
        xy = np.stack([f[0][row, dims] for f in alive])
        targets = {name: np.stack([f[1][name][row, dims] for f in alive]) for name in (alive[0][1] if alive else {})}
        out.append(Episode(task.name, xy, goals[k, dims], targets, success, ends[k], starts[k]))
    return out


def plot_episodes(episodes: list[Episode], maze: Maze | None, title: str, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    cols = min(len(episodes), 3)
    rows = -(-len(episodes) // cols)
    fig = Figure(figsize=(5 * cols, 4.6 * rows))
    markers = ["x", "+", "1", "2"]
    for k, ep in enumerate(episodes):
        ax = fig.add_subplot(rows, cols, k + 1)
        if maze is not None:
            draw_maze_walls(ax, maze)
        t = np.arange(len(ep.xy))
        ax.scatter(ep.xy[:, 0], ep.xy[:, 1], c=t, cmap="viridis", s=3, zorder=3)
        for (name, target), marker in zip(ep.targets.items(), markers):
            changed = np.concatenate([[True], np.any(np.abs(np.diff(target, axis=0)) > 1e-4, axis=1)])
            ax.scatter(
                target[changed, 0],
                target[changed, 1],
                c=t[changed],
                cmap="plasma",
                marker=marker,
                s=40,
                zorder=4,
                label=f"{name} (colour = step)",
            )
            for j in np.linspace(0, len(t) - 1, 12).astype(int):
                ax.plot([ep.xy[j, 0], target[j, 0]], [ep.xy[j, 1], target[j, 1]], color="0.3", lw=0.5, zorder=2)
        ax.scatter(*ep.xy[0], marker="o", s=90, c="green", edgecolors="black", zorder=5, label="start")
        ax.scatter(*ep.goal_xy, marker="*", s=220, c="gold", edgecolors="black", zorder=5, label="goal")
        verdict = f"success at {ep.success_step}" if ep.success_step is not None else "failed"
        ax.set_title(f"{ep.task}: {verdict}", color="green" if ep.success_step is not None else "red", fontsize=10)
        ax.set_aspect("equal")
        if k == 0:
            ax.legend(loc="lower right", fontsize=7)
    fig.suptitle(title, fontsize=11)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    return out


def replay(
    run_dir: Path,
    cell_id: str,
    step: int | None,
    episodes: int | None = None,
    acting: dict[str, Any] | None = None,
    dims: Any = None,
) -> tuple[list[Episode], Maze | None, int]:
    """A cell's checkpoint at `step` (None: the latest) replayed on `episodes` evaluation episodes (None:
    all its evaluation's episodes); with the task's maze and the checkpoint's step. `acting` replaces
    config fields that only acting reads (`Algorithm.acting_config`: an acting rule tried on trained parameters);
    `dims` as `record_episodes` has it (`slice(None)`: every dim)."""
    cell, budget = load_cell(run_dir, cell_id)
    state, saved_step = load_state(ResultsStore(run_dir), cell, step)
    if acting:
        state = state.replace(config=get_algorithm(cell.algo).acting_config(state.config, acting))
    suite = get_suite(cell.suite)
    dataset = suite.dataset(cell.task, cell.profile)
    if episodes is None:
        episodes = budget.eval_episodes * len(suite.eval_tasks(cell.task))
    recorded = record_episodes(cell, budget, state, saved_step, episodes, dataset, dims)
    return recorded, maze_of(dataset.meta), saved_step


def _check_episodes(episodes: int | None) -> None:
    if episodes is not None and episodes < 1:
        raise HarnessError(f"--episodes must be at least 1, got {episodes}")


PICKS: dict[str, Callable[[Episode], bool]] = {
    "solved": lambda ep: ep.success_step is not None,
    "failed": lambda ep: ep.success_step is None,
}


def _check_pick(kinds: Sequence[str]) -> None:
    unknown = [k for k in kinds if k not in PICKS]
    if unknown:
        raise HarnessError(f"--pick takes {' or '.join(PICKS)} (comma-separated), got {', '.join(unknown)}")


def pick_episodes(episodes: list[Episode], kinds: Sequence[str]) -> tuple[list[int], list[str]]:
    """The index of the first episode of each kind in `kinds` (PICKS), in that order, and the kinds no
    episode is."""
    _check_pick(kinds)
    found = {k: next((i for i, ep in enumerate(episodes) if PICKS[k](ep)), None) for k in kinds}
    return [i for i in found.values() if i is not None], [k for k, i in found.items() if i is None]


def rollouts_report(
    run_dir: Path,
    cell_id: str,
    step: int | None,
    episodes: int | None,
    out: Path,
    acting: dict[str, Any] | None = None,
    pick: Sequence[str] = (),
) -> str:
    """Replay and draw `episodes` evaluation episodes of a cell's checkpoint (with the acting-only fields
    `acting`, as `replay` has them; None: all its evaluation's); one summary line each. `pick`: draw only the
    first episode of each of these kinds (`pick_episodes`), numbered as the evaluation ran them."""
    _check_episodes(episodes)
    _check_pick(pick)  # before the replay, which takes minutes
    recorded, maze, saved_step = replay(run_dir, cell_id, step, episodes, acting)
    chosen, missing = pick_episodes(recorded, pick) if pick else (list(range(len(recorded))), [])
    if not chosen:
        raise HarnessError(f"no {' or '.join(missing)} episode among the {len(recorded)} replayed: nothing to draw")
    plot_episodes([recorded[i] for i in chosen], maze, f"{cell_id} at step {saved_step}", out)
    lines = [f"episode {i}: {recorded[i].summary(maze)}" for i in chosen]
    lines += [f"no {kind} episode among the {len(recorded)} replayed" for kind in missing]
    return "\n".join(
        [*lines, f"{sum(e.success_step is not None for e in recorded)}/{len(recorded)} succeeded; wrote {out}"]
    )


def stalled(ep: Episode, limit: float) -> bool:
    """Whether the episode's position std (its larger axis's) over its last STALL_WINDOW steps is below `limit`
    (x-y units); an episode shorter than the window never stalls."""
    return len(ep.xy) >= STALL_WINDOW and float(ep.xy[-STALL_WINDOW:].std(0).max()) < limit


def target_shares(episodes: list[Episode], flag: Callable[[Episode, np.ndarray], np.ndarray]) -> dict[str, float]:
    """Each target the episodes hold (in the order they report them): the share of those episodes' steps at
    which `flag(episode, the target's (T, 2) positions)` holds."""
    names = list(dict.fromkeys(name for ep in episodes for name in ep.targets))
    return {
        name: float(np.concatenate([flag(ep, ep.targets[name]) for ep in episodes if name in ep.targets]).mean())
        for name in names
    }


def wall_shares(failed: list[Episode], maze: Maze) -> dict[str, float]:
    """Each target's share of the failed episodes' steps inside a wall."""
    return target_shares(failed, lambda _, t: in_wall(t, maze))


def goal_shares(episodes: list[Episode], radius: float) -> dict[str, float]:
    """Each target's share of all the episodes' steps within `radius` (x-y units) of the episode's goal, i.e. the
    policy hands the goal itself to the level below."""
    return target_shares(episodes, lambda ep, t: np.linalg.norm(t - ep.goal_xy, axis=1) <= radius)


@dataclass(frozen=True)
class CellSummary:
    """One cell's replayed episodes aggregated; `in_wall` and `stalls` are None without a maze."""

    cell_id: str
    step: int
    episodes: int
    succeeded: int
    failed_steps: int
    in_wall: dict[str, float] | None
    stalls: int | None
    at_goal: dict[str, float] | None = None


def summarize(cell_id: str, step: int, episodes: list[Episode], maze: Maze | None, stall_cells: float) -> CellSummary:
    """`episodes`' figures aggregated: successes, the failed episodes' steps, each target's share of those steps
    in a wall (`wall_shares`), the failures that stalled (`stalled` below `stall_cells` maze cells), and each
    target's share of all steps at the goal (`goal_shares`, within AT_GOAL_CELLS maze cells)."""
    failed = [ep for ep in episodes if ep.success_step is None]
    return CellSummary(
        cell_id=cell_id,
        step=step,
        episodes=len(episodes),
        succeeded=len(episodes) - len(failed),
        failed_steps=sum(len(ep.xy) for ep in failed),
        in_wall=None if maze is None else wall_shares(failed, maze),
        stalls=None if maze is None else sum(stalled(ep, stall_cells * maze.unit) for ep in failed),
        at_goal=None if maze is None else goal_shares(episodes, AT_GOAL_CELLS * maze.unit),
    )


def summary_table(summaries: list[CellSummary]) -> str:
    """The Markdown table of `summaries`, one line per cell and a wall column per target any cell holds."""
    names = list(dict.fromkeys(n for s in summaries for n in s.in_wall or {}))
    out = ["| cell | step | succeeded | failed-episode steps | " + "".join(f"{n} in a wall | " for n in names)]
    out[0] += "stalled failures | " + "".join(f"{n} at g (all steps) | " for n in names)
    out[0] = out[0].rstrip()
    out.append("|---|---:|---:|---:|" + "---:|" * (2 * len(names) + 1))
    for s in summaries:
        walls = [_percent(s.in_wall, n) for n in names]
        stalls = "–" if s.stalls is None else f"{s.stalls}/{s.episodes - s.succeeded}"
        at_goal = [_percent(s.at_goal, n) for n in names]
        cells = [s.cell_id, str(s.step), f"{s.succeeded}/{s.episodes}", str(s.failed_steps), *walls, stalls, *at_goal]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def _percent(shares: dict[str, float] | None, name: str) -> str:
    return "–" if shares is None or name not in shares else f"{100 * shares[name]:.1f} %"


def rollouts_summary(
    run_dir: Path,
    cell_ids: list[str],
    step: int | None,
    episodes: int | None = None,
    stall_cells: float = STALL_CELLS,
    acting: dict[str, Any] | None = None,
) -> str:
    """`summary_table` of each cell's checkpoint at `step` replayed on `episodes` evaluation episodes (None:
    all its evaluation's), with the acting-only fields `acting` (`replay`)."""
    _check_episodes(episodes)
    if not stall_cells > 0:
        raise HarnessError(f"--stall-cells must be above 0, got {stall_cells}")
    summaries = []
    for cell_id in cell_ids:
        recorded, maze, saved_step = replay(run_dir, cell_id, step, episodes, acting)
        summaries.append(summarize(cell_id, saved_step, recorded, maze, stall_cells))
    return summary_table(summaries)
