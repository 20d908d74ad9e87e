"""The algorithm plugin contract.

A plugin is an `Algorithm` value exposed through the entry-point group `harness.algorithms`. Its callables
(typed by the Protocols below; arguments are passed by position):

    init(key, spec, config)                    -> state
    update(state, batch)                       -> (state, metrics)     pure, jittable
    act(state, obs, goal, key, temperature)    -> actions              batched
    sample(key, tables, config)                -> batch                the goal sampling it needs
    prepare(dataset, config)                   -> Prepared (optional)  offline pre-processing

Optional hooks:

    act_init(state, obs, goal)                 -> memory               per-episode policy memory
    act_step(state, memory, obs, goal, key, temperature) -> (actions, memory, targets)
    report_prepared(dataset, prepared, config, out) -> str             figure + summary of `prepare`'s output

`act_init` / `act_step` (always both) give a policy memory across the steps of an episode (e.g. a
decision-level target held until it is reached). Both are batched and pure (jitted like `act`); `memory`
is any pytree with a leading batch axis. `targets` is a dict of named intermediate targets in observation
space, each (batch, obs_dim); `harness rollouts` draws them over time. With the hooks, evaluation uses
`act_step`; without them, `act`. `report_prepared` draws what `prepare` made into `out` and returns a text
summary; `harness data view TASK --algo A` calls it on the output of the same `prepare`, with the same per-task
settings and `--set` overrides, that training uses.

The engine owns jit, lax.scan, vmap over seeds, checkpoints and NaN detection, and assumes:

- `configs[profile]` are frozen, hashable dataclasses (tuples, not lists): a config is a static argument
  of `jax.jit` and a key of the compiled-program cache (harness.train), overrides apply through
  `dataclasses.replace`, and `dataclasses.asdict` records it in the manifest and the prepare cache key.
  A switch is a `Literal[...]`-typed field: its value is checked against the Literal's values (`choice_problem`)
  in every profile when the `Algorithm` is constructed and after every override (`--set`, per-task settings),
  and so is a numeric field whose name says what it is (`RANGES`: `lr`, `batch_size`, `discount`, `expectile`,
  `tau`, or a name ending in `_` and one of them, e.g. `te_expectile`) against the values that mean anything.
  A field added to a config class defaults to what the code did before it: a run dir's cells that started
  without it then resume with it at that default (harness.grid.check_resumable), as they started.
- `sample` is always traced by JAX, also for `jax=False` plugins (harness.train jits it with the config
  static): write it with jax.numpy / jax.random over `tables`, the device arrays of the dataset plus
  `prepare`'s tables.
- For a JAX plugin (`jax=True`), `init` returns a pytree whose `state.params` holds the parameters: the
  NaN/Inf check after each chunk of updates reads `state.params` only. `update` runs inside `lax.scan`
  under `jit`, its metrics a dict of scalars, each checked finite at every update. A seed group calls
  `init` under `vmap` over the keys.
- For `jax=False` (e.g. a PyTorch plugin), `init`, `update` and `act` run on the host: `update` once per
  batch, with numpy batches, its metrics turned into floats; the state is anything.
- Every state is pickled (after `jax.device_get`) into checkpoints.

Each assumption the engine can check is checked where it first applies, as one HarnessError line:
callables and configs (among them the `cpu` and `smoke` profiles every plugin has, `REQUIRED_PROFILES`) when
the `Algorithm` is constructed (so a broken plugin fails to load, naming itself), the state
after `init` (`check_state`), the tracing of `sample` before training (`check_sample`).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

import jax
import numpy as np

from harness.data.dataset import GoalDataset
from harness.data.samplers import Tables
from harness.errors import HarnessError

Batch = Mapping[str, Any]  # name -> array with a leading batch axis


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


class Init(Protocol):
    def __call__(self, key: jax.Array, spec: Spec, config: Any, /) -> Any: ...


class Update(Protocol):
    def __call__(self, state: Any, batch: Batch, /) -> tuple[Any, Mapping[str, Any]]: ...


class Act(Protocol):
    def __call__(self, state: Any, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: float, /) -> Any: ...


class Sample(Protocol):
    def __call__(self, key: jax.Array, tables: Tables, config: Any, /) -> Batch: ...


class Prepare(Protocol):
    def __call__(self, dataset: GoalDataset, config: Any, /) -> Prepared: ...


class ActInit(Protocol):
    def __call__(self, state: Any, obs: jax.Array, goal: jax.Array, /) -> Any: ...


class ActStep(Protocol):
    def __call__(
        self, state: Any, memory: Any, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: float, /
    ) -> tuple[Any, Any, Mapping[str, jax.Array]]: ...


class ReportPrepared(Protocol):
    def __call__(self, dataset: GoalDataset, prepared: Prepared, config: Any, out: Path, /) -> str: ...


@dataclass(frozen=True)
class Algorithm:
    """A plugin: its callables (the Protocols above), a config per profile, and whether the engine may jit it;
    checked against the contract when constructed."""

    name: str
    description: str
    configs: Mapping[str, Any]  # profile -> frozen config dataclass
    init: Init
    update: Update
    act: Act
    sample: Sample
    prepare: Prepare | None = None
    act_init: ActInit | None = None
    act_step: ActStep | None = None
    report_prepared: ReportPrepared | None = None
    jax: bool = True
    display_name: str = ""  # the name tables and figures show (e.g. the paper's); default: `name`
    # The config fields `prepare` reads: cells whose configs agree on them share one `prepare` result
    # (a sweep over a learning rate does not redo RD-HRL's K-Means). None: every field.
    prepare_reads: tuple[str, ...] | None = None
    # The settings families it takes: the suites' per-task settings tables address rows to a family name
    # (e.g. "hierarchical") or to one algorithm's name, and a row reaches this algorithm when it names one of
    # these families or its own name (suites.settings). Declared, so a plugin joins a family by saying so.
    families: tuple[str, ...] = ()
    # The config fields only acting reads (never init, update, sample or prepare): `harness reevaluate` may
    # change them on a trained cell's checkpoints, giving the rows a cell trained with them would give.
    acting_reads: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.display_name:
            object.__setattr__(self, "display_name", self.name)
        problem = _callable_problem(self) or _config_problem(self.configs)
        if problem:
            raise HarnessError(f"algorithm {self.name!r} breaks the plugin contract: {problem}")

    def config(self, profile: str, overrides: Mapping[str, Any] | None = None) -> Any:
        if profile not in self.configs:
            raise HarnessError(f"algorithm {self.name!r} has no profile {profile!r}; valid: {', '.join(self.configs)}")
        return apply_overrides(self.configs[profile], overrides or {}, owner=self.name)

    def acting_config(self, config: Any, fields: Mapping[str, Any]) -> Any:
        """`config` with fields that only acting reads (`acting_reads`) changed, as `--set` would change them;
        any other field is a one-line error (training reads it, so trained parameters cannot stand for it)."""
        other = [f for f in fields if f not in self.acting_reads]
        if other:
            raise HarnessError(
                f"{other[0]!r} is not an acting-only field of {self.name} (those are: "
                f"{', '.join(self.acting_reads) or 'none'}); a field that training reads needs `harness run`"
            )
        return apply_overrides(config, fields, owner=self.name)


# Algorithm's callable fields and the Protocol each follows; required = the fields without a default.
CALLABLES: dict[str, type] = {
    "init": Init,
    "update": Update,
    "act": Act,
    "sample": Sample,
    "prepare": Prepare,
    "act_init": ActInit,
    "act_step": ActStep,
    "report_prepared": ReportPrepared,
}
REQUIRED = tuple(
    f.name for f in dataclasses.fields(Algorithm) if f.name in CALLABLES and f.default is dataclasses.MISSING
)


def _parameters(protocol: type) -> list[str]:
    """The arguments a Protocol's `__call__` takes, without `self`."""
    return list(inspect.signature(protocol.__call__).parameters)[1:]


def _takes(fn: Any, count: int) -> bool:
    """Can `fn` be called with `count` positional arguments? (True where Python cannot tell.)"""
    try:
        inspect.signature(fn).bind(*range(count))
    except TypeError:
        return False
    except ValueError:  # no signature to read (e.g. a C function)
        return True
    return True


def _callable_problem(algo: Algorithm) -> str | None:
    """What is wrong with the plugin's callables, or None: a required one missing, one that is not callable
    or takes other arguments than its Protocol, one of act_init / act_step without the other."""
    for name, protocol in CALLABLES.items():
        fn, params = getattr(algo, name), _parameters(protocol)
        if fn is None and name in REQUIRED:
            return f"{name} is missing (required: {', '.join(REQUIRED)})"
        if fn is None:
            continue
        if not callable(fn):
            return f"{name} must be a callable ({', '.join(params)}), not {type(fn).__name__}"
        if not _takes(fn, len(params)):
            return f"{name} must take {len(params)} positional arguments ({', '.join(params)})"
    if (algo.act_init is None) != (algo.act_step is None):
        return "act_init and act_step come together (one of them is None)"
    return None


# The profiles every plugin has: `cpu` (a grid on a laptop, `harness run`'s default) and `smoke` (the tests').
REQUIRED_PROFILES = ("cpu", "smoke")


def _config_problem(configs: Mapping[str, Any]) -> str | None:
    """What is wrong with the profiles' configs, or None: no profile, a config that is not a frozen,
    hashable dataclass instance, or a missing REQUIRED_PROFILES profile."""
    if not configs:
        return "configs names no profile"
    for profile, config in configs.items():
        what = f"configs[{profile!r}] ({type(config).__name__})"
        if not dataclasses.is_dataclass(config) or isinstance(config, type):
            return f"{what} must be a dataclass instance"
        if not config.__dataclass_params__.frozen:
            return f"{what} must be a frozen dataclass: @dataclass(frozen=True)"
        try:
            hash(config)
        except TypeError as exc:
            return f"{what} must be hashable (tuples, not lists): {exc}"
        problem = value_problem(config)
        if problem:
            return f"{what}: {problem}"
    missing = [p for p in REQUIRED_PROFILES if p not in configs]
    if missing:
        return (
            f"configs has no {' or '.join(missing)} profile (it has {', '.join(configs)}; every plugin needs "
            f"{', '.join(REQUIRED_PROFILES)})"
        )
    return None


def check_state(algo: Algorithm, state: Any) -> Any:
    """`state` as returned by `algo.init`, once checked: a JAX plugin's state has `params` (the NaN check's)."""
    if algo.jax and not hasattr(state, "params"):
        raise HarnessError(
            f"algorithm {algo.name!r} breaks the plugin contract: init returned a {type(state).__name__} without "
            "`params`; a JAX plugin's state holds its parameters as `state.params` (the NaN/Inf check reads them)"
        )
    return state


def check_sample(algo: Algorithm, tables: Tables, config: Any) -> None:
    """Trace `algo.sample` once, abstractly: JAX traces it for every plugin, so code it cannot trace (numpy on
    the key or tables, Python branches on their values) is one HarnessError line here, before training."""
    try:
        jax.eval_shape(lambda key, t: algo.sample(key, t, config), jax.random.PRNGKey(0), tables)
    except (jax.errors.JAXTypeError, jax.errors.JAXIndexError) as exc:
        first = str(exc).strip().splitlines()[0]
        raise HarnessError(
            f"algorithm {algo.name!r} breaks the plugin contract: sample cannot be traced by JAX (it is, even "
            f"with jax=False): {type(exc).__name__}: {first}"
        ) from exc


def choice_problem(config: Any) -> str | None:
    """What is wrong with a config dataclass's `Literal[...]`-typed fields (its switches), or None: the first
    field whose value is not one of its Literal's values, named with the value and the allowed values."""
    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        allowed, value = typing.get_args(hints[f.name]), getattr(config, f.name)
        if typing.get_origin(hints[f.name]) is Literal and value not in allowed:
            *rest, last = map(repr, allowed)
            return f"{f.name} must be {', '.join(rest) + ' or ' if rest else ''}{last}; got {value!r}"
    return None


# Numeric config fields known by their name (the name itself, or its last `_` part: `te_expectile`), and the
# values that mean anything: (low, low allowed, high, high allowed); a None value (a default) is not checked.
RANGES: dict[str, tuple[float, bool, float, bool]] = {
    "lr": (0.0, False, math.inf, False),
    "batch_size": (1, True, math.inf, False),
    "discount": (0.0, False, 1.0, True),
    "expectile": (0.0, False, 1.0, False),
    "tau": (0.0, False, 1.0, True),
}


def range_of(name: str) -> tuple[float, bool, float, bool] | None:
    """The `RANGES` entry a config field's name selects: its whole name, or its ending after an underscore."""
    return next((bounds for key, bounds in RANGES.items() if name == key or name.endswith(f"_{key}")), None)


def interval_text(bounds: tuple[float, bool, float, bool]) -> str:
    """`(0, 1]`-style text of a `RANGES` entry; `> 0` / `>= 1` where it has no upper bound."""
    low, low_in, high, high_in = bounds
    if high == math.inf:
        return f"{'>=' if low_in else '>'} {low:g}"
    return f"in {'[' if low_in else '('}{low:g}, {high:g}{']' if high_in else ')'}"


def range_problem(config: Any) -> str | None:
    """What is wrong with a config dataclass's numeric fields of known meaning (`RANGES`: learning rates, batch
    sizes, discounts, expectiles, tau), or None: the first whose value cannot mean anything, with its range."""
    for f in dataclasses.fields(config):
        bounds, value = range_of(f.name), getattr(config, f.name)
        if bounds is None or isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        low, low_in, high, high_in = bounds
        if not ((value >= low if low_in else value > low) and (value <= high if high_in else value < high)):
            return f"{f.name} must be {interval_text(bounds)}; got {value!r}"
    return None


def value_problem(config: Any) -> str | None:
    """A config's first invalid value (a switch outside its choices, `choice_problem`; a number outside its
    range, `range_problem`), or None."""
    return choice_problem(config) or range_problem(config)


def _coerce(value: Any, annotation: Any, name: str) -> Any:
    """Turn a command-line string (`--set`, a settings row) into the type of the config field `name`: a Literal's
    value it spells; None from "none" / "null" where the field may be None; a bool from "true" / "false" / "1" /
    "0"; a tuple from its elements separated by "x" (`value_hidden_dims=512x512x512`; ":" and spaces separate them
    too), since "," separates a `--set` sweep's values; otherwise the field's type called on the string."""
    if not isinstance(value, str):
        return value
    origin = typing.get_origin(annotation)
    if origin is Literal:  # the allowed value it spells (choice_problem names the allowed values otherwise)
        return next((choice for choice in typing.get_args(annotation) if str(choice) == value), value)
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
    """dataclasses.replace with validation and string coercion; unknown keys, values outside a Literal
    field's choices and numbers outside their range (value_problem) are one-line errors."""
    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = typing.get_type_hints(type(config))
    changes = {}
    for key, value in overrides.items():
        if key not in fields:
            raise HarnessError(f"{owner} has no config field {key!r}; valid: {', '.join(sorted(fields))}")
        changes[key] = _coerce(value, hints[key], key)
    config = dataclasses.replace(config, **changes)
    problem = value_problem(config)
    if problem:
        raise HarnessError(f"{owner}: {problem}")
    return config
