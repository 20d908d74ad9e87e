"""The plugin contract (harness.plugin): each assumption the engine makes, broken by a test plugin, is one
HarnessError line naming the plugin and the assumption."""

from __future__ import annotations

import dataclasses
import pickle
import re
from dataclasses import dataclass
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from harness.data.samplers import device_tables
from harness.errors import HarnessError
from harness.plugin import Algorithm, Prepared, Spec, apply_overrides, check_state
from harness.registry import algorithms
from harness.train import Trainer, init_state, params_finite
from tests.contract_plugins import BROKEN_AT_CONSTRUCTION, GOOD, HOST_SAMPLE, NO_PARAMS

SPEC = Spec(obs_dim=2, action_dim=2)
TABLES = {name: jnp.zeros((16, 2)) for name in ("observations", "actions", "next_observations")}


def one_line(exc: pytest.ExceptionInfo[HarnessError]) -> str:
    assert "\n" not in str(exc.value)
    return str(exc.value)


@pytest.mark.parametrize("case", sorted(BROKEN_AT_CONSTRUCTION))
def test_a_broken_plugin_fails_at_construction(case: str) -> None:
    kwargs, expected = BROKEN_AT_CONSTRUCTION[case]
    with pytest.raises(HarnessError) as exc:
        Algorithm(**kwargs)
    assert one_line(exc) == f"algorithm 'broken' breaks the plugin contract: {expected}"


def test_a_jax_state_needs_params() -> None:
    expected = re.escape("algorithm 'no-params' breaks the plugin contract: init returned a dict without `params`")
    config = NO_PARAMS.config("smoke")
    for seeds in (0, [0, 1]):  # one seed, and a vmapped seed group
        with pytest.raises(HarnessError, match=expected) as exc:
            init_state(NO_PARAMS, SPEC, config, seeds)
        assert "the NaN/Inf check reads them" in one_line(exc)
    host = dataclasses.replace(NO_PARAMS, jax=False)  # a host plugin's state is anything
    assert check_state(host, {"weights": 0}) == {"weights": 0}


def test_sample_must_trace_even_without_jax() -> None:
    with pytest.raises(HarnessError) as exc:
        Trainer(HOST_SAMPLE, HOST_SAMPLE.config("smoke"), TABLES)
    assert one_line(exc).startswith(
        "algorithm 'host-sample' breaks the plugin contract: sample cannot be traced by JAX (it is, even with "
        "jax=False): TracerArrayConversionError:"
    )


@dataclass(frozen=True)
class SwitchConfig:
    head: Literal["gauss", "softmax"] = "gauss"
    mode: Literal["a", "b", "c"] = "a"
    width: int = 8


def test_a_switch_outside_its_literal_is_one_line() -> None:
    """Every plugin's Literal-typed config fields (its switches) are checked by the engine: in every profile at
    construction and after each override (`--set` strings are coerced to the choice they spell), in one line
    naming the field, the value and the allowed values."""
    config = SwitchConfig()
    assert apply_overrides(config, {"head": "softmax", "mode": "c"}, "switches") == SwitchConfig("softmax", "c")
    with pytest.raises(HarnessError) as exc:
        apply_overrides(config, {"width": "16", "mode": "d"}, "switches")
    assert one_line(exc) == "switches: mode must be 'a', 'b' or 'c'; got 'd'"
    with pytest.raises(HarnessError) as exc:
        Algorithm(**{**GOOD, "configs": {"cpu": config, "smoke": SwitchConfig(head="sigmoid")}})
    assert one_line(exc) == (
        "algorithm 'broken' breaks the plugin contract: configs['smoke'] (SwitchConfig): head must be 'gauss' or "
        "'softmax'; got 'sigmoid'"
    )
    with pytest.raises(HarnessError) as exc:  # a registered plugin's switch, through Algorithm.config (--set)
        algorithms()["rdhrl"].config("smoke", {"ti_head": "categoricl"})
    assert one_line(exc) == "rdhrl: ti_head must be 'absolute', 'residual' or 'categorical'; got 'categoricl'"


_PREPARED: dict[tuple, Prepared] = {}


def _prepared(algo: Algorithm, dataset, config) -> Prepared:  # noqa: ANN001
    """`prepare`'s output, shared by plugins whose configs agree on the fields it reads (the RD-HRL family)."""
    if algo.prepare is None:
        return Prepared()
    reads = algo.prepare_reads or [f.name for f in dataclasses.fields(config)]
    key = (algo.prepare, tuple((f, getattr(config, f)) for f in reads))
    if key not in _PREPARED:
        _PREPARED[key] = algo.prepare(dataset, config)
    return _PREPARED[key]


def _same_shapes(a, b) -> bool:  # noqa: ANN001
    return jax.tree.structure(a) == jax.tree.structure(b) and all(
        (x.shape, x.dtype) == (y.shape, y.dtype) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b))
    )


@pytest.mark.parametrize("name", sorted(algorithms()))
def test_registered_plugins_keep_the_contract(name: str, medium_navigate) -> None:  # noqa: ANN001
    """Every registered plugin, on real (smoke) data, passes the checks the engine makes where each assumption
    first applies (construction, `check_state` after init, `check_sample` before training) and keeps the
    assumptions it cannot check: an update keeps the state's shapes (lax.scan) and returns scalar metrics,
    act is batched, a JAX state inits under vmap (seed groups), every state pickles (checkpoints). The JAX
    update and act are traced abstractly (jax.eval_shape), not compiled: cheap; training itself is tested
    elsewhere (test_rdhrl.py::test_trains_under_the_trainer, test_algorithms.py)."""
    algo = algorithms()[name]
    assert algo.display_name and dataclasses.replace(algo) == algo  # construction's checks hold (rerun)
    ds, config = medium_navigate, algo.config("smoke")
    prepared = _prepared(algo, ds, config)
    spec = Spec(ds.obs_dim, ds.action_dim, prepared.info)
    tables = device_tables(ds, dict(prepared.tables))
    trainer = Trainer(algo, config, tables, chunk=2)  # check_sample: `sample` traces under JAX
    state, key = init_state(algo, spec, config, 0)  # check_state
    obs, goals = ds.observations[:5], ds.observations[-5:]
    if algo.jax:
        batch = jax.eval_shape(lambda k: algo.sample(k, tables, config), key)
        new, metrics = jax.eval_shape(algo.update, state, batch)
        assert _same_shapes(new, state), f"{name}: update changes the state's structure or shapes"
        assert metrics and all(m.shape == () for m in metrics.values()), f"{name}: metrics {metrics}"
        assert params_finite(state, 1) == [True]  # the NaN check reads state.params
        group, keys = jax.eval_shape(lambda: init_state(algo, spec, config, [0, 1]))  # a seed group: vmapped init
        assert keys.shape[0] == 2 and all(x.shape[0] == 2 for x in jax.tree.leaves(group.params))
        if algo.act_step is None:
            actions = jax.eval_shape(algo.act, state, obs, goals, key, 0.0)
        else:
            memory = jax.eval_shape(algo.act_init, state, obs, goals)
            actions, after, targets = jax.eval_shape(algo.act_step, state, memory, obs, goals, key, 0.0)
            assert _same_shapes(after, memory), f"{name}: act_step changes the memory's structure or shapes"
            assert all(t.shape == obs.shape for t in targets.values()), f"{name}: targets {targets}"
        assert actions.shape == (5, ds.action_dim), f"{name}: actions {actions.shape}"
    else:  # a host plugin: a few real updates with numpy batches, float metrics
        state, key, metrics = trainer.run(state, key, 0, 2)
        assert metrics and all(isinstance(v, float) for v in metrics.values()), metrics
        assert np.asarray(algo.act(state, obs, goals, key, 0.0)).shape == (5, ds.action_dim)
    pickle.loads(pickle.dumps(jax.device_get(state)))  # checkpoints pickle the state
    assert algorithms()["gcbc"].display_name == "GCBC" and NO_PARAMS.display_name == "no-params"
