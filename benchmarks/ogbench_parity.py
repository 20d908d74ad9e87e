"""Lockstep parity with OGBench's own agents: the same initial parameters, the same batches, N updates.

For HIQL, GC-IQL and GCBC, OGBench's agent (its `impls/agents/*.py`, read from the user's checkout,
never copied) is created at this project's resolved `cpu` config of the task; its initial parameters are
mapped into this project's state (Adam's moments start at zero in both). Each step, one batch drawn by
OGBench's `GCDataset` / `HGCDataset` from the `-ogbench.npz` copy of the generated dataset is fed to
both updates. Printed per step range: the largest relative deviation of the online parameters, of the
target parameters and of the losses (relative = ||ours - OGBench|| / max(||ours||, ||OGBench||) per parameter
array, the largest over arrays; and the largest absolute difference of any one parameter).

With `--checkpoint RUN_DIR --cell CELL_ID`, one trained checkpoint is also scored by OGBench's
`utils.evaluation.evaluate` on OGBench's registered env (`TASK-v0`, its own time limit) and by this
project's `Evaluator`, each episode reset with the env seed the evaluator gives it (those of the
grid's own evaluation at the checkpoint's step, whose stored score is printed beside); per-episode
success and length are compared.

  python benchmarks/ogbench_parity.py --ogbench-impls PATH/ogbench/impls [--task pointmaze-medium-navigate]
      [--algos hiql,gciql,gcbc] [--steps 100] [--x64] [--checkpoint RUN_DIR --cell CELL_ID [--step S]]

OGBench's impls import `ml_collections` and `distrax` (`pip install ml_collections distrax`; where distrax
does not import, `ogbench_loop.distrax_stand_in` supplies the one distribution these agents use).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ogbench_loop import distrax_stand_in  # noqa: E402

from algorithms.common.networks import AgentState, new_state  # noqa: E402
from harness.cell import resolve_config  # noqa: E402
from harness.errors import HarnessError  # noqa: E402
from harness.registry import get_algorithm, get_suite  # noqa: E402
from harness.results import Cell  # noqa: E402

RANGES = ((1, 1), (2, 10), (11, 25), (26, 50), (51, 100), (101, 250), (251, 1000))


# ---------------------------------------------------------------- OGBench's side


@dataclass(frozen=True)
class Mapping:
    """How one algorithm's parameters correspond: OGBench module -> (our module, our sub-path)."""

    agent: str  # OGBench's agents/<agent>.py
    dataset: str  # OGBench's dataset class
    online: dict[str, tuple[str, str]]  # our (module, first key under "params") -> OGBench module
    target: dict[str, tuple[str, str]]
    losses: dict[str, str]  # our metric -> OGBench's info key
    ogbench_config: Callable[[Any], dict[str, Any]]


VALUE_FIELDS = (
    "lr",
    "batch_size",
    "value_hidden_dims",
    "actor_hidden_dims",
    "layer_norm",
    "discount",
    "tau",
    "expectile",
)
HIQL_FIELDS = ("low_alpha", "high_alpha", "rep_dim", "value_p_curgoal", "value_p_trajgoal", "value_p_randomgoal")


def _same_named(c: Any, names: tuple[str, ...]) -> dict[str, Any]:
    """The config fields OGBench's config calls by the same name."""
    return {name: getattr(c, name) for name in names}


def _hiql_config(c: Any) -> dict[str, Any]:
    return {
        **_same_named(c, VALUE_FIELDS + HIQL_FIELDS),
        "subgoal_steps": c.waysteps,
        "actor_p_trajgoal": 1.0 - c.high_p_randomgoal,
        "actor_p_randomgoal": c.high_p_randomgoal,
    }


def _gciql_config(c: Any) -> dict[str, Any]:
    # actor_loss: HIQL's GC-IQL baseline uses AWR (OGBench's default is DDPG+BC)
    return {**_same_named(c, (*VALUE_FIELDS, "alpha")), "actor_loss": "awr"}


def _gcbc_config(c: Any) -> dict[str, Any]:
    return _same_named(c, ("lr", "batch_size", "actor_hidden_dims"))


MAPPINGS = {
    "hiql": Mapping(
        "hiql",
        "HGCDataset",
        online={
            ("value", "goal_rep"): "goal_rep",
            ("value", "heads"): "value",
            ("high_actor", ""): "high_actor",
            ("low_actor", ""): "low_actor",
        },
        target={("value", "goal_rep"): "goal_rep", ("value", "heads"): "target_value"},
        losses={
            "value_loss": "value/value_loss",
            "low_actor_loss": "low_actor/actor_loss",
            "high_actor_loss": "high_actor/actor_loss",
        },
        ogbench_config=_hiql_config,
    ),
    "gciql": Mapping(
        "gciql",
        "GCDataset",
        online={("value", "heads"): "value", ("critic", "heads"): "critic", ("actor", ""): "actor"},
        target={("critic", "heads"): "target_critic"},
        losses={
            "value_loss": "value/value_loss",
            "critic_loss": "critic/critic_loss",
            "actor_loss": "actor/actor_loss",
        },
        ogbench_config=_gciql_config,
    ),
    "gcbc": Mapping(
        "gcbc",
        "GCDataset",
        online={("actor", ""): "actor"},
        target={},
        losses={"actor_loss": "actor/actor_loss"},
        ogbench_config=_gcbc_config,
    ),
}


def import_ogbench(impls: Path) -> None:
    if not (impls / "agents" / "hiql.py").is_file():
        raise HarnessError(f"{impls} has no agents/hiql.py; pass the impls/ folder of an OGBench checkout")
    distrax_stand_in()
    sys.path.insert(0, str(impls))


def ogbench_agent(mapping: Mapping, config: Any, npz: Path, seed: int) -> tuple[Any, Any]:
    """OGBench's agent and dataset class for `npz`, OGBench's defaults overridden by our config."""
    import importlib

    from ogbench.utils import load_dataset
    from utils import datasets  # OGBench's code, from the given folder

    module = importlib.import_module(f"agents.{mapping.agent}")
    agent_class = next(v for k, v in vars(module).items() if k.endswith("Agent") and k != "Agent")
    og_config = module.get_config()
    og_config.update(mapping.ogbench_config(config))
    data = getattr(datasets, mapping.dataset)(
        datasets.Dataset.create(**load_dataset(str(npz), compact_dataset=True)), og_config
    )
    example = data.sample(1)
    return agent_class.create(seed, example["observations"], example["actions"], og_config), data


def _ogbench_part(params: dict, module: str, our_key: str) -> dict:
    """OGBench's parameters of `module` in our layout (an ensemble of one gets its leading axis)."""
    p = params[f"modules_{module}"]
    if our_key == "goal_rep":
        return {"MLP_0": p["layers_0"]}  # nn.Sequential([MLP, LengthNormalize])
    if our_key == "heads":
        net = p["value_net"]
        return net if net["Dense_0"]["kernel"].ndim == 3 else jax.tree.map(lambda x: x[None], net)
    return {"MLP_0": p["actor_net"], "Dense_0": p["mean_net"]}  # an actor: its MLP and its mean layer


def map_params(og_params: dict, table: dict[tuple[str, str], str], like: dict) -> dict:
    """OGBench's parameters in the tree structure of `like` (ours), module by module."""
    out: dict[str, Any] = {}
    for (module, key), og_module in table.items():
        if module not in like:
            continue
        part = _ogbench_part(og_params, og_module, key)
        if key:
            if key not in like[module]["params"]:
                continue
            out.setdefault(module, {"params": {}})["params"][key] = part
        else:
            out[module] = {"params": part}
    converted = jax.tree.map(jnp.asarray, out)
    jax.tree.map(lambda a, b: _same_shape(a, b), like, converted)  # structure and shapes must agree
    return converted


def _same_shape(a: jax.Array, b: jax.Array) -> None:
    if a.shape != b.shape:
        raise HarnessError(f"parameter shapes differ: ours {a.shape}, OGBench's {b.shape}")


# ---------------------------------------------------------------- lockstep


def relative_deviation(ours: dict, theirs: dict) -> float:
    """max over parameter arrays of ||ours - theirs|| / max(||ours||, ||theirs||) (0 for equal trees)."""

    def one(a: jax.Array, b: jax.Array) -> float:
        scale = max(float(jnp.linalg.norm(a)), float(jnp.linalg.norm(b)))
        return float(jnp.linalg.norm(a - b)) / scale if scale > 0 else 0.0

    return max(jax.tree.leaves(jax.tree.map(one, ours, theirs)), default=0.0)


def largest_difference(ours: dict, theirs: dict) -> float:
    """max |ours - theirs| over all parameters."""
    return max(jax.tree.leaves(jax.tree.map(lambda a, b: float(jnp.max(jnp.abs(a - b))), ours, theirs)), default=0.0)


def our_state(name: str, config: Any, obs_dim: int, action_dim: int, og_params: dict) -> AgentState:
    """Our initial state with OGBench's initial parameters (online and target) and fresh Adam moments."""
    from harness.plugin import Spec

    algo = get_algorithm(name)
    template = algo.init(jax.random.PRNGKey(0), Spec(obs_dim, action_dim), config)
    mapping = MAPPINGS[name]
    params = map_params(og_params, mapping.online, template.params)
    state = new_state(params, list(template.target_params), config.lr, config, obs_dim, action_dim)
    return state.replace(target_params=map_params(og_params, mapping.target, template.target_params))


def generated_npz(task: str, profile: str) -> Path:
    """The OGBench-format copy that data generation writes beside a generated maze dataset."""
    from suites import antmaze, pointmaze

    for family in (pointmaze.MAZES_DATA, antmaze.GENERATED):
        if family.owns(task):
            path = family.dataset_path(task, profile)
            return path.with_name(path.stem + "-ogbench.npz")
    raise HarnessError(f"{task} is not a generated maze task; the parity tool runs on pointmaze-* / antmaze-* data")


def lockstep(name: str, task: str, suite: str, profile: str, steps: int, seed: int) -> list[dict[str, float]]:
    """Per step: the relative deviations of online params, target params and each loss."""
    cell = Cell(suite=suite, task=task, algo=name, seed=seed, profile=profile)
    config = resolve_config(cell)
    dataset = get_suite(suite).dataset(task, profile)
    npz = generated_npz(task, profile)
    np.random.seed(seed)  # OGBench's datasets sample with numpy's global generator
    mapping = MAPPINGS[name]
    agent, og_data = ogbench_agent(mapping, config, npz, seed)
    dtype = jnp.float64 if jax.config.jax_enable_x64 else jnp.float32
    if dtype == jnp.float64:  # both sides in float64: what is left is a difference in the maths, not rounding
        p64 = jax.tree.map(lambda x: jnp.asarray(x, dtype), agent.network.params)
        agent = agent.replace(network=agent.network.replace(params=p64, opt_state=agent.network.tx.init(p64)))
    state = our_state(name, config, dataset.obs_dim, dataset.action_dim, agent.network.params)
    update = jax.jit(get_algorithm(name).update)
    rows = []
    for step in range(1, steps + 1):
        batch = {k: np.asarray(v, dtype) for k, v in og_data.sample(config.batch_size).items()}
        agent, info = agent.update(batch)
        state, metrics = update(state, {k: jnp.asarray(v) for k, v in batch.items()})
        online = map_params(agent.network.params, mapping.online, state.params)
        target = map_params(agent.network.params, mapping.target, state.target_params)
        rows.append(
            {
                "step": step,
                "params rel": relative_deviation(state.params, online),
                "params max abs": largest_difference(state.params, online),
                "target rel": relative_deviation(state.target_params, target),
                **{
                    ours: abs(float(metrics[ours]) - float(info[theirs])) / max(abs(float(info[theirs])), 1e-12)
                    for ours, theirs in mapping.losses.items()
                },
            }
        )
    return rows


def range_table(name: str, rows: list[dict[str, float]]) -> list[str]:
    keys = [k for k in rows[0] if k != "step"]
    lines = []
    for lo, hi in RANGES:
        block = [r for r in rows if lo <= r["step"] <= hi]
        if block:
            cells = " | ".join(f"{max(r[k] for r in block):.1e}" for k in keys)
            lines.append(f"| {name} | {lo}-{hi} | {cells} |")
    return lines


# ---------------------------------------------------------------- evaluation


class SeededResets(gymnasium.Wrapper):
    """Resets the wrapped env with the next of `seeds` (the harness evaluator's env seeds), the way the
    harness resets its own envs, and tells `on_reset` the episode's first observation and goal."""

    def __init__(self, env: gymnasium.Env, seeds: list[int], on_reset: Callable[[np.ndarray, np.ndarray], None]):
        super().__init__(env)
        self.seeds, self.on_reset = iter(seeds), on_reset

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        from suites.locomaze import seeded_reset

        ob, info = seeded_reset(self.env, next(self.seeds), options or {})
        self.on_reset(ob, info["goal"])
        return ob, info


class HarnessAgent:
    """OGBench's agent interface (`sample_actions`) over a harness evaluation policy (temperature 0).

    With `rows` > 1, episode k's observation is fed as row k of a `rows`-row batch (the other rows are
    copies), the shape in which the harness evaluator computes it: XLA rounds a row the same way only
    in the same shape, and the ant's dynamics grow a 4e-7 action difference into another episode."""

    def __init__(self, policy: Any, rows: int = 1) -> None:
        self.policy, self.rows, self.episode = policy, rows, -1

    def _batch(self, x: np.ndarray) -> np.ndarray:
        return np.repeat(np.asarray(x, np.float32)[None], self.rows, axis=0)

    def reset(self, ob: np.ndarray, goal: np.ndarray) -> None:
        self.episode += 1
        self.policy.reset(self._batch(ob), self._batch(goal))

    def sample_actions(self, observations: np.ndarray, goals: np.ndarray, seed: jax.Array, temperature: float) -> Any:
        return self.policy(self._batch(observations), self._batch(goals), seed)[self.episode % self.rows]


def evaluation_parity(
    run_dir: Path, cell_id: str, step: int | None, episodes: int | None, single_row: bool
) -> list[str]:
    """Per-episode (success, length) of one checkpoint in both evaluators, on the same env seeds."""
    from utils.evaluation import evaluate  # OGBench's

    from harness.evaluate import Evaluator
    from harness.results import ResultsStore
    from harness.rollouts import load_cell, load_state
    from harness.train import make_policy

    cell, budget = load_cell(run_dir, cell_id)
    state, at = load_state(ResultsStore(run_dir), cell, step)
    algo, suite = get_algorithm(cell.algo), get_suite(cell.suite)
    ours = Evaluator(suite, cell.task, episodes or budget.eval_episodes, cell.seed)
    # the env seeds of the grid's own evaluation at that step
    evaluation = budget.eval_steps().index(at) if at in budget.eval_steps() else 0
    episodes = len(ours.plan) // len(ours.eval_tasks)
    env_seeds = ours.env_seeds([cell.seed], evaluation)
    progress, lengths = ours.episodes(make_policy(algo, state), [cell.seed], evaluation)
    agent = HarnessAgent(make_policy(algo, state), 1 if single_row else len(env_seeds))
    env_id = f"{cell.task.rsplit('-', 1)[0]}-v0"  # OGBench's env of a dataset: its name without the dataset type
    if env_id not in gymnasium.registry:
        raise HarnessError(f"OGBench registers no env {env_id} for {cell.task}")
    env = SeededResets(gymnasium.make(env_id), env_seeds, agent.reset)
    theirs = []
    for task in ours.eval_tasks:
        _, trajs, _ = evaluate(agent, env, task.options["task_id"], {"discrete": False}, episodes)
        theirs += [(float(t["info"][-1]["success"]), len(t["action"])) for t in trajs]
    lines = [
        f"checkpoint {cell_id} at step {at}; {len(env_seeds)} episodes ({episodes} per task), env seeds "
        f"{env_seeds[0]}..{env_seeds[-1]}; OGBench's loop feeds the policy {agent.rows}-row batches",
        "| episode | env seed | harness: success, steps | OGBench evaluate: success, steps | same |",
        "|---:|---:|---|---|---|",
    ]
    same = 0
    for i, (seed, p, n, (s, m)) in enumerate(zip(env_seeds, progress, lengths, theirs)):
        agree = (float(p), int(n)) == (s, m)
        same += agree
        lines.append(f"| {i} | {seed} | {p:.0f}, {n} | {s:.0f}, {m} | {'yes' if agree else 'NO'} |")
    ours_score = 100 * float(np.mean(progress))
    theirs_score = 100 * float(np.mean([s for s, _ in theirs]))
    lines.append(f"same outcome and length: {same}/{len(theirs)}; success {ours_score:.1f} % vs {theirs_score:.1f} %")
    row = ResultsStore(run_dir).row_path(cell, at)
    if row.is_file() and episodes == budget.eval_episodes:
        lines.append(f"the grid's row at step {at} (the same env seeds): {json.loads(row.read_text())['score']:.1f} %")
    return lines


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ogbench-impls", required=True, type=Path, help="the impls/ folder of an OGBench checkout")
    p.add_argument("--task", default="pointmaze-medium-navigate")
    p.add_argument("--suite", default="pointmaze")
    p.add_argument("--profile", default="cpu")
    p.add_argument("--algos", default="hiql,gciql,gcbc")
    p.add_argument("--steps", type=int, default=100, help="lockstep updates (0: skip the lockstep check)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--x64", action="store_true", help="run both updates in float64 (rounding out of the way)")
    p.add_argument("--checkpoint", type=Path, help="a run dir with a trained cell's checkpoint")
    p.add_argument("--cell", help="the cell id in --checkpoint")
    p.add_argument("--step", type=int, help="the checkpoint's step (default: the latest)")
    p.add_argument("--single-row", action="store_true", help="OGBench's loop calls the policy on one row")
    p.add_argument("--episodes", type=int, help="episodes per evaluation task (default: the cell's budget)")
    args = p.parse_args()
    jax.config.update("jax_enable_x64", args.x64)
    try:
        import_ogbench(args.ogbench_impls)
        precision = "float64" if args.x64 else "float32"
        print(f"{jax.devices()[0]}; {args.task} ({args.profile} config and data), {args.steps} updates, {precision}")
        header = None
        for name in args.algos.split(",") if args.steps > 0 else []:  # --steps 0: the evaluation check only
            if name not in MAPPINGS:
                raise HarnessError(f"no OGBench mapping for {name!r}; choose from {', '.join(MAPPINGS)}")
            rows = lockstep(name, args.task, args.suite, args.profile, args.steps, args.seed)
            if header is None or header != [k for k in rows[0] if k != "step"]:
                header = [k for k in rows[0] if k != "step"]
                print(f"| algo | steps | {' | '.join(header)} |")
                print("|---|---|" + "---:|" * len(header))
            print("\n".join(range_table(name, rows)), flush=True)
        if args.checkpoint is not None:
            if not args.cell:
                raise HarnessError("--checkpoint needs --cell CELL_ID")
            lines = evaluation_parity(args.checkpoint, args.cell, args.step, args.episodes, args.single_row)
            print("\n".join(lines))
    except HarnessError as exc:
        sys.exit(f"ogbench_parity: {exc}")


if __name__ == "__main__":
    main()
