"""Training (Algorithm 1): the state RD-HRL starts from, its batches and one update of all its parts:
pi^h (Eq. 3 with g := s_z), pi^l (Eq. 4) and V (Eq. 11) as HIQL's, TI (Eq. 10) and TE (Eq. 8)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import hiql
from algorithms.common.networks import AgentState, apply_gradients, new_state
from algorithms.rdhrl.config import RDHRLConfig
from algorithms.rdhrl.te import data_error_batch, data_errors, te_batch, te_loss, te_network, te_values
from algorithms.rdhrl.ti import entries_by_class, ti_batch, ti_loss, ti_network
from harness.data.samplers import Tables, hierarchical_batch
from harness.plugin import Spec


def init(key: jax.Array, spec: Spec, config: RDHRLConfig) -> AgentState:
    """HIQL's parameters plus TE's and TI's, and the constants of `prepare` that TI and acting read."""
    region_states = jnp.asarray(spec.prepared.get("region_states", np.zeros((0, spec.obs_dim))), jnp.float32)
    goal_dims = jnp.asarray(spec.prepared.get("goal_dims", range(spec.obs_dim)), jnp.int32)
    dims = jnp.asarray(spec.prepared.get("cluster_dims", goal_dims), jnp.int32)
    k_hier, k_te, k_ti = jax.random.split(key, 3)
    hier = hiql.networks(config, spec.obs_dim, spec.action_dim)
    params = hiql.init_params(k_hier, hier, spec.obs_dim, spec.action_dim, config)
    obs = jnp.zeros((1, spec.obs_dim))
    params["te"] = te_network(config).init(k_te, obs, obs)
    if config.use_ti:
        params["ti"] = ti_network(config, spec.obs_dim, region_states.shape[0]).init(k_ti, obs, obs)
    entries = jnp.asarray(spec.prepared.get("entry_states", region_states), jnp.float32)
    entry_class = np.asarray(spec.prepared.get("entry_class", np.arange(region_states.shape[0])))
    constants = {
        "region_states": region_states,
        "goal_dims": goal_dims,
        "reach_dims": jnp.asarray(spec.prepared.get("reach_dims", goal_dims), jnp.int32),
        "cluster_dims": dims,
        "cluster_centers": jnp.asarray(spec.prepared.get("cluster_centers", np.zeros((0, len(dims)))), jnp.float32),
        "region_class": jnp.asarray(spec.prepared.get("region_class", np.zeros(0)), jnp.int32),
        "entry_states": entries,
        "entry_features": entries[:, dims],
        "entry_by_class": jnp.asarray(entries_by_class(entry_class, region_states.shape[0])),
    }
    return new_state(params, ["value", "te"], config.lr, config, spec.obs_dim, spec.action_dim, constants=constants)


def sample(key: jax.Array, tables: Tables, config: RDHRLConfig) -> dict:
    """HIQL's batch, TE's (Eq. 8-9), with TI TI's targets and pi^h's pairs for them (Eq. 10, 3), and the rows
    that measure TE and V against the data (their own key, so the training batches do not depend on them)."""
    k_hiql, k_te = jax.random.split(key)
    batch = hierarchical_batch(k_hiql, tables, config.batch_size, config.sampling())
    batch.update(te_batch(k_te, tables, config))
    batch.update(data_error_batch(jax.random.fold_in(key, 1), tables, config))
    if config.use_ti:
        batch.update(ti_batch(batch, tables, config))
    return batch


def rdhrl_loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    cfg, nets = state.config, hiql.state_networks(state)
    if cfg.use_ti:  # Eq. 3 with g := s_z: target s_{min(t+H, z)}, A^h = V(s_{t+H}, s_z) - V(s_t, s_z)
        goals, targets = batch["ti_high_goals"], batch["subgoal_targets"]
        low_adv, high_adv = hiql.advantages(nets.value, params["value"], batch, cfg, goals, targets)
        loss, metrics = hiql.actor_losses(params, nets, batch, cfg, goals, targets, low_adv, high_adv)
        ti, ti_metrics = ti_loss(params, state, batch)
        loss, metrics = loss + ti, {**metrics, **ti_metrics}
    else:  # RD-HRL-TI (App. G.3): HIQL's goals, A^h = TE(s_{t+H}, g) - TE(s_t, g)
        goals, targets = batch["high_actor_goals"], batch["high_actor_targets"]
        b = goals.shape[0]
        v = te_values(
            cfg, jax.lax.stop_gradient(params["te"]), *hiql.pairs((targets, goals), (batch["observations"], goals))
        )
        low_adv, _ = hiql.advantages(nets.value, params["value"], batch, cfg, goals, targets)
        loss, metrics = hiql.actor_losses(params, nets, batch, cfg, goals, targets, low_adv, v[:b] - v[b:])
    if cfg.train_value:  # Eq. 11
        v_loss, v_metrics = hiql.value_loss(
            nets.value, params["value"], state.target_params["value"], batch, cfg.discount, cfg.expectile
        )
        loss, metrics = loss + v_loss, {**metrics, **v_metrics}
    te, te_metrics = te_loss(params["te"], state.target_params["te"], batch, cfg)
    return loss + te, {**metrics, **te_metrics}


def update(state: AgentState, batch: dict) -> tuple[AgentState, dict]:
    """One gradient step of every part; the metrics add TE's and V's error against the data (before the step)."""
    grads, metrics = jax.grad(rdhrl_loss, has_aux=True)(state.params, state, batch)
    metrics = {**metrics, **data_errors(state, batch)}
    return apply_gradients(state, grads, state.config.lr, ["value", "te"], state.config.tau), metrics
