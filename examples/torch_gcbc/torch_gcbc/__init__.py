"""A complete third-party algorithm plugin written in PyTorch (no JAX): goal-conditioned BC.

Installing this package (`pip install ./examples/torch_gcbc`) registers `torch-gcbc` through the
`harness.algorithms` entry point; the harness then lists, trains and evaluates it like a built-in.
Because `jax=False`, the engine calls `update` once per batch with numpy arrays and never jits.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from harness.data.samplers import GoalSampling, actor_goals, sample_indices
from harness.plugin import Algorithm, Spec


@dataclass(frozen=True)
class TorchGCBCConfig:
    lr: float = 3e-4
    batch_size: int = 256
    hidden: int = 256


def init(key: Any, spec: Spec, config: TorchGCBCConfig) -> dict[str, Any]:
    torch.manual_seed(int(np.asarray(key).sum()) % (2**31))
    model = nn.Sequential(
        nn.Linear(2 * spec.obs_dim, config.hidden),
        nn.GELU(),
        nn.Linear(config.hidden, config.hidden),
        nn.GELU(),
        nn.Linear(config.hidden, spec.action_dim),
    )
    return {"model": model, "opt": torch.optim.Adam(model.parameters(), lr=config.lr)}


def update(state: dict[str, Any], batch: dict[str, np.ndarray]) -> tuple[dict[str, Any], dict[str, float]]:
    inputs = torch.as_tensor(np.concatenate([batch["observations"], batch["actor_goals"]], -1))
    loss = ((state["model"](inputs) - torch.tensor(batch["actions"])) ** 2).sum(-1).mean()
    state["opt"].zero_grad()
    loss.backward()
    state["opt"].step()
    return state, {"bc_loss": float(loss.detach())}


def act(state: dict[str, Any], obs: np.ndarray, goal: np.ndarray, key: Any, temperature: float) -> np.ndarray:
    with torch.no_grad():
        out = state["model"](torch.as_tensor(np.concatenate([obs, goal], -1), dtype=torch.float32))
    return np.clip(out.numpy(), -1.0, 1.0)


def sample(key: Any, tables: Any, config: TorchGCBCConfig) -> dict[str, Any]:
    """Reuse the harness's goal relabelling (uniform future state of the same trajectory)."""
    import jax

    k_idx, k_goal = jax.random.split(key)
    idx = sample_indices(k_idx, tables, config.batch_size)
    return {
        "observations": tables["observations"][idx],
        "actions": tables["actions"][idx],
        "actor_goals": actor_goals(k_goal, idx, tables, GoalSampling()),
    }


TORCH_GCBC = Algorithm(
    name="torch-gcbc",
    description="Example plugin: goal-conditioned BC in PyTorch (examples/torch_gcbc)",
    configs={
        "paper": TorchGCBCConfig(batch_size=1024),
        "cpu": TorchGCBCConfig(),
        "smoke": dataclasses.replace(TorchGCBCConfig(), batch_size=64, hidden=32),
    },
    init=init,
    update=update,
    act=act,
    sample=sample,
    jax=False,
)
