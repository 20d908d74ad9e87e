"""Networks, losses and the Gaussian action head shared by the JAX plugins (HIQL code-base style)."""

from __future__ import annotations

from collections.abc import Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp
import optax
from flax import struct

from harness.nn import MLP, default_init

LOG_2PI = 1.8378770351409912  # log(2 pi) as float32 jnp.log gives it (a literal: no JAX work at import)
AWR_WEIGHT_CLIP = 100.0  # HIQL / OGBench clip exp(beta * A) at 100


class GoalRepresentation(nn.Module):
    """phi(s, g): an MLP on [s, g] whose output is length-normalised to norm sqrt(rep_dim) (HIQL)."""

    hidden_dims: Sequence[int]
    rep_dim: int
    layer_norm: bool = True

    @nn.compact
    def __call__(self, observations: jax.Array, goals: jax.Array) -> jax.Array:
        rep = MLP((*self.hidden_dims, self.rep_dim), layer_norm=self.layer_norm)(
            jnp.concatenate([observations, goals], axis=-1)
        )
        return length_normalize(rep)


def length_normalize(x: jax.Array) -> jax.Array:
    """x scaled to norm sqrt(dim), exactly as OGBench's LengthNormalize (no epsilon)."""
    return x / jnp.linalg.norm(x, axis=-1, keepdims=True) * jnp.sqrt(x.shape[-1])


class GoalValue(nn.Module):
    """An ensemble of goal-conditioned values V(s, g) -> (ensemble, batch).

    With `rep_dim`, the goal enters through phi(s, g) (HIQL's `concat` representation): the value
    reads [s, phi(s, g)]. `extra_input` appends e.g. an action for Q(s, a, g).
    """

    hidden_dims: Sequence[int]
    ensemble: int = 2
    layer_norm: bool = True
    rep_dim: int | None = None

    def setup(self) -> None:
        if self.rep_dim is not None:
            self.goal_rep = GoalRepresentation(self.hidden_dims, self.rep_dim, self.layer_norm)
        heads = nn.vmap(
            MLP,
            variable_axes={"params": 0},
            split_rngs={"params": True},
            in_axes=None,
            out_axes=0,
            axis_size=self.ensemble,
        )
        self.heads = heads((*self.hidden_dims, 1), layer_norm=self.layer_norm)

    def representation(self, observations: jax.Array, goals: jax.Array) -> jax.Array:
        return self.goal_rep(observations, goals) if self.rep_dim is not None else goals

    def __call__(self, observations: jax.Array, goals: jax.Array, extra_input: jax.Array | None = None) -> jax.Array:
        inputs = [observations, self.representation(observations, goals)]
        if extra_input is not None:
            inputs.append(extra_input)
        return self.heads(jnp.concatenate(inputs, axis=-1))[..., 0]


class GaussianHead(nn.Module):
    """Mean of a Gaussian policy pi(x | s, g) with constant unit std (HIQL's const_std)."""

    hidden_dims: Sequence[int]
    out_dim: int

    @nn.compact
    def __call__(self, observations: jax.Array, goals: jax.Array) -> jax.Array:
        h = MLP(self.hidden_dims, activate_final=True)(jnp.concatenate([observations, goals], axis=-1))
        return nn.Dense(self.out_dim, kernel_init=default_init(1e-2))(h)


def gaussian_log_prob(mean: jax.Array, x: jax.Array) -> jax.Array:
    """log N(x; mean, I), summed over the last axis."""
    return -0.5 * jnp.sum(jnp.square(x - mean) + LOG_2PI, axis=-1)


def gaussian_sample(key: jax.Array, mean: jax.Array, temperature: jax.Array | float) -> jax.Array:
    """Sample N(mean, temperature^2 I); temperature 0 gives the mean (evaluation)."""
    return mean + temperature * jax.random.normal(key, mean.shape)


def expectile_loss(adv: jax.Array, diff: jax.Array, expectile: float) -> jax.Array:
    """|tau - 1(adv < 0)| * diff^2 (IQL's asymmetric L2)."""
    weight = jnp.where(adv >= 0, expectile, 1.0 - expectile)
    return weight * jnp.square(diff)


def awr_weights(adv: jax.Array, temperature: float | jax.Array) -> jax.Array:
    """exp(beta * A), clipped at 100 as in HIQL (beta = 0 gives behaviour cloning)."""
    return jnp.minimum(jnp.exp(adv * temperature), AWR_WEIGHT_CLIP)


def polyak(target: dict, online: dict, tau: float) -> dict:
    return jax.tree.map(lambda t, o: t * (1.0 - tau) + o * tau, target, online)


def target_part(module_params: dict) -> dict:
    """What a target network keeps of a module: everything but the goal representation phi.

    OGBench's target value has no phi of its own: it reads the online phi (`target_value` reuses
    `goal_rep` in impls/agents/hiql.py), so only the value heads are Polyak-averaged."""
    return {"params": {k: v for k, v in module_params["params"].items() if k != "goal_rep"}}


def with_online_phi(target: dict, online: dict) -> dict:
    """The target network's parameters with the online phi (under stop-gradient) put back in, as OGBench's."""
    if "goal_rep" not in online["params"]:
        return target
    return {"params": {**target["params"], "goal_rep": jax.lax.stop_gradient(online["params"]["goal_rep"])}}


@struct.dataclass
class AgentState:
    """Parameters, target parameters and optimiser state of a JAX plugin; `config` is static."""

    params: dict
    target_params: dict
    opt_state: optax.OptState
    step: jax.Array
    config: object = struct.field(pytree_node=False)
    obs_dim: int = struct.field(pytree_node=False)
    action_dim: int = struct.field(pytree_node=False)
    constants: dict = struct.field(default_factory=dict)  # fixed arrays the plugin acts with (not trained)


def apply_gradients(state: AgentState, grads: dict, lr: float, target_keys: Sequence[str], tau: float) -> AgentState:
    """One Adam step on all parameters; the modules in `target_keys` are Polyak-averaged towards the
    parameters *before* the step, as OGBench's `target_update` reads `self.network.params`."""
    updates, opt_state = optax.adam(lr).update(grads, state.opt_state, state.params)
    params = optax.apply_updates(state.params, updates)
    target = dict(state.target_params)
    for k in target_keys:
        target[k] = polyak(state.target_params[k], target_part(state.params[k]), tau)
    return state.replace(params=params, target_params=target, opt_state=opt_state, step=state.step + 1)


def new_state(
    params: dict,
    target_keys: Sequence[str],
    lr: float,
    config: object,
    obs_dim: int,
    action_dim: int,
    constants: dict | None = None,
) -> AgentState:
    return AgentState(
        params=params,
        target_params={k: jax.tree.map(jnp.copy, target_part(params[k])) for k in target_keys},  # own buffers
        opt_state=optax.adam(lr).init(params),
        step=jnp.zeros((), jnp.int32),
        config=config,
        obs_dim=obs_dim,
        action_dim=action_dim,
        constants=constants or {},
    )
