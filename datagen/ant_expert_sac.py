"""The trainer of the antmaze suite's ant expert (suites/ant_expert.py): SAC on `online-ant-xy-v0`.

OGBench makes its antmaze datasets by letting a directional ant controller follow a BFS oracle through the
maze; the controller is SAC trained for 400k environment steps on `online-ant-xy-v0` (the ant of
`ogbench.online_locomotion`, observation without xy, wrapped by `GymXYWrapper`: a unit direction z
is appended to the observation, resampled every 100 steps, and the reward is the ant's xy
displacement along z). Settings are OGBench's (`impls/agents/sac.py`, `data_gen_scripts/main_sac.py`):
actor and critic 2x256 GELU MLPs, Adam lr 1e-4, batch 256, tau 0.005, discount 0.99, a tanh-squashed
Gaussian with state-dependent log-std in [-5, 2] (final layers initialised at scale 0.01), twin
critics with the min in the target, an auto-tuned temperature alpha with target entropy -|A|/2,
10k uniformly random seed steps, one update per environment step.

The loop differs from OGBench's only in how the work is batched, not in the math: `num_envs`
environments step in lockstep with one batched policy call, and the `num_envs` updates due for those
steps run as one jitted `lax.scan` (the policy acting in the next step is at most `num_envs` updates
newer than OGBench's would be).

`retrain` (`harness data expert ant`) trains, picks a late snapshot, gates it on oracle-driven maze
episodes and ships only the actor (`suites/data/ant_expert.npz`, with its card `ant_expert.json`), which
the suites run through `suites.ant_expert.ExpertPolicy`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import struct
from flax.traverse_util import flatten_dict

from harness.errors import HarnessError
from harness.nn import MLP
from harness.paths import atomic_path
from suites import locomaze
from suites.ant_expert import (
    ACTION_DIM,
    Actor,
    ActorConfig,
    ExpertPolicy,
    actor_network,
    ant_expert_path,
    deterministic_actor,
)

OBS_DIM = 29  # 27 proprioceptive dims (no xy) + the 2-dim direction
EPISODE_STEPS = 1000  # online-ant-v0's time limit
RESAMPLE_INTERVAL = 100  # OGBench: GymXYWrapper(resample_interval=100)


@dataclass(frozen=True)
class SACConfig:
    """OGBench's SAC settings for the ant expert (impls/agents/sac.py, main_sac.py for online-ant-xy-v0)."""

    train_steps: int = 400_000  # environment steps
    seed_steps: int = 10_000  # uniformly random actions first; updates start once the buffer has this many
    batch_size: int = 256
    hidden_dims: tuple[int, ...] = ActorConfig.hidden_dims
    lr: float = 1e-4
    discount: float = 0.99
    tau: float = 0.005
    target_entropy_multiplier: float = 0.5  # target entropy = -0.5 * |A|
    log_std_min: float = ActorConfig.log_std_min
    log_std_max: float = ActorConfig.log_std_max
    actor_fc_scale: float = ActorConfig.actor_fc_scale
    num_envs: int = 8  # environments in lockstep = updates fused per call
    eval_every: int = 50_000
    eval_episodes: int = 10  # at each intermediate evaluation; the final one uses `final_eval_episodes`
    final_eval_episodes: int = 50  # OGBench's eval_episodes

    @property
    def actor(self) -> ActorConfig:
        """The actor's part of these settings, read as the shipped expert's card is read."""
        return ActorConfig.from_card(asdict(self))


# ---------------------------------------------------------------- networks


class TwinCritic(nn.Module):
    """Q_1, Q_2(s, a) -> (2, batch)."""

    hidden_dims: Sequence[int]

    @nn.compact
    def __call__(self, observations: jax.Array, actions: jax.Array) -> jax.Array:
        heads = nn.vmap(
            MLP, variable_axes={"params": 0}, split_rngs={"params": True}, in_axes=None, out_axes=0, axis_size=2
        )
        return heads((*self.hidden_dims, 1))(jnp.concatenate([observations, actions], -1)).squeeze(-1)


def tanh_gaussian_sample(key: jax.Array, mean: jax.Array, log_std: jax.Array) -> tuple[jax.Array, jax.Array]:
    """a = tanh(u), u ~ N(mean, std); log pi(a) with the tanh change of variables (stable form)."""
    u = mean + jnp.exp(log_std) * jax.random.normal(key, mean.shape)
    log_normal = -0.5 * (((u - mean) / jnp.exp(log_std)) ** 2 + 2 * log_std + jnp.log(2 * jnp.pi))
    log_det = 2.0 * (jnp.log(2.0) - u - jax.nn.softplus(-2.0 * u))  # log(1 - tanh(u)^2)
    return jnp.tanh(u), (log_normal - log_det).sum(-1)


# ---------------------------------------------------------------- training state and update


@struct.dataclass
class SACState:
    params: dict[str, Any]  # {"actor", "critic", "log_alpha"}
    target_critic: dict[str, Any]
    opt_state: optax.OptState
    key: jax.Array
    steps: jax.Array


def networks(cfg: SACConfig) -> tuple[Actor, TwinCritic]:
    return actor_network(cfg.actor), TwinCritic(cfg.hidden_dims)


def init_state(seed: int, cfg: SACConfig) -> SACState:
    actor, critic = networks(cfg)
    key, k_actor, k_critic = jax.random.split(jax.random.PRNGKey(seed), 3)
    obs, act = jnp.zeros((1, OBS_DIM)), jnp.zeros((1, ACTION_DIM))
    params = {
        "actor": actor.init(k_actor, obs)["params"],
        "critic": critic.init(k_critic, obs, act)["params"],
        "log_alpha": jnp.zeros(()),
    }  # alpha starts at 1 (OGBench's LogParam)
    target = jax.tree_util.tree_map(jnp.copy, params["critic"])  # its own buffers (donated)
    return SACState(params, target, optax.adam(cfg.lr).init(params), key, jnp.zeros((), jnp.int32))


def sac_loss(
    params: dict[str, Any], target_critic: dict[str, Any], batch: dict[str, jax.Array], key: jax.Array, cfg: SACConfig
) -> tuple[jax.Array, dict[str, jax.Array]]:
    """Critic + actor + temperature losses, each differentiated only w.r.t. its own parameters."""
    actor, critic = networks(cfg)
    k_next, k_pi = jax.random.split(key)
    alpha = jnp.exp(jax.lax.stop_gradient(params["log_alpha"]))
    frozen = jax.lax.stop_gradient(params)
    # Critic: y = r + gamma * mask * (min_i Q'_i(s', a') - alpha * log pi(a'|s')), a' ~ pi(.|s').
    next_actions, next_log_probs = tanh_gaussian_sample(
        k_next, *actor.apply({"params": frozen["actor"]}, batch["next_observations"])
    )
    next_q = critic.apply({"params": target_critic}, batch["next_observations"], next_actions).min(0)
    target = batch["rewards"] + cfg.discount * batch["masks"] * (next_q - alpha * next_log_probs)
    q = critic.apply({"params": params["critic"]}, batch["observations"], batch["actions"])
    critic_loss = jnp.square(q - jax.lax.stop_gradient(target)).mean()
    # Actor: E[alpha * log pi(a|s) - min_i Q_i(s, a)], a ~ pi(.|s).
    actions, log_probs = tanh_gaussian_sample(k_pi, *actor.apply({"params": params["actor"]}, batch["observations"]))
    q_pi = critic.apply({"params": frozen["critic"]}, batch["observations"], actions).min(0)
    actor_loss = (alpha * log_probs - q_pi).mean()
    # Temperature: alpha * (H(pi) - H_target).
    entropy = -jax.lax.stop_gradient(log_probs).mean()
    target_entropy = -cfg.target_entropy_multiplier * ACTION_DIM
    alpha_loss = jnp.exp(params["log_alpha"]) * (entropy - target_entropy)
    metrics = {"critic_loss": critic_loss, "actor_loss": actor_loss, "alpha": alpha, "entropy": entropy, "q": q.mean()}
    return critic_loss + actor_loss + alpha_loss, metrics


def sac_update(state: SACState, batch: dict[str, jax.Array], cfg: SACConfig) -> tuple[SACState, dict[str, Any]]:
    key, k_loss = jax.random.split(state.key)
    grads, metrics = jax.grad(sac_loss, has_aux=True)(state.params, state.target_critic, batch, k_loss, cfg)
    updates, opt_state = optax.adam(cfg.lr).update(grads, state.opt_state, state.params)
    params = optax.apply_updates(state.params, updates)
    target = jax.tree_util.tree_map(lambda p, t: cfg.tau * p + (1 - cfg.tau) * t, params["critic"], state.target_critic)
    return SACState(params, target, opt_state, key, state.steps + 1), metrics


def make_train_step(cfg: SACConfig) -> Callable[..., tuple[SACState, dict[str, Any], jax.Array]]:
    """One jitted call: K fused updates on K stacked batches, then actions for the next env step."""
    actor, _ = networks(cfg)

    def train_step(state: SACState, batches: dict[str, jax.Array], obs: jax.Array):
        state, metrics = jax.lax.scan(lambda s, b: sac_update(s, b, cfg), state, batches)
        key, k_act = jax.random.split(state.key)
        actions, _ = tanh_gaussian_sample(k_act, *actor.apply({"params": state.params["actor"]}, obs))
        return state.replace(key=key), jax.tree_util.tree_map(jnp.mean, metrics), actions

    return jax.jit(train_step, donate_argnums=0)


# ---------------------------------------------------------------- environments


def make_online_env(seed: int) -> Any:
    """OGBench's `online-ant-xy-v0`: the online ant with GymXYWrapper (direction resampled every 100 steps)."""
    import gymnasium
    import ogbench.online_locomotion  # noqa: F401  (registers online-ant-v0)
    from ogbench.online_locomotion.wrappers import GymXYWrapper

    env = GymXYWrapper(gymnasium.make("online-ant-v0"), resample_interval=RESAMPLE_INTERVAL)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    return env


class ReplayBuffer:
    """A flat numpy buffer of (s, a, r, mask, s') rows, sampled uniformly with a seeded generator."""

    def __init__(self, capacity: int, seed: int) -> None:
        self.data = {
            "observations": np.zeros((capacity, OBS_DIM), np.float32),
            "actions": np.zeros((capacity, ACTION_DIM), np.float32),
            "rewards": np.zeros(capacity, np.float32),
            "masks": np.zeros(capacity, np.float32),
            "next_observations": np.zeros((capacity, OBS_DIM), np.float32),
        }
        self.size = 0
        self.rng = np.random.default_rng(seed)

    def add(self, **rows: np.ndarray) -> None:
        n = len(rows["rewards"])
        for name, value in rows.items():
            self.data[name][self.size : self.size + n] = value
        self.size += n

    def sample(self, num_batches: int, batch_size: int) -> dict[str, np.ndarray]:
        idx = self.rng.integers(0, self.size, (num_batches, batch_size))
        return {name: value[idx] for name, value in self.data.items()}


def evaluate_directional(actor_params: dict[str, Any], cfg: SACConfig, episodes: int, seed: int) -> dict[str, float]:
    """Directional return (sum of xy displacement along the commanded direction) over `episodes` episodes,
    all stepped in lockstep with one deterministic policy call per step."""
    act = deterministic_actor(cfg.actor)
    envs = [make_online_env(seed + 10_000 + e) for e in range(episodes)]
    obs = np.stack([env.reset(seed=seed + 10_000 + e)[0] for e, env in enumerate(envs)]).astype(np.float32)
    returns, alive = np.zeros(episodes), np.ones(episodes, bool)
    for _ in range(EPISODE_STEPS):
        actions = np.asarray(act(actor_params, obs))
        for e, env in enumerate(envs):
            if alive[e]:
                ob, reward, terminated, truncated, _ = env.step(actions[e])
                obs[e], returns[e] = ob, returns[e] + reward
                alive[e] = not (terminated or truncated)
        if not alive.any():
            break
    return {"return_mean": float(returns.mean()), "return_std": float(returns.std()), "episodes": episodes}


def train(
    cfg: SACConfig,
    seed: int = 0,
    log: Callable[[str], None] = print,
    on_eval: Callable[[int, dict[str, Any]], None] | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Train the expert; return (actor params, figures: evaluations, env steps/s, updates/s, wall time).

    `on_eval(env_steps, actor_params)` is called at every evaluation (e.g. to keep a snapshot)."""
    np.random.seed(seed)  # GymXYWrapper draws its directions from np.random
    n = cfg.num_envs
    envs = [make_online_env(seed * 1000 + i) for i in range(n)]
    obs = np.stack([env.reset(seed=seed * 1000 + i)[0] for i, env in enumerate(envs)]).astype(np.float32)
    buffer = ReplayBuffer(cfg.train_steps + n, seed)
    state, train_step = init_state(seed, cfg), make_train_step(cfg)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (n, ACTION_DIM)).astype(np.float32)
    episode_returns, running, evaluations, metrics = [], np.zeros(n), [], {}
    t_start, t_env, t_update = time.perf_counter(), 0.0, 0.0
    for step in range(n, cfg.train_steps + 1, n):
        t0 = time.perf_counter()
        previous = obs.copy()
        next_obs, rewards, masks = np.empty_like(obs), np.zeros(n, np.float32), np.ones(n, np.float32)
        for i, env in enumerate(envs):
            ob, rewards[i], terminated, truncated, _ = env.step(actions[i])
            next_obs[i], masks[i] = ob, float(not terminated)  # a time-limit end keeps bootstrapping
            running[i] += rewards[i]
            if terminated or truncated:
                episode_returns.append(running[i])
                running[i] = 0.0
                ob, _ = env.reset()
            obs[i] = ob
        t_env += time.perf_counter() - t0
        buffer.add(observations=previous, actions=actions, rewards=rewards, masks=masks, next_observations=next_obs)
        if buffer.size >= cfg.seed_steps:
            t0 = time.perf_counter()
            state, metrics, new_actions = train_step(state, buffer.sample(n, cfg.batch_size), jnp.asarray(obs))
            actions = np.asarray(new_actions)
            t_update += time.perf_counter() - t0
        else:
            actions = rng.uniform(-1.0, 1.0, (n, ACTION_DIM)).astype(np.float32)
        if step % cfg.eval_every == 0 or step + n > cfg.train_steps:
            episodes = cfg.final_eval_episodes if step + n > cfg.train_steps else cfg.eval_episodes
            result = {"env_steps": step, **evaluate_directional(state.params["actor"], cfg, episodes, seed)}
            evaluations.append(result)
            recent = np.mean(episode_returns[-20:]) if episode_returns else float("nan")
            log(
                f"step {step}: eval return {result['return_mean']:.1f} +- {result['return_std']:.1f} "
                f"({episodes} ep), training return {recent:.1f}, alpha {float(metrics.get('alpha', 1.0)):.3f}, "
                f"{time.perf_counter() - t_start:.0f} s"
            )
            if on_eval is not None:
                on_eval(step, jax.device_get(state.params["actor"]))
    updates = int(state.steps)
    figures = {
        "evaluations": evaluations,
        "updates": updates,
        "wall_s": round(time.perf_counter() - t_start, 1),
        "env_steps_per_s": round(cfg.train_steps / max(t_env, 1e-9), 1),
        "updates_per_s": round(updates / max(t_update, 1e-9), 1),
    }
    return jax.device_get(state.params["actor"]), figures


# ---------------------------------------------------------------- the shipped file


def save_expert(path: Path, actor_params: dict[str, Any], card: dict[str, Any]) -> None:
    """The actor's weights (npz) and its card (json: command, seed, revision, figures) beside it, atomically."""
    flat = {k: np.asarray(v) for k, v in flatten_dict(actor_params, sep="/").items()}
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **flat)
    with atomic_path(path.with_suffix(".json")) as tmp:
        Path(tmp).write_text(json.dumps(card, indent=2) + "\n")


# ---------------------------------------------------------------- quality gate and shipping

GATE_MAZES = ("medium", "large")
GATE_THRESHOLD = 0.9  # share of noiseless oracle-driven episodes that must reach their goal, per maze
# Which snapshot ships: SAC's late snapshots differ most in how often the ant flips at a wall, which the
# directional return barely sees. So the evaluations from SELECT_FROM of training on are candidates,
# screened on antmaze-large (the harder gate maze) with episodes the gate itself does not use.
SELECT_FROM = 0.6
SCREEN_EPISODES_PER_TASK = 4
SCREEN_SEED = 100  # the gate's episodes are seeded 0..9 (+ 1000 x task id); these 100..


def quality_gate(expert: ExpertPolicy, episodes_per_task: int = 10) -> dict[str, float]:
    """Success rate of noiseless oracle-driven episodes (OGBench's 5 tasks x `episodes_per_task`) per gate maze."""
    act = locomaze.ant_controller(expert)
    return {maze: locomaze.oracle_success_rate("ant", maze, act, episodes_per_task) for maze in GATE_MAZES}


def select_snapshot(
    snapshots: dict[int, dict[str, Any]], cfg: SACConfig, log: Callable[[str], None] = print
) -> tuple[int, dict[int, float]]:
    """The candidate (env steps) with the highest screening success on antmaze-large (the later one on a
    tie), and every candidate's screening success."""
    screening = {}
    for step, params in sorted(snapshots.items()):
        act = locomaze.ant_controller(ExpertPolicy.of(params, cfg.actor))
        screening[step] = locomaze.oracle_success_rate("ant", "large", act, SCREEN_EPISODES_PER_TASK, SCREEN_SEED)
        log(f"screening snapshot {step}: antmaze-large oracle-driven success {screening[step]:.2f}")
    best = max(screening, key=lambda step: (screening[step], step))
    return best, screening


def _versions() -> dict[str, str]:
    from importlib.metadata import version

    return {name: version(name) for name in ("jax", "flax", "optax", "mujoco", "gymnasium", "ogbench")}


@dataclass(frozen=True)
class Provenance:
    """Where a trained expert goes and how it was made, for its card."""

    out: Path
    seed: int
    command: str
    git_revision: str


def ship(
    params: dict[str, Any],
    figures: dict[str, Any],
    cfg: SACConfig,
    made: Provenance,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Gate a trained actor and write it to `made.out` (with its card) only if it passes; return the card.

    A failing actor is kept beside it as `*-rejected.npz` (for inspection) and raises HarnessError."""
    out = made.out
    card = {
        "command": made.command,
        "seed": made.seed,
        "git_revision": made.git_revision,
        "config": asdict(cfg),
        "versions": _versions(),
        "training": figures,
    }
    candidate = out.with_name(out.stem + "-rejected.npz")
    save_expert(candidate, params, card)
    gate = quality_gate(ExpertPolicy(candidate))
    card["quality_gate"] = {"oracle_success": gate, "threshold": GATE_THRESHOLD, "episodes_per_maze": 50, "noise": 0.0}
    log(f"quality gate (noiseless oracle-driven success): {gate}")
    if min(gate.values()) < GATE_THRESHOLD:
        save_expert(candidate, params, card)
        raise HarnessError(
            f"the trained ant expert fails the quality gate ({gate}, need >= {GATE_THRESHOLD} on each); "
            f"not shipped, kept at {candidate}"
        )
    save_expert(out, params, card)
    candidate.unlink()
    candidate.with_suffix(".json").unlink()
    return card


def retrain(
    out: Path | None = None, seed: int = 0, cfg: SACConfig | None = None, log: Callable[[str], None] = print
) -> dict[str, Any]:
    """`harness data expert ant`: train with OGBench's settings, gate, and ship to `out` (default: the package)."""
    import subprocess

    cfg = cfg or SACConfig()
    revision = (
        subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent
        ).stdout.strip()
        or "unknown"
    )
    snapshots: dict[int, dict[str, Any]] = {}

    def keep(step: int, params: dict[str, Any]) -> None:
        if step >= SELECT_FROM * cfg.train_steps:
            snapshots[step] = params

    _, figures = train(cfg, seed, log=log, on_eval=keep)
    steps = "" if cfg.train_steps == SACConfig.train_steps else f" --steps {cfg.train_steps}"
    command = f"harness data expert ant --seed {seed}{steps}"
    made = Provenance(out or ant_expert_path(), seed, command, revision)
    return ship_best(snapshots, figures, cfg, made, log)


def ship_best(
    snapshots: dict[int, dict[str, Any]],
    figures: dict[str, Any],
    cfg: SACConfig,
    made: Provenance,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Screen the candidate snapshots, measure the chosen one's directional return, gate and ship it."""
    chosen, screening = select_snapshot(snapshots, cfg, log)
    directional = evaluate_directional(snapshots[chosen], cfg, cfg.final_eval_episodes, made.seed)
    shipped = {"env_steps": chosen, **directional}
    log(f"shipped snapshot {chosen}: directional return {shipped['return_mean']:.1f} +- {shipped['return_std']:.1f}")
    figures = {**figures, "selection": selection_record(chosen, screening), "shipped_directional": shipped}
    return ship(snapshots[chosen], figures, cfg, made, log)


def selection_record(chosen: int, screening: dict[int, float]) -> dict[str, Any]:
    """The card's account of which snapshot shipped and why."""
    return {
        "chosen_env_steps": chosen,
        "screening_maze": "large",
        "screening_episodes": 5 * SCREEN_EPISODES_PER_TASK,
        "screening_seed": SCREEN_SEED,
        "screening_success": {str(step): rate for step, rate in screening.items()},
    }
