"""The target value follows OGBench's rule (impls/agents/hiql.py, gciql.py): Polyak-averaged from the
parameters *before* the step, and the target V reads the *online* goal representation phi."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from algorithms import hiql
from harness.data.samplers import device_tables
from harness.plugin import Prepared, Spec
from harness.registry import get_algorithm
from harness.train import init_state

TARGETS = {"hiql": ["value"], "gciql": ["critic"], "rdhrl": ["value", "te"]}


def _state_and_batch(name: str, dataset):  # noqa: ANN001, ANN202
    algo = get_algorithm(name)
    config = algo.config("smoke")
    prep = algo.prepare(dataset, config) if algo.prepare is not None else Prepared()
    state, key = init_state(algo, Spec(dataset.obs_dim, dataset.action_dim, prep.info), config, seed=0)
    batch = algo.sample(key, device_tables(dataset, dict(prep.tables)), config)
    return algo, state, batch


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_target_is_averaged_from_the_parameters_before_the_step(name: str, medium_navigate) -> None:  # noqa: ANN001
    algo, state, batch = _state_and_batch(name, medium_navigate)
    # A zero target makes the rule readable by hand: after one step it must be tau * (old online).
    zero = jax.tree.map(jnp.zeros_like, state.target_params)
    state = state.replace(target_params=zero)
    new, _ = algo.update(state, batch)
    tau = state.config.tau
    for k in TARGETS[name]:
        before = state.params[k]["params"]
        after = new.params[k]["params"]
        for part, target in new.target_params[k]["params"].items():
            want = jax.tree.map(lambda p: tau * p, before[part])  # noqa: B023
            moved = jax.tree.map(lambda p, q: np.abs(np.asarray(p - q)).max(), before[part], after[part])  # noqa: B023
            assert max(jax.tree.leaves(moved)) > 0, f"{name}.{k}.{part}: the step did not move the parameters"
            for got, exp in zip(jax.tree.leaves(target), jax.tree.leaves(want)):
                np.testing.assert_allclose(np.asarray(got), np.asarray(exp), rtol=1e-6, atol=1e-12)


def test_target_value_reads_the_online_goal_representation(medium_navigate) -> None:  # noqa: ANN001
    """With the target heads equal to the online heads, the target V *is* the online V, whatever phi
    the online network has moved to; a target that kept its own phi would lag behind it."""
    algo, state, batch = _state_and_batch("hiql", medium_navigate)
    nets = hiql.state_networks(state)
    online = state.params["value"]
    phi = online["params"]["goal_rep"]
    shifted = jax.tree.map(lambda p: p + 0.5 * jax.random.normal(jax.random.PRNGKey(1), p.shape), phi)
    moved = {"params": {**online["params"], "goal_rep": shifted}}
    cfg = state.config
    _, metrics = hiql.value_loss(nets.value, moved, state.target_params["value"], batch, cfg.discount, cfg.expectile)
    next_v = nets.value.apply(moved, batch["next_observations"], batch["value_goals"])
    v_t = nets.value.apply(moved, batch["observations"], batch["value_goals"]).mean(0)
    adv = batch["rewards"] + state.config.discount * batch["masks"] * next_v.min(0) - v_t
    np.testing.assert_allclose(float(metrics["adv_mean"]), float(adv.mean()), rtol=1e-5)
