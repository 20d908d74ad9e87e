"""The hierarchical family: HIQL (Park et al., 2023) and HGCBC, one code path, two configs.

HIQL: a goal-conditioned value V(s, g) learned with IQL's expectile loss (Eq. 11 of the RD-HRL
paper), a high-level policy pi^h(phi(s, s_{t+H}) | s, g) trained with AWR on
A^h = V(s_{t+H}, g) - V(s_t, g) (Eq. 3) and a low-level policy pi^l(a | s, phi(s, s_{t+H})) trained
with AWR on A^l = V(s_{t+1}, s_{t+H}) - V(s_t, s_{t+H}) (Eq. 4). phi is the value's goal
representation (dim 10, concatenation type), length-normalised.
HGCBC: the same hierarchy without a value (AWR temperatures 0 = behaviour cloning), the high
level predicting the raw state s_{t+H}.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache

import jax
import jax.numpy as jnp

from algorithms.common.networks import (
    AgentState,
    GaussianHead,
    GoalValue,
    apply_gradients,
    awr_weights,
    expectile_loss,
    gaussian_log_prob,
    gaussian_sample,
    length_normalize,
    new_state,
    with_online_phi,
)
from harness.data.samplers import GoalSampling, Tables, hierarchical_batch
from harness.plugin import Algorithm, Spec


@dataclass(frozen=True)
class HierarchicalConfig:
    """HIQL's and HGCBC's settings (and RD-HRL's, which extends them). Names in the comments: HIQL's code
    (Park et al., 2023, its main.py flags), OGBench's `impls/agents/hiql.py` get_config, RD-HRL's Table 4.

    The code defaults are HIQL's published D4RL antmaze ones (beta = 1 at both levels, H = 25, high-level goals
    random w.p. 0.3, gamma = 0.99). The suites' settings rows (family "hierarchical" / "hierarchical-awr",
    suites/*.py; reports/configs.md lists every cell's result) change them where another protocol runs:
    OGBench's on its protocol's tasks (pointmaze, antmaze-*-{navigate,stitch}, manipspace: low_alpha = high_alpha
    = 3; high_p_randomgoal 0 on navigate and manipspace, 0.5 on stitch; discount 0.995 on the giant mazes and
    antmaze-ultra-*-{navigate,stitch}; waysteps 10 on manipspace), and HIQL's H = 50 on every antmaze-ultra-*.
    The D4RL antmaze medium/large tasks (and their -gen twins), kitchen, CALVIN and the ogbench suite run the code
    defaults.
    """

    lr: float = 3e-4  # Adam learning rate (Table 4; OGBench `lr`)
    batch_size: int = 1024  # transitions per update (Table 4; HIQL / OGBench `batch_size`)
    value_hidden_dims: tuple[int, ...] = (512, 512, 512)  # V's and phi's MLP (Table 4; OGBench's name)
    actor_hidden_dims: tuple[int, ...] = (256, 256)  # pi^h's and pi^l's MLP (Table 4's policy MLP; OGBench: 512 x 3)
    layer_norm: bool = True  # LayerNorm in V's and phi's MLP (HIQL `use_layer_norm`, OGBench `layer_norm`)
    discount: float = 0.99  # gamma (Table 4's value discount; OGBench `discount`)
    tau: float = 0.005  # target-network Polyak rate (Table 4's target network decay rate; OGBench `tau`)
    expectile: float = 0.7  # IQL expectile tau of V's loss, Eq. 11 (HIQL `pretrain_expectile`, OGBench `expectile`)
    low_alpha: float = 1.0  # AWR temperature beta of pi^l, Eq. 4 (HIQL `temperature`, OGBench `low_alpha`)
    high_alpha: float = 1.0  # AWR temperature beta of pi^h, Eq. 3 (HIQL `high_temperature`, OGBench `high_alpha`)
    rep_dim: int | None = 10  # dim of phi, the goal representation (HIQL/OGBench `rep_dim`); None: pi^h predicts states
    waysteps: int = 25  # H, the steps to pi^h's subgoal s_{t+H} (HIQL `way_steps`, OGBench `subgoal_steps`)
    train_value: bool = True  # False = HGCBC (no value; pure hierarchical BC); no counterpart elsewhere
    value_p_curgoal: float = 0.2  # P(V's goal = s_t) (HIQL `p_currgoal`, OGBench `value_p_curgoal`)
    value_p_trajgoal: float = 0.5  # P(V's goal = a geometric future state) (HIQL `p_trajgoal`; OGBench's name)
    value_p_randomgoal: float = 0.3  # P(V's goal = a random dataset state) (HIQL `p_randomgoal`; OGBench's name)
    high_p_randomgoal: float = 0.3  # P(pi^h's goal is a random state) (HIQL's name; OGBench `actor_p_randomgoal`)

    def sampling(self) -> GoalSampling:
        return GoalSampling(
            value_p_curgoal=self.value_p_curgoal,
            value_p_trajgoal=self.value_p_trajgoal,
            value_p_randomgoal=self.value_p_randomgoal,
            high_p_randomgoal=self.high_p_randomgoal,
            discount=self.discount,
            waysteps=self.waysteps,
        )


def profiles(paper: HierarchicalConfig) -> dict[str, HierarchicalConfig]:
    """paper: HIQL's published settings; cpu: 2x256 nets, batch 128 (see suites for the budget); smoke: tiny."""
    return {
        "paper": paper,
        "cpu": dataclasses.replace(paper, batch_size=128, value_hidden_dims=(256, 256)),
        "smoke": dataclasses.replace(paper, batch_size=64, value_hidden_dims=(32, 32), actor_hidden_dims=(32, 32)),
    }


@dataclass(frozen=True)
class HierarchicalNets:
    value: GoalValue
    high_actor: GaussianHead
    low_actor: GaussianHead


@cache
def networks(cfg: HierarchicalConfig, obs_dim: int, action_dim: int) -> HierarchicalNets:
    high_out = cfg.rep_dim if cfg.rep_dim is not None else obs_dim
    return HierarchicalNets(
        value=GoalValue(cfg.value_hidden_dims, ensemble=2, layer_norm=cfg.layer_norm, rep_dim=cfg.rep_dim),
        high_actor=GaussianHead(cfg.actor_hidden_dims, high_out),
        low_actor=GaussianHead(cfg.actor_hidden_dims, action_dim),
    )


def init_params(key: jax.Array, nets: HierarchicalNets, obs_dim: int, action_dim: int, cfg: HierarchicalConfig) -> dict:
    k_v, k_h, k_l = jax.random.split(key, 3)
    obs = jnp.zeros((1, obs_dim))
    low_goal = jnp.zeros((1, cfg.rep_dim if cfg.rep_dim is not None else obs_dim))
    return {
        "value": nets.value.init(k_v, obs, obs),
        "high_actor": nets.high_actor.init(k_h, obs, obs),
        "low_actor": nets.low_actor.init(k_l, obs, low_goal),
    }


def init(key: jax.Array, spec: Spec, config: HierarchicalConfig) -> AgentState:
    nets = networks(config, spec.obs_dim, spec.action_dim)
    params = init_params(key, nets, spec.obs_dim, spec.action_dim, config)
    return new_state(params, ["value"], config.lr, config, spec.obs_dim, spec.action_dim)


def state_networks(state: AgentState) -> HierarchicalNets:
    return networks(state.config, state.obs_dim, state.action_dim)


def pairs(*xs: tuple[jax.Array, jax.Array]) -> tuple[jax.Array, jax.Array]:
    """Stack several (observations, goals) sets into one batch for a single network call."""
    return jnp.concatenate([o for o, _ in xs]), jnp.concatenate([g for _, g in xs])


def value_loss(
    value: GoalValue, value_params: dict, target_params: dict, batch: dict, discount: float, expectile: float
) -> tuple[jax.Array, dict]:
    """Eq. (11) for the twin `value` network (HIQL's V; RD-HRL's TE on its own batch): IQL's expectile loss and
    the min/mean of the twin target. The target value is OGBench's: Polyak-averaged heads on the online phi
    (stop-gradient)."""
    b = batch["observations"].shape[0]
    goals = batch["value_goals"]
    obs, goals = pairs((batch["next_observations"], goals), (batch["observations"], goals))
    target = with_online_phi(target_params, value_params)
    target_v = value.apply(target, obs, goals)  # one call for both target evaluations
    next_v1_t, next_v2_t = target_v[0, :b], target_v[1, :b]  # V_target(s', g), each head
    v_t = target_v[:, b:].mean(0)  # V_target(s, g), the heads' mean
    discount_mask = discount * batch["masks"]
    q = batch["rewards"] + discount_mask * jnp.minimum(next_v1_t, next_v2_t)
    adv = q - v_t
    v1, v2 = value.apply(value_params, batch["observations"], batch["value_goals"])
    q1 = batch["rewards"] + discount_mask * next_v1_t
    loss1 = expectile_loss(adv, q1 - v1, expectile).mean()
    q2 = batch["rewards"] + discount_mask * next_v2_t
    loss2 = expectile_loss(adv, q2 - v2, expectile).mean()
    return loss1 + loss2, {"value_loss": loss1 + loss2, "v_mean": (v1 + v2).mean() / 2, "adv_mean": adv.mean()}


def goal_values(value: GoalValue, value_params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    """The twin `value` network's mean V(s, g)."""
    return value.apply(value_params, obs, goals).mean(0)


def representation(value: GoalValue, value_params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    """phi(s, g) of the `value` network (the raw goal where it has none)."""
    return value.apply(value_params, obs, goals, method=GoalValue.representation)


def advantages(
    value: GoalValue,
    value_params: dict,
    batch: dict,
    cfg: HierarchicalConfig,
    high_goals: jax.Array,
    high_targets: jax.Array,
) -> tuple[jax.Array, jax.Array]:
    """Eq. 4's A^l = V(s_{t+1}, s_{t+H}) - V(s_t, s_{t+H}) and Eq. 3's A^h = V(s_{t+H}, g) - V(s_t, g) (g =
    `high_goals`, s_{t+H} = `high_targets`), from one call of the frozen value; zeros without a value (HGCBC)."""
    obs, low_goals = batch["observations"], batch["low_actor_goals"]
    b = obs.shape[0]
    if not cfg.train_value:
        zeros = jnp.zeros(b)
        return zeros, zeros
    stacked = pairs(
        (obs, low_goals), (batch["next_observations"], low_goals), (obs, high_goals), (high_targets, high_goals)
    )
    values = goal_values(value, jax.lax.stop_gradient(value_params), *stacked)
    low_nv, low_v = values[b : 2 * b], values[:b]  # V(s_{t+1}, s_{t+H}), V(s_t, s_{t+H})
    low_adv = low_nv - low_v
    high_nv, high_v = values[3 * b :], values[2 * b : 3 * b]  # V(s_{t+H}, g), V(s_t, g)
    return low_adv, high_nv - high_v


def actor_losses(
    params: dict,
    nets: HierarchicalNets,
    batch: dict,
    cfg: HierarchicalConfig,
    high_goals: jax.Array,
    high_targets: jax.Array,
    low_adv: jax.Array,
    high_adv: jax.Array,
) -> tuple[jax.Array, dict]:
    """AWR for pi^l (Eq. 4) with weight exp(beta A^l) and pi^h (Eq. 3, conditioned on `high_goals`, imitating
    phi(s, `high_targets`)) with weight exp(beta A^h); the advantages are the caller's (HIQL's: `advantages`)."""
    obs = batch["observations"]
    low_goals = batch["low_actor_goals"]
    vp = jax.lax.stop_gradient(params["value"])
    b = obs.shape[0]
    low_w, high_w = awr_weights(low_adv, cfg.low_alpha), awr_weights(high_adv, cfg.high_alpha)
    reps = jax.lax.stop_gradient(representation(nets.value, vp, *pairs((obs, low_goals), (obs, high_targets))))
    low_rep, target_rep = reps[:b], reps[b:]
    low_mean = nets.low_actor.apply(params["low_actor"], obs, low_rep)
    low_loss = -(low_w * gaussian_log_prob(low_mean, batch["actions"])).mean()
    high_mean = nets.high_actor.apply(params["high_actor"], obs, high_goals)
    high_loss = -(high_w * gaussian_log_prob(high_mean, target_rep)).mean()
    metrics = {
        "low_actor_loss": low_loss,
        "high_actor_loss": high_loss,
        "low_adv": low_adv.mean(),
        "high_adv": high_adv.mean(),
        "low_bc_mse": jnp.square(low_mean - batch["actions"]).mean(),
    }
    return low_loss + high_loss, metrics


def hierarchical_loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    cfg, nets = state.config, state_networks(state)
    goals, targets = batch["high_actor_goals"], batch["high_actor_targets"]
    low_adv, high_adv = advantages(nets.value, params["value"], batch, cfg, goals, targets)
    loss, metrics = actor_losses(params, nets, batch, cfg, goals, targets, low_adv, high_adv)
    if cfg.train_value:
        v_loss, v_metrics = value_loss(
            nets.value, params["value"], state.target_params["value"], batch, cfg.discount, cfg.expectile
        )
        loss, metrics = loss + v_loss, {**metrics, **v_metrics}
    return loss, metrics


def update(state: AgentState, batch: dict) -> tuple[AgentState, dict]:
    grads, metrics = jax.grad(hierarchical_loss, has_aux=True)(state.params, state, batch)
    return apply_gradients(state, grads, state.config.lr, ["value"], state.config.tau), metrics


def act_towards(
    state: AgentState, obs: jax.Array, high_goal: jax.Array, key: jax.Array, temperature: jax.Array | float
) -> jax.Array:
    """pi^h proposes the subgoal (its representation) for `high_goal`; pi^l acts towards it."""
    nets = state_networks(state)
    k_high, k_low = jax.random.split(key)
    sub = gaussian_sample(k_high, nets.high_actor.apply(state.params["high_actor"], obs, high_goal), temperature)
    if state.config.rep_dim is not None:
        sub = length_normalize(sub)
    return act_low(state, obs, sub, k_low, temperature)


def act_low(
    state: AgentState, obs: jax.Array, low_goal_rep: jax.Array, key: jax.Array, temperature: jax.Array | float
) -> jax.Array:
    mean = state_networks(state).low_actor.apply(state.params["low_actor"], obs, low_goal_rep)
    return jnp.clip(gaussian_sample(key, mean, temperature), -1.0, 1.0)


def act(
    state: AgentState, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: jax.Array | float
) -> jax.Array:
    return act_towards(state, obs, goal, key, temperature)


def sample(key: jax.Array, tables: Tables, config: HierarchicalConfig) -> dict:
    return hierarchical_batch(key, tables, config.batch_size, config.sampling())


HIQL = Algorithm(
    name="hiql",
    display_name="HIQL",
    description="HIQL: IQL value + high-level policy over phi(s_{t+H}) + low-level policy (Park et al., 2023)",
    configs=profiles(HierarchicalConfig()),
    init=init,
    update=update,
    act=act,
    sample=sample,
    families=("hierarchical", "hierarchical-awr"),
)

HGCBC = Algorithm(
    name="hgcbc",
    display_name="HGCBC",
    description="Hierarchical GCBC: pi^h imitates s_{t+H}, pi^l imitates actions (AWR temperatures 0, no value)",
    configs=profiles(
        HierarchicalConfig(low_alpha=0.0, high_alpha=0.0, rep_dim=None, train_value=False, high_p_randomgoal=0.0)
    ),
    init=init,
    update=update,
    act=act,
    sample=sample,
    families=("hierarchical",),  # no value and AWR temperatures 0: not hierarchical-awr
)
