"""Test plugins that each break one assumption of the plugin contract (tests/test_plugin_contract.py)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import jax.numpy as jnp
import numpy as np

from algorithms import gcbc
from harness.plugin import Algorithm

GOOD: dict[str, Any] = dict(
    name="broken",
    description="test plugin breaking the contract",
    configs=gcbc.GCBC.configs,
    init=gcbc.init,
    update=gcbc.update,
    act=gcbc.act,
    sample=gcbc.sample,
)


@dataclass
class MutableConfig:
    batch_size: int = 8


@dataclass(frozen=True)
class ListConfig:
    hidden_dims: list[int] = field(default_factory=lambda: [8, 8])


def update_without_batch(state):  # noqa: ANN001, ANN201
    return state, {}


# Algorithm arguments breaking an assumption checked at construction -> the end of the one-line error.
BROKEN_AT_CONSTRUCTION: dict[str, tuple[dict[str, Any], str]] = {
    "missing sample": ({**GOOD, "sample": None}, "sample is missing (required: init, update, act, sample)"),
    "act not callable": (
        {**GOOD, "act": "gcbc.act"},
        "act must be a callable (state, obs, goal, key, temperature), not str",
    ),
    "update without batch": (
        {**GOOD, "update": update_without_batch},
        "update must take 2 positional arguments (state, batch)",
    ),
    "act_step alone": (
        {**GOOD, "act_step": lambda s, m, o, g, k, t: (o, m, {})},
        "act_init and act_step come together (one of them is None)",
    ),
    "no profile": ({**GOOD, "configs": {}}, "configs names no profile"),
    "dict config": (
        {**GOOD, "configs": {"cpu": {"batch_size": 8}}},
        "configs['cpu'] (dict) must be a dataclass instance",
    ),
    "mutable config": (
        {**GOOD, "configs": {"cpu": MutableConfig()}},
        "configs['cpu'] (MutableConfig) must be a frozen dataclass: @dataclass(frozen=True)",
    ),
    "list in config": (
        {**GOOD, "configs": {"cpu": ListConfig()}},
        "configs['cpu'] (ListConfig) must be hashable (tuples, not lists): unhashable type: 'list'",
    ),
}


def init_without_params(key, spec, config):  # noqa: ANN001, ANN201
    return {"weights": jnp.zeros((spec.obs_dim, spec.action_dim))}


NO_PARAMS = Algorithm(**{**GOOD, "name": "no-params", "init": init_without_params})


def host_sample(key, tables, config):  # noqa: ANN001, ANN201
    """numpy on the key: fine on the host, but JAX traces `sample` even for a jax=False plugin."""
    idx = np.random.default_rng(np.asarray(key)).integers(0, len(tables["observations"]), config.batch_size)
    return {"observations": tables["observations"][idx]}


HOST_SAMPLE = Algorithm(**{**GOOD, "name": "host-sample", "sample": host_sample, "jax": False})
