"""A test plugin whose loss becomes NaN at a chosen step (registered through HARNESS_PLUGINS)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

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
    init=gcbc.init, update=update, act=gcbc.act, sample=gcbc.sample,
)
