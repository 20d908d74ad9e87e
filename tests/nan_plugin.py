"""A test plugin whose loss becomes NaN at a chosen step (registered through HARNESS_PLUGINS)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from algorithms import gcbc
from harness.plugin import Algorithm

NAN_AT_STEP = 150  # 1-based update index whose metrics are NaN


@dataclass(frozen=True)
class NaNConfig(gcbc.GCBCConfig):
    pass


def update(state, batch):  # noqa: ANN001, ANN201
    state, metrics = gcbc.update(state, batch)
    poison = jnp.where(state.step == NAN_AT_STEP, jnp.nan, 0.0)
    return state, {**metrics, "actor_loss": metrics["actor_loss"] + poison}


NAN_AT = Algorithm(
    name="nan-at",
    description="test plugin: GCBC whose loss is NaN at step 150",
    configs={p: NaNConfig(**dataclasses.asdict(c)) for p, c in gcbc.GCBC.configs.items()},
    init=gcbc.init,
    update=update,
    act=gcbc.act,
    sample=gcbc.sample,
)

NAN_SEED = 1  # the one seed of NAN_ONE_SEED whose loss is NaN at NAN_AT_STEP


def init_marking_seed(key, spec, config):  # noqa: ANN001, ANN201
    """gcbc's init, remembering (as a constant) whether `key` is NAN_SEED's init key (see init_state)."""
    marked = jnp.all(key == jax.random.split(jax.random.PRNGKey(NAN_SEED))[0])
    return gcbc.init(key, spec, config).replace(constants={"nan_seed": marked})


def update_one_seed(state, batch):  # noqa: ANN001, ANN201
    state, metrics = gcbc.update(state, batch)
    poison = jnp.where((state.step == NAN_AT_STEP) & state.constants["nan_seed"], jnp.nan, 0.0)
    return state, {**metrics, "actor_loss": metrics["actor_loss"] + poison}


NAN_ONE_SEED = Algorithm(
    name="nan-seed",
    description="test plugin: GCBC whose loss is NaN at step 150 for seed 1 only",
    configs=NAN_AT.configs,
    init=init_marking_seed,
    update=update_one_seed,
    act=gcbc.act,
    sample=gcbc.sample,
)
