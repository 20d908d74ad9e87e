"""The ant locomotion expert that walks OGBench-protocol antmaze data: the shipped actor and its policy.

OGBench makes its antmaze datasets by letting a directional ant controller follow a BFS oracle through
the maze (suites/locomaze.py); the controller is a SAC actor trained on `online-ant-xy-v0` (the
trainer: datagen/ant_expert_sac.py, run by `harness data expert ant`). Its observation is the ant's
27 proprioceptive dims (no xy) followed by a unit direction; its action the 8 joint torques.

Only the actor ships (`suites/data/ant_expert.npz`, with `ant_expert.json` beside it: the command,
seed, git revision, settings and evaluation figures). `ExpertPolicy` runs it deterministically (the
tanh of the mean, OGBench's `temperature=0`), as OGBench's data generator does.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from importlib.resources import files
from pathlib import Path
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
from flax.traverse_util import unflatten_dict

from harness.errors import HarnessError
from harness.nn import MLP, default_init
from harness.paths import damaged, object_problem, read_json, reading_problem

ACTION_DIM = 8


def ant_expert_path() -> Path:
    """The expert generation uses: $HARNESS_ANT_EXPERT if set (your own, or a test's), else the shipped one."""
    override = os.environ.get("HARNESS_ANT_EXPERT")
    return Path(override) if override else Path(str(files("suites").joinpath("data/ant_expert.npz")))


@dataclass(frozen=True)
class ActorConfig:
    """The actor's architecture (OGBench's impls/agents/sac.py): the fields of the trainer's settings that
    running it needs, under the names its card records them."""

    hidden_dims: tuple[int, ...] = (256, 256)
    log_std_min: float = -5.0
    log_std_max: float = 2.0
    actor_fc_scale: float = 0.01

    @classmethod
    def from_card(cls, config: Mapping[str, Any]) -> ActorConfig:
        """The actor's fields of a card's `config` (JSON lists back to tuples); defaults where it has none."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in config.items() if k in names})


class Actor(nn.Module):
    """pi(a|s): an MLP (final activation on), a mean head and a state-dependent log-std head."""

    hidden_dims: Sequence[int]
    action_dim: int
    log_std_min: float
    log_std_max: float
    fc_scale: float

    @nn.compact
    def __call__(self, observations: jax.Array) -> tuple[jax.Array, jax.Array]:
        h = MLP(self.hidden_dims, activate_final=True)(observations)
        mean = nn.Dense(self.action_dim, kernel_init=default_init(self.fc_scale))(h)
        log_std = nn.Dense(self.action_dim, kernel_init=default_init(self.fc_scale))(h)
        return mean, jnp.clip(log_std, self.log_std_min, self.log_std_max)


def actor_network(cfg: ActorConfig) -> Actor:
    return Actor(cfg.hidden_dims, ACTION_DIM, cfg.log_std_min, cfg.log_std_max, cfg.actor_fc_scale)


def deterministic_actor(cfg: ActorConfig) -> Callable[[dict[str, Any], jax.Array], jax.Array]:
    """tanh(mean): OGBench's `sample_actions(temperature=0)`."""
    actor = actor_network(cfg)
    return jax.jit(lambda params, obs: jnp.tanh(actor.apply({"params": params}, obs)[0]))


def load_expert(path: Path | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
    """(actor params, card) of the shipped expert (or of `path`)."""
    path = path or ant_expert_path()
    if not path.is_file():
        raise HarnessError(
            f"no ant expert at {path}; run `harness data expert ant` to train one (its cost: reports/antmaze-expert.md)"
        )
    fix = "restore the shipped one (`git checkout suites/data/ant_expert.*`) or retrain it: `harness data expert ant`"
    try:
        with np.load(path) as z:
            params = unflatten_dict({k: jnp.asarray(z[k]) for k in z.files}, sep="/")
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise damaged(path, "ant expert", reading_problem(exc), fix) from exc
    if not params:
        raise damaged(path, "ant expert", "no arrays", fix)
    card_path = path.with_suffix(".json")
    card = read_json(card_path, "ant expert card", fix, lambda c: object_problem(c, [])) if card_path.is_file() else {}
    return params, card


class ExpertPolicy:
    """The expert as a batched, deterministic controller: actions for (proprioception without xy, direction)."""

    def __init__(self, path: Path | None = None) -> None:
        self.params, self.card = load_expert(path)
        self.config = ActorConfig.from_card(self.card.get("config", {}))
        self._act = deterministic_actor(self.config)

    @classmethod
    def of(cls, params: dict[str, Any], cfg: ActorConfig) -> ExpertPolicy:
        """A policy from in-memory actor params (a training snapshot), without a file."""
        policy = cls.__new__(cls)
        policy.params, policy.card, policy.config = params, {"config": asdict(cfg)}, cfg
        policy._act = deterministic_actor(cfg)
        return policy

    def __call__(self, proprioception: np.ndarray, direction: np.ndarray) -> np.ndarray:
        obs = np.concatenate([proprioception, direction], -1).astype(np.float32)
        return np.asarray(self._act(self.params, obs))
