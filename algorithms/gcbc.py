"""GCBC: goal-conditioned behaviour cloning, pi(a | s, g) with g a future state of the same trajectory."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache

import jax
import jax.numpy as jnp

from algorithms.common.networks import (
    AgentState,
    GaussianHead,
    apply_gradients,
    gaussian_log_prob,
    gaussian_sample,
    new_state,
)
from harness.data.samplers import GoalSampling, Tables, actor_goals, sample_indices
from harness.plugin import Algorithm, Spec


@dataclass(frozen=True)
class GCBCConfig:
    """GCBC's settings (names in the comments: OGBench's `impls/agents/gcbc.py` get_config). No suite's settings
    rows change them: every task runs these (the cpu profile a smaller batch; reports/configs.md)."""

    lr: float = 3e-4  # Adam learning rate (OGBench `lr`)
    batch_size: int = 1024  # transitions per update (OGBench `batch_size`)
    actor_hidden_dims: tuple[int, ...] = (256, 256)  # pi's MLP (HIQL's and RD-HRL's policy MLP; OGBench: 512 x 3)
    discount: float = 0.99  # gamma of geometric goal sampling, which GCBC does not use (its goals are uniform future)

    def sampling(self) -> GoalSampling:
        return GoalSampling(discount=self.discount)


@cache
def network(cfg: GCBCConfig, action_dim: int) -> GaussianHead:
    return GaussianHead(cfg.actor_hidden_dims, action_dim)


def init(key: jax.Array, spec: Spec, config: GCBCConfig) -> AgentState:
    obs = jnp.zeros((1, spec.obs_dim))
    params = {"actor": network(config, spec.action_dim).init(key, obs, obs)}
    return new_state(params, [], config.lr, config, spec.obs_dim, spec.action_dim)


def loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    mean = network(state.config, state.action_dim).apply(params["actor"], batch["observations"], batch["actor_goals"])
    nll = -gaussian_log_prob(mean, batch["actions"]).mean()
    return nll, {"actor_loss": nll, "bc_mse": jnp.square(mean - batch["actions"]).mean()}


def update(state: AgentState, batch: dict) -> tuple[AgentState, dict]:
    grads, metrics = jax.grad(loss, has_aux=True)(state.params, state, batch)
    return apply_gradients(state, grads, state.config.lr, [], 0.0), metrics


def act(state: AgentState, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: float) -> jax.Array:
    mean = network(state.config, state.action_dim).apply(state.params["actor"], obs, goal)
    return jnp.clip(gaussian_sample(key, mean, temperature), -1.0, 1.0)


def sample(key: jax.Array, tables: Tables, config: GCBCConfig) -> dict:
    k_idx, k_goal = jax.random.split(key)
    idx = sample_indices(k_idx, tables, config.batch_size)
    return {
        "observations": tables["observations"][idx],
        "actions": tables["actions"][idx],
        "actor_goals": actor_goals(k_goal, idx, tables, config.sampling()),
    }


def profiles(paper: GCBCConfig) -> dict[str, GCBCConfig]:
    return {
        "paper": paper,
        "cpu": dataclasses.replace(paper, batch_size=128),
        "smoke": dataclasses.replace(paper, batch_size=64, actor_hidden_dims=(32, 32)),
    }


GCBC = Algorithm(
    name="gcbc",
    display_name="GCBC",
    description="GCBC: goal-conditioned behaviour cloning with future-state relabelling",
    configs=profiles(GCBCConfig()),
    init=init,
    update=update,
    act=act,
    sample=sample,
)
