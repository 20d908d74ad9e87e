"""The algorithm plugin contract.

A plugin is an `Algorithm` value exposed through the entry-point group `harness.algorithms`:

    init(key, spec, config)                    -> state
    update(state, batch)                       -> (state, metrics)     pure, jittable
    act(state, obs, goal, key, temperature)    -> actions              batched
    sample(key, tables, config)                -> batch                the goal sampling it needs
    prepare(dataset, config)                   -> Prepared (optional)  offline pre-processing

Optional hooks:

    act_init(state, obs, goal)                 -> memory               per-episode policy memory
    act_step(state, memory, obs, goal, key, temperature) -> (actions, memory, targets)
    report_prepared(dataset, prepared, config, out) -> str             figure + summary of `prepare`'s output

`act_init` / `act_step` give a policy memory across the steps of an episode (e.g. RD-HRL holds its
decision-level target g^TI until it is reached). Both are batched and pure (jitted like `act`);
`memory` is any pytree with a leading batch axis. `targets` is a dict of named intermediate
targets in observation space, each (batch, obs_dim) (RD-HRL: {"g^TI": ...}); `harness rollouts`
draws them over time. With the hooks, evaluation uses `act_step`; without them, `act`.
`report_prepared` draws what `prepare` made into `out` and returns a text summary (RD-HRL: the
transition regions, paper Fig. 4); `harness data regions` calls it on the output of the same
`prepare`, with the same per-task settings and `--set` overrides, that training uses.

`configs[profile]` are frozen dataclasses with the plugin's defaults per profile. The engine owns
jit, lax.scan, vmap over seeds, checkpoints and NaN detection; a plugin with `jax=False` (e.g. a
PyTorch one) gets numpy batches, one `update` per call, and nothing jitted.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset
from harness.errors import HarnessError


@dataclass(frozen=True)
class Spec:
    """What `init` may know about the data: shapes, plus the dataset-derived output of `prepare`."""

    obs_dim: int
    action_dim: int
    prepared: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Prepared:
    """Output of `prepare`: per-transition arrays added to the sampling tables, plus other info."""

    tables: Mapping[str, np.ndarray] = field(default_factory=dict)
    info: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Algorithm:
    name: str
    description: str
    configs: Mapping[str, Any]  # profile -> frozen config dataclass
    init: Callable[..., Any]
    update: Callable[..., Any]
    act: Callable[..., Any]
    sample: Callable[..., Any]
    prepare: Callable[[GoalDataset, Any], Prepared] | None = None
    act_init: Callable[..., Any] | None = None
    act_step: Callable[..., Any] | None = None
    report_prepared: Callable[..., str] | None = None
    jax: bool = True
    display_name: str = ""  # the name tables and figures show (e.g. the paper's); default: `name`

    def __post_init__(self) -> None:
        if not self.display_name:
            object.__setattr__(self, "display_name", self.name)

    def config(self, profile: str, overrides: Mapping[str, Any] | None = None) -> Any:
        if profile not in self.configs:
            raise HarnessError(f"algorithm {self.name!r} has no profile {profile!r}; valid: {', '.join(self.configs)}")
        return apply_overrides(self.configs[profile], overrides or {}, owner=self.name)


def _coerce(value: Any, annotation: Any, name: str) -> Any:
    """Turn a command-line string into the type of the config field."""
    if not isinstance(value, str):
        return value
    origin = typing.get_origin(annotation)
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if value.lower() in ("none", "null") and type(None) in typing.get_args(annotation):
        return None
    if origin in (tuple, list) or annotation in (tuple, list):
        inner = args[0] if args else int
        return tuple(_coerce(v, inner, name) for v in value.replace("x", ":").replace(":", " ").split())
    if args and origin is not None:  # Optional[X] / X | None
        annotation = args[0]
    try:
        if annotation is bool:
            if value.lower() not in ("true", "false", "1", "0"):
                raise ValueError(value)
            return value.lower() in ("true", "1")
        return annotation(value)
    except (TypeError, ValueError) as exc:
        raise HarnessError(f"bad value {value!r} for config field {name!r} (expected {annotation})") from exc


def apply_overrides(config: Any, overrides: Mapping[str, Any], owner: str) -> Any:
    """dataclasses.replace with validation and string coercion; unknown keys are one-line errors."""
    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = typing.get_type_hints(type(config))
    changes = {}
    for key, value in overrides.items():
        if key not in fields:
            raise HarnessError(f"{owner} has no config field {key!r}; valid: {', '.join(sorted(fields))}")
        changes[key] = _coerce(value, hints[key], key)
    return dataclasses.replace(config, **changes)
