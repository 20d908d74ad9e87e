"""The plugin contract (harness.plugin): each assumption the engine makes, broken by a test plugin, is one
HarnessError line naming the plugin and the assumption."""

from __future__ import annotations

import dataclasses
import re

import jax.numpy as jnp
import pytest

from harness.errors import HarnessError
from harness.plugin import Algorithm, Spec, check_state
from harness.registry import algorithms
from harness.train import Trainer, init_state
from tests.contract_plugins import BROKEN_AT_CONSTRUCTION, HOST_SAMPLE, NO_PARAMS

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


def test_registered_plugins_keep_the_contract() -> None:
    assert all(algo.display_name for algo in algorithms().values())  # constructed, so checked
    assert algorithms()["gcbc"].display_name == "GCBC" and NO_PARAMS.display_name == "no-params"
