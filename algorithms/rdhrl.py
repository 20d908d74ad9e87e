"""RD-HRL (Reliability-Driven HRL, "Generating Reliable Sub-Goals for Long-Horizon Sparse-Reward
Tasks") and its ablations, one code path built on `algorithms.hiql`; every variant is a config.

The reliability-driven decision mechanism is added to HIQL:
  TRE (offline, `prepare`, Eq. 5-6): K-Means blocks of the states, transition regions Z by FDI,
      the skeleton tau_hat of every trajectory and the CSR index of region entry states.
  TE (Eq. 8-9): a twin goal value TE(s, g) updated only between consecutive region entries
      s_{t1} in z_i -> s_{t2} in z_{i+1}, where s_{t2} is any trajectory's entry state of z_{i+1}
      (cross-trajectory backup), discount gamma^d and the reward of reaching g on [t1, t2'] (Eq. 9).
  TI (Eq. 10): a Gaussian head TI(g^TI | s, g) over the raw observation, AWR-trained to predict the
      own trajectory's next region entry s_z with weight exp(beta^d * A^TI), A^TI from TE.
  pi^h (Eq. 3 with g := s_z), pi^l (Eq. 4) and V (Eq. 11) are HIQL's (hiql.actor_losses / value_loss).
Acting (Eq. 7, Algorithm 2): g^TI = TI(s, g), g^h = pi^h(s, g^TI), a = pi^l(s, g^h), re-planned
every step.

Variants (Section 4.3, App. G.3, G.7), all `RDHRLConfig` fields:
  rdhrl-tre  ti_target="2H"          TI learns s_{min(t+2H, end)} instead of the next region entry
  rdhrl-hp   use_high_policy=False   no pi^h at acting time: pi^l receives phi(s, g^TI)
  rdhrl-te   ti_advantage="value"    A^TI = V(s_z, g) - V(s_t, g) instead of TE (TE still trained, unused)
  rdhrl-cu   cross_trajectory=False  TE bootstraps from the own trajectory's entry s_{t2'} only
  rdhrl-ti   use_ti=False            no TI; pi^h trained on HIQL's goals with A^h from TE; acts as HIQL
  rdhgcbc    HGCBC's config (no V, BC temperatures 0, pi^h over raw states) + TI/TE

Choices where the paper is silent (all documented config options):
  * TE start states s_{t1}: region ENTRY steps that have a next entry on their own trajectory
    (uniform over them); s_{t2} a uniform entry state of z_{i+1} = c_{s_{t2'}} from any trajectory.
  * TE goals: HIQL's value-goal mixture relative to t1 (current / geometric future / random).
  * TE rewards (`te_reward`): "negative" (default) is HIQL's -1 per step summed over the macro-step,
    r = -(1 - gamma^k) / (1 - gamma) with k = steps until g is reached on [t1, t2'] (then the
    backup stops) or k = d; TE then lives on V's scale, so A^TI with beta = 1 gives AWR weights as
    selective as HIQL's. "paper" is Eq. 9 literally, r in {0, 1}: TE in [0, 1] makes A^TI ~ 1e-2 and
    exp(beta^d A^TI) ~ 1, i.e. TI degenerates into behaviour cloning of the next region entry
    (measured on pointmaze-medium-navigate, cpu profile, 3 seeds: 6/10% success vs HIQL's 60%).
    Eq. 8 writes an L2 norm; like the issue asks
    we use HIQL's machinery for V instead: IQL expectile loss (`te_expectile`) on the twin TE, the
    min of the twin target TE for the target and a Polyak target network (tau as HIQL).
  * beta^d of Eq. 10 is taken literally (ti_alpha ** d, so beta = 1 gives weight exp(A^TI)); the
    power is capped at TI_TEMPERATURE_CAP so beta > 1 cannot overflow, and the weight is clipped
    at 100 as HIQL's AWR weights.
  * TI goals are HIQL's high-level goals (future state of the trajectory, or random w.p.
    high_p_randomgoal); TI targets the next entry strictly after t (the trajectory end if none).
  * pi^h target for goal s_z: s_{min(t+H, z)} (HIQL's min(t+H, goal) rule).
  * `direct_goal_steps` (acting): when V(s, g) says g is at most that many steps away, g itself
    replaces g^TI (TI is trained to look past the goal, towards the next region entry, so near the
    goal it would lead away). HIQL's V with -1 rewards is V = -(1 - gamma^k) / (1 - gamma), so
    k = log(1 + (1 - gamma) V) / log(gamma); without V (RD-HGCBC) TE = gamma^k gives
    k = log(TE) / log(gamma). None = 2 * waysteps, 0 = always use g^TI (the paper's Eq. 7).
  * RD-HRL-HP still trains pi^h (it is simply not called when acting), so the variant changes
    only the acting path.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import hiql
from algorithms.common.networks import (
    AgentState,
    GaussianHead,
    GoalValue,
    apply_gradients,
    awr_weights,
    gaussian_log_prob,
    gaussian_sample,
    new_state,
)
from algorithms.common.transition_regions import (
    build_region_index,
    choose_n_clusters,
    cluster_states,
    extract_skeletons,
    future_diversity_index,
    transition_region_mask,
)
from harness.data.dataset import GoalDataset
from harness.data.samplers import Tables, hiql_batch, mixed_goals
from harness.errors import HarnessError
from harness.plugin import Algorithm, Prepared, Spec

TI_TEMPERATURE_CAP = 1e4  # cap on beta^d (Eq. 10) so beta > 1 and long d cannot overflow to inf


@dataclass(frozen=True)
class RDHRLConfig(hiql.HierarchicalConfig):
    # TRE (Eq. 5-6, App. C)
    n_clusters: int | None = 60  # N; None = automatic (App. C, third difference of WCSS)
    n_clusters_candidates: tuple[int, ...] = (10, 20, 30, 40, 50, 60, 70, 80, 90, 100)
    min_future_clusters: int = 3  # Z = {c : FDI(c) * N + 2 >= this}; 3 is the paper's FDI > 0
    cluster_features: str = "goal"  # "goal" = dataset.goals(obs) (the suite's goal dims); "full"
    tre_seed: int = 0
    # TE (Eq. 8-9) and TI (Eq. 10)
    te_hidden_dims: tuple[int, ...] = (512, 512, 512)
    ti_hidden_dims: tuple[int, ...] = (256, 256)
    ti_alpha: float = 1.0  # beta of Eq. 10 (weight exp(beta^d * A^TI))
    te_expectile: float = 0.7
    te_reward: str = "negative"  # "negative": HIQL's -1 per step over the macro-step; "paper": Eq. 9's {0, 1}
    # ablations (Section 4.3, App. G.3)
    cross_trajectory: bool = True  # False = RD-HRL-CU
    ti_target: str = "regions"  # "regions" | "2H" (RD-HRL-TRE)
    use_high_policy: bool = True  # False = RD-HRL-HP
    ti_advantage: str = "te"  # "te" | "value" (RD-HRL-TE)
    use_ti: bool = True  # False = RD-HRL-TI
    # acting (the paper is silent; see the module docstring)
    direct_goal_steps: int | None = None  # None = 2 * waysteps; 0 = never


def validate(cfg: RDHRLConfig) -> None:
    if cfg.cluster_features not in ("goal", "full"):
        raise HarnessError(f"cluster_features must be 'goal' or 'full', got {cfg.cluster_features!r}")
    if cfg.ti_target not in ("regions", "2H"):
        raise HarnessError(f"ti_target must be 'regions' or '2H', got {cfg.ti_target!r}")
    if cfg.te_reward not in ("negative", "paper"):
        raise HarnessError(f"te_reward must be 'negative' or 'paper', got {cfg.te_reward!r}")
    if cfg.ti_advantage not in ("te", "value"):
        raise HarnessError(f"ti_advantage must be 'te' or 'value', got {cfg.ti_advantage!r}")
    if cfg.ti_advantage == "value" and not cfg.train_value:
        raise HarnessError("ti_advantage='value' needs train_value=True (there is no V to use)")


def profiles(paper: RDHRLConfig) -> dict[str, RDHRLConfig]:
    """hiql.profiles (cpu: 2x256 nets, batch 128; smoke: tiny), with the TE/TI nets reduced alike."""
    base = hiql.profiles(paper)
    return {
        "paper": base["paper"],
        "cpu": dataclasses.replace(base["cpu"], te_hidden_dims=(256, 256)),
        "smoke": dataclasses.replace(base["smoke"], te_hidden_dims=(32, 32), ti_hidden_dims=(32, 32)),
    }


# ---------------------------------------------------------------- TRE (offline, Eq. 5-6)


def tre_tables(labels: np.ndarray, episode_ends: np.ndarray, n_clusters: int,
               min_future_clusters: int) -> tuple[dict[str, np.ndarray], dict]:
    """From cluster ids c_{s_t}: FDI (Eq. 6), Z, skeletons and the region index, as sampling tables."""
    fdi = future_diversity_index(labels, episode_ends, n_clusters)
    mask = transition_region_mask(fdi, n_clusters, min_future_clusters)
    if not mask.any():
        raise HarnessError(f"TRE found no transition region (N={n_clusters}, min_future_clusters="
                           f"{min_future_clusters}); lower min_future_clusters or change n_clusters")
    skeleton = extract_skeletons(labels, mask, episode_ends)
    te_start = skeleton.entry_index[skeleton.has_next_entry[skeleton.entry_index]]
    if len(te_start) == 0:
        raise HarnessError(f"no trajectory enters two transition regions (N={n_clusters}, min_future_clusters="
                           f"{min_future_clusters}); change n_clusters or lower min_future_clusters")
    index = build_region_index(labels, skeleton, n_clusters)
    tables = {
        "labels": np.asarray(labels, np.int32),
        "next_entry_index": skeleton.next_entry_index,
        "has_next_entry": skeleton.has_next_entry,
        "te_start_index": te_start.astype(np.int32),  # entry steps t1 with a next entry on their trajectory
        "region_entry_ptr": index.region_entry_ptr,
        "region_entry_idx": index.region_entry_idx,
    }
    info = {"n_clusters": int(n_clusters), "n_regions": int(mask.sum()), "n_entries": len(skeleton.entry_index),
            "n_te_starts": len(te_start), "regions": np.flatnonzero(mask).tolist()}
    return tables, info


def prepare(dataset: GoalDataset, config: RDHRLConfig) -> Prepared:
    """TRE: features -> K-Means (Eq. 5, N fixed or by App. C) -> FDI (Eq. 6) -> Z -> skeletons."""
    validate(config)
    obs = dataset.observations
    features = dataset.goals(obs) if config.cluster_features == "goal" else obs
    auto = {}
    n = config.n_clusters
    if n is None:
        n, wcss = choose_n_clusters(features, config.n_clusters_candidates, config.tre_seed)
        auto = {"n_clusters_candidates": list(config.n_clusters_candidates), "wcss": wcss.tolist()}
    clustering = cluster_states(features, n, config.tre_seed)
    tables, info = tre_tables(clustering.labels, dataset.episode_ends, n, config.min_future_clusters)
    return Prepared(tables=tables, info={**info, **auto})


# ---------------------------------------------------------------- networks


@dataclass(frozen=True)
class RDNets:
    hier: hiql.HierarchicalNets  # V, pi^h, pi^l exactly as HIQL / HGCBC
    te: GoalValue  # twin TE(s, g) on [s, g]
    ti: GaussianHead | None  # TI(g^TI | s, g), mean over the observation


@cache
def networks(cfg: RDHRLConfig, obs_dim: int, action_dim: int) -> RDNets:
    return RDNets(
        hier=hiql.networks(cfg, obs_dim, action_dim),
        te=GoalValue(cfg.te_hidden_dims, ensemble=2, layer_norm=cfg.layer_norm, rep_dim=None),
        ti=GaussianHead(cfg.ti_hidden_dims, obs_dim) if cfg.use_ti else None,
    )


def state_networks(state: AgentState) -> RDNets:
    return networks(state.config, state.obs_dim, state.action_dim)


def init(key: jax.Array, spec: Spec, config: RDHRLConfig) -> AgentState:
    validate(config)
    nets = networks(config, spec.obs_dim, spec.action_dim)
    k_hier, k_te, k_ti = jax.random.split(key, 3)
    params = hiql.init_params(k_hier, nets.hier, spec.obs_dim, spec.action_dim, config)
    obs = jnp.zeros((1, spec.obs_dim))
    params["te"] = nets.te.init(k_te, obs, obs)
    if nets.ti is not None:
        params["ti"] = nets.ti.init(k_ti, obs, obs)
    return new_state(params, ["value", "te"], config.lr, config, spec.obs_dim, spec.action_dim)


# ---------------------------------------------------------------- sampling


def te_batch(key: jax.Array, tables: Tables, cfg: RDHRLConfig) -> dict[str, jax.Array]:
    """Eq. 8-9: (s_{t1}, s_{t2}, g, r_{t1,t2}, d) for the TE update, all index arithmetic.

    t1: a uniform entry step with a next entry on its own trajectory tau; t2' = that next entry
    (tau enters z_{i+1} = c_{s_{t2'}} there, d = t2' - t1); s_{t2}: a uniform entry state of z_{i+1}
    from any trajectory (cross_trajectory) or s_{t2'} itself (RD-HRL-CU). r = 1 iff the goal index
    lies in [t1, t2'] on tau (Eq. 9); the reward is `te_reward`'s (see the module docstring).
    `te_masks` is gamma^(d-1) (1 - reached), so that HIQL's value_loss target
    r + gamma * mask * TE^-(s_{t2}, g) is Eq. 8's r + gamma^d (1 - reached) TE^-(s_{t2}, g).
    """
    k_uniform, k_goal = jax.random.split(key)
    u_start, u_region = jax.random.uniform(k_uniform, (2, cfg.batch_size))
    starts = tables["te_start_index"]
    n_starts = starts.shape[0]
    t1 = starts[jnp.minimum(jnp.floor(u_start * n_starts).astype(jnp.int32), n_starts - 1)]
    t2_own = tables["next_entry_index"][t1]
    if cfg.cross_trajectory:  # a uniform entry of region c_{s_{t2'}} through the CSR index
        region = tables["labels"][t2_own]
        lo, hi = tables["region_entry_ptr"][region], tables["region_entry_ptr"][region + 1]
        j = jnp.minimum(lo + jnp.floor(u_region * (hi - lo)).astype(jnp.int32), hi - 1)
        t2 = tables["region_entry_idx"][j]
    else:
        t2 = t2_own
    s = cfg.sampling()
    goal = mixed_goals(k_goal, t1, tables, s.value_p_curgoal, s.value_p_trajgoal, s.value_p_randomgoal,
                       s.value_geom_sample, s.discount)
    d = t2_own - t1
    reached = ((goal >= t1) & (goal <= t2_own)).astype(jnp.float32)
    obs = tables["observations"]
    end = tables["end_index"]
    return {
        "te_observations": obs[t1],
        "te_next_observations": obs[t2],
        "te_goals": obs[goal],
        "te_reached": reached,
        "te_rewards": te_rewards(goal - t1, d, reached, cfg),
        "te_masks": jnp.power(cfg.discount, (d - 1).astype(jnp.float32)) * (1.0 - reached),
        "te_distance": d,
        "te_cross": (end[t2] != end[t1]).astype(jnp.float32),  # s_{t2} on another trajectory than t1
        "te_indices": t1, "te_next_entry": t2_own, "te_target_index": t2, "te_goal_index": goal,
    }


def te_rewards(goal_offset: jax.Array, d: jax.Array, reached: jax.Array, cfg: RDHRLConfig) -> jax.Array:
    """Macro-step reward: Eq. 9's indicator ("paper"), or HIQL's -1 per step summed over the k steps
    until the goal (k = goal - t1 if reached, else d): -(1 - gamma^k) / (1 - gamma) ("negative")."""
    if cfg.te_reward == "paper":
        return reached
    k = jnp.where(reached > 0, goal_offset, d).astype(jnp.float32)
    return -(1.0 - jnp.power(cfg.discount, k)) / (1.0 - cfg.discount)


def ti_batch(idx: jax.Array, tables: Tables, cfg: RDHRLConfig) -> dict[str, jax.Array]:
    """Eq. 10 targets s_z (own next region entry, or s_{min(t+2H, end)} for RD-HRL-TRE), their
    distance d = z - t, and pi^h's target s_{min(t+H, z)} for the goal g := s_z (Eq. 3)."""
    end = tables["end_index"][idx]
    if cfg.ti_target == "regions":
        z = tables["next_entry_index"][idx]  # the trajectory end where there is no next entry
    else:
        z = jnp.minimum(idx + 2 * cfg.waysteps, end)
    obs = tables["observations"]
    return {
        "ti_targets": obs[z],
        "ti_distance": z - idx,
        "ti_target_index": z,
        "subgoal_targets": obs[jnp.minimum(idx + cfg.waysteps, z)],
    }


def sample(key: jax.Array, tables: Tables, config: RDHRLConfig) -> dict:
    k_hiql, k_te = jax.random.split(key)
    batch = hiql_batch(k_hiql, tables, config.batch_size, config.sampling())
    batch.update(te_batch(k_te, tables, config))
    if config.use_ti:
        batch.update(ti_batch(batch["indices"], tables, config))
    return batch


# ---------------------------------------------------------------- losses


def te_values(nets: RDNets, te_params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    return nets.te.apply(te_params, obs, goals).mean(0)


def te_loss(params: dict, target_params: dict, nets: RDNets, batch: dict, cfg: RDHRLConfig) -> tuple[jax.Array, dict]:
    """Eq. 8 through HIQL's own value_loss: expectile loss on the twin TE, min/mean of the target TE."""
    te_view = {"observations": batch["te_observations"], "next_observations": batch["te_next_observations"],
               "value_goals": batch["te_goals"], "rewards": batch["te_rewards"], "masks": batch["te_masks"]}
    loss, m = hiql.value_loss(params, target_params, dataclasses.replace(nets.hier, value=nets.te), te_view,
                              dataclasses.replace(cfg, expectile=cfg.te_expectile))
    return loss, {"te_loss": loss, "te_mean": m["v_mean"], "te_adv_mean": m["adv_mean"],
                  "te_cross_frac": batch["te_cross"].mean(), "te_distance": batch["te_distance"].mean()}


def ti_loss(params: dict, nets: RDNets, batch: dict, cfg: RDHRLConfig) -> tuple[jax.Array, dict]:
    """Eq. 10: AWR on the raw observation of s_z with weight exp(beta^d * A^TI), A^TI from TE (or V)."""
    obs, goals, s_z = batch["observations"], batch["high_actor_goals"], batch["ti_targets"]
    b = obs.shape[0]
    stacked = hiql.pairs((s_z, goals), (obs, goals))
    if cfg.ti_advantage == "te":
        v = te_values(nets, jax.lax.stop_gradient(params["te"]), *stacked)
    else:
        v = hiql.goal_values(nets.hier, jax.lax.stop_gradient(params["value"]), *stacked)
    adv = v[:b] - v[b:]
    beta_d = jnp.minimum(jnp.power(cfg.ti_alpha, batch["ti_distance"].astype(jnp.float32)), TI_TEMPERATURE_CAP)
    weights = awr_weights(adv, beta_d)
    mean = nets.ti.apply(params["ti"], obs, goals)
    loss = -(weights * gaussian_log_prob(mean, s_z)).mean()
    return loss, {"ti_loss": loss, "ti_adv": adv.mean(), "ti_weight": weights.mean(),
                  "ti_distance": batch["ti_distance"].mean(), "ti_mse": jnp.square(mean - s_z).mean()}


def rdhrl_loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    cfg, nets = state.config, state_networks(state)
    if cfg.use_ti:  # Eq. 3 with g := s_z: target s_{min(t+H, z)}, A^h = V(s_{t+H}, s_z) - V(s_t, s_z)
        loss, metrics = hiql.actor_losses(params, nets.hier, batch, cfg, batch["ti_targets"],
                                          batch["subgoal_targets"])
        ti, ti_metrics = ti_loss(params, nets, batch, cfg)
        loss, metrics = loss + ti, {**metrics, **ti_metrics}
    else:  # RD-HRL-TI (App. G.3): HIQL's goals, A^h = TE(s_{t+H}, g) - TE(s_t, g)
        goals, targets = batch["high_actor_goals"], batch["high_actor_targets"]
        b = goals.shape[0]
        v = te_values(nets, jax.lax.stop_gradient(params["te"]),
                      *hiql.pairs((targets, goals), (batch["observations"], goals)))
        loss, metrics = hiql.actor_losses(params, nets.hier, batch, cfg, goals, targets, high_adv=v[:b] - v[b:])
    if cfg.train_value:  # Eq. 11
        v_loss, v_metrics = hiql.value_loss(params["value"], state.target_params["value"], nets.hier, batch, cfg)
        loss, metrics = loss + v_loss, {**metrics, **v_metrics}
    te, te_metrics = te_loss(params["te"], state.target_params["te"], nets, batch, cfg)
    return loss + te, {**metrics, **te_metrics}


def update(state: AgentState, batch: dict) -> tuple[AgentState, dict]:
    grads, metrics = jax.grad(rdhrl_loss, has_aux=True)(state.params, state, batch)
    return apply_gradients(state, grads, state.config.lr, ["value", "te"], state.config.tau), metrics


# ---------------------------------------------------------------- acting (Eq. 7, Algorithm 2)


def steps_from_value(v: jax.Array, discount: float) -> jax.Array:
    """k with V = -(1 - gamma^k) / (1 - gamma) (HIQL's -1 per step until the goal)."""
    return jnp.log(jnp.clip(1.0 + (1.0 - discount) * v, 1e-6, 1.0)) / jnp.log(discount)


def steps_from_te(te: jax.Array, discount: float) -> jax.Array:
    """k with TE = gamma^k (Eq. 8-9: reward 1 on reaching g, discount gamma^d per macro-step)."""
    return jnp.log(jnp.clip(te, 1e-6, 1.0)) / jnp.log(discount)


def steps_to_goal(state: AgentState, obs: jax.Array, goal: jax.Array) -> jax.Array:
    """Steps to `goal` implied by V, or by TE where there is no V (RD-HGCBC)."""
    cfg, nets = state.config, state_networks(state)
    if cfg.train_value:
        return steps_from_value(hiql.goal_values(nets.hier, state.params["value"], obs, goal), cfg.discount)
    te = te_values(nets, state.params["te"], obs, goal)
    return steps_from_te(te, cfg.discount) if cfg.te_reward == "paper" else steps_from_value(te, cfg.discount)


def decision_target(state: AgentState, obs: jax.Array, goal: jax.Array, key: jax.Array,
                    temperature: jax.Array | float) -> jax.Array:
    """g^TI ~ TI(. | s, g) (its mean at temperature 0), or g itself when it is near (direct_goal_steps)."""
    cfg, nets = state.config, state_networks(state)
    g_ti = gaussian_sample(key, nets.ti.apply(state.params["ti"], obs, goal), temperature)
    limit = 2 * cfg.waysteps if cfg.direct_goal_steps is None else cfg.direct_goal_steps
    if limit > 0:
        near = steps_to_goal(state, obs, goal) <= limit
        g_ti = jnp.where(near[..., None], goal, g_ti)
    return g_ti


def act(state: AgentState, obs: jax.Array, goal: jax.Array, key: jax.Array,
        temperature: jax.Array | float) -> jax.Array:
    cfg = state.config
    if not cfg.use_ti:  # RD-HRL-TI: HIQL's acting on the task goal
        return hiql.act_towards(state, obs, goal, key, temperature)
    k_ti, k_act = jax.random.split(key)
    g_ti = decision_target(state, obs, goal, k_ti, temperature)
    if cfg.use_high_policy:
        return hiql.act_towards(state, obs, g_ti, k_act, temperature)
    # RD-HRL-HP: pi^l directly on phi(s, g^TI) (the raw g^TI where there is no representation)
    rep = hiql.representation(state_networks(state).hier, state.params["value"], obs, g_ti)
    return hiql.act_low(state, obs, rep, k_act, temperature)


# ---------------------------------------------------------------- plugins


def _algorithm(name: str, description: str, paper: RDHRLConfig) -> Algorithm:
    return Algorithm(name=name, description=description, configs=profiles(paper), init=init, update=update,
                     act=act, sample=sample, prepare=prepare)


RDHRL = _algorithm("rdhrl", "RD-HRL: HIQL + TRE transition regions, TE region value, TI decision-level targets",
                   RDHRLConfig())
RDHRL_TRE = _algorithm("rdhrl-tre", "RD-HRL-TRE: TI learns s_{t+2H} instead of transition regions",
                       RDHRLConfig(ti_target="2H"))
RDHRL_HP = _algorithm("rdhrl-hp", "RD-HRL-HP: no high-level policy; pi^l receives phi(s, g^TI)",
                      RDHRLConfig(use_high_policy=False))
RDHRL_TE = _algorithm("rdhrl-te", "RD-HRL-TE: TI advantage from V instead of TE", RDHRLConfig(ti_advantage="value"))
RDHRL_CU = _algorithm("rdhrl-cu", "RD-HRL-CU: TE without cross-trajectory updates",
                      RDHRLConfig(cross_trajectory=False))
RDHRL_TI = _algorithm("rdhrl-ti", "RD-HRL-TI: no TI; HIQL's pi^h trained with the TE advantage",
                      RDHRLConfig(use_ti=False))
RDHGCBC = _algorithm("rdhgcbc", "RD-HGCBC: HGCBC + the reliability-driven decision mechanism (TI/TE)",
                     RDHRLConfig(low_alpha=0.0, high_alpha=0.0, rep_dim=None, train_value=False,
                                 high_p_randomgoal=0.0))
