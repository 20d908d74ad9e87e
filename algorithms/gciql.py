"""GC-IQL: goal-conditioned IQL (expectile V(s, g), Q(s, a, g) ensemble, AWR actor), as in HIQL's baselines."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache

import jax
import jax.numpy as jnp

from algorithms.common.networks import (
    AgentState,
    GaussianHead,
    GoalValue,
    apply_gradients,
    awr_weights,
    expectile_loss,
    gaussian_log_prob,
    gaussian_sample,
    new_state,
)
from harness.data.samplers import GoalSampling, Tables, actor_goals, sample_indices, value_batch
from harness.plugin import Algorithm, Spec


@dataclass(frozen=True)
class GCIQLConfig:
    """GC-IQL's settings (names in the comments: HIQL's code for its IQL baseline, OGBench's `impls/agents/gciql.py`).

    The code defaults are HIQL's IQL baseline on antmaze medium/large (expectile 0.9, AWR temperature 3). The suites'
    settings rows (suites/*.py; reports/configs.md lists every cell's result) set HIQL's other ones: expectile 0.7
    and alpha 1 on kitchen, CALVIN and the D4RL antmaze-ultra tasks (and their -gen twins, with discount 0.995).
    Every other task (pointmaze, antmaze-*-{navigate,stitch}, manipspace, ogbench) runs the code defaults.
    """

    lr: float = 3e-4  # Adam learning rate (OGBench `lr`)
    batch_size: int = 1024  # transitions per update (OGBench `batch_size`)
    value_hidden_dims: tuple[int, ...] = (512, 512, 512)  # V's and the twin Q's MLP (OGBench `value_hidden_dims`)
    actor_hidden_dims: tuple[int, ...] = (256, 256)  # pi's MLP (HIQL's policy MLP; OGBench: 512 x 3)
    layer_norm: bool = True  # LayerNorm in V's and Q's MLP (OGBench `layer_norm`, HIQL `use_layer_norm`)
    discount: float = 0.99  # gamma of Q's TD backup and of the value goals' geometric sampling (OGBench `discount`)
    tau: float = 0.005  # Polyak rate of the target twin Q (OGBench `tau`)
    expectile: float = 0.9  # IQL expectile tau of V's loss (HIQL `pretrain_expectile`, OGBench `expectile`)
    alpha: float = 3.0  # AWR temperature beta of pi (HIQL `temperature`; OGBench `alpha` with actor_loss="awr")

    def sampling(self) -> GoalSampling:
        return GoalSampling(discount=self.discount)


@dataclass(frozen=True)
class Nets:
    value: GoalValue
    critic: GoalValue
    actor: GaussianHead


@cache
def networks(cfg: GCIQLConfig, action_dim: int) -> Nets:
    return Nets(
        GoalValue(cfg.value_hidden_dims, ensemble=1, layer_norm=cfg.layer_norm),
        GoalValue(cfg.value_hidden_dims, ensemble=2, layer_norm=cfg.layer_norm),
        GaussianHead(cfg.actor_hidden_dims, action_dim),
    )


def init(key: jax.Array, spec: Spec, config: GCIQLConfig) -> AgentState:
    nets = networks(config, spec.action_dim)
    k_v, k_q, k_a = jax.random.split(key, 3)
    obs, act0 = jnp.zeros((1, spec.obs_dim)), jnp.zeros((1, spec.action_dim))
    params = {
        "value": nets.value.init(k_v, obs, obs),
        "critic": nets.critic.init(k_q, obs, obs, act0),
        "actor": nets.actor.init(k_a, obs, obs),
    }
    return new_state(params, ["critic"], config.lr, config, spec.obs_dim, spec.action_dim)


def loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    cfg, nets = state.config, networks(state.config, state.action_dim)
    obs, goals, actions = batch["observations"], batch["value_goals"], batch["actions"]
    # V: expectile regression towards min of the target twin Q.
    q_target = nets.critic.apply(state.target_params["critic"], obs, goals, actions).min(0)
    v = nets.value.apply(params["value"], obs, goals)[0]
    value_loss = expectile_loss(q_target - v, q_target - v, cfg.expectile).mean()
    # Q: one-step TD towards r + gamma * V(s', g).
    next_v = jax.lax.stop_gradient(nets.value.apply(params["value"], batch["next_observations"], goals)[0])
    q_backup = batch["rewards"] + cfg.discount * batch["masks"] * next_v
    q = nets.critic.apply(params["critic"], obs, goals, actions)
    critic_loss = jnp.square(q - q_backup).sum(0).mean()
    # Actor: AWR with A = Q(s, a, g) - V(s, g) on the actor's goals.
    sg = jax.lax.stop_gradient
    g_actor = batch["actor_goals"]
    adv = sg(
        nets.critic.apply(params["critic"], obs, g_actor, actions).min(0)
        - nets.value.apply(params["value"], obs, g_actor)[0]
    )
    mean = nets.actor.apply(params["actor"], obs, g_actor)
    actor_loss = -(awr_weights(adv, cfg.alpha) * gaussian_log_prob(mean, actions)).mean()
    total = value_loss + critic_loss + actor_loss
    return total, {
        "value_loss": value_loss,
        "critic_loss": critic_loss,
        "actor_loss": actor_loss,
        "v_mean": v.mean(),
        "adv_mean": adv.mean(),
        "bc_mse": jnp.square(mean - actions).mean(),
    }


def update(state: AgentState, batch: dict) -> tuple[AgentState, dict]:
    grads, metrics = jax.grad(loss, has_aux=True)(state.params, state, batch)
    return apply_gradients(state, grads, state.config.lr, ["critic"], state.config.tau), metrics


def act(state: AgentState, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: float) -> jax.Array:
    mean = networks(state.config, state.action_dim).actor.apply(state.params["actor"], obs, goal)
    return jnp.clip(gaussian_sample(key, mean, temperature), -1.0, 1.0)


def sample(key: jax.Array, tables: Tables, config: GCIQLConfig) -> dict:
    k_idx, k_value, k_actor = jax.random.split(key, 3)
    idx = sample_indices(k_idx, tables, config.batch_size)
    cfg = config.sampling()
    return {**value_batch(k_value, idx, tables, cfg), "actor_goals": actor_goals(k_actor, idx, tables, cfg)}


def profiles(paper: GCIQLConfig) -> dict[str, GCIQLConfig]:
    return {
        "paper": paper,
        "cpu": dataclasses.replace(paper, batch_size=128, value_hidden_dims=(256, 256)),
        "smoke": dataclasses.replace(paper, batch_size=64, value_hidden_dims=(32, 32), actor_hidden_dims=(32, 32)),
    }


GCIQL = Algorithm(
    name="gciql",
    display_name="GC-IQL",
    description="GC-IQL: goal-conditioned IQL with expectile V, twin Q and an AWR actor",
    configs=profiles(GCIQLConfig()),
    init=init,
    update=update,
    act=act,
    sample=sample,
)
