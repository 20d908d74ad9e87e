"""TI, target identification (Eq. 10): TI(g^TI | s, g), AWR-trained on the own trajectory's region entry s_z
with a weight from A^TI = TE(s_z, g) - TE(s_t, g); the head kinds (`TI_HEADS`), the targets, the weights and
the loss.

The decision-level target (the paper leaves its details open; each is a field, so the literal reading,
`rdhrl-paper`, stays runnable and every choice sweepable; reports/rdhrl-diagnosis.md has the measurements
behind the defaults):
  * ti_target: "next-entry" (literal) = the next region entry strictly after t, the episode's last state
    where there is none; "region-h" (default) = the first entry, at least H steps ahead, of a region other
    than the one t last entered (far_region_entries), so g^TI is never nearer than pi^h's own horizon
    (Sec. 4.4: g^TI is "more long-term than g^h") and never a re-entry; a step without one has no target: it
    is masked out of the TI loss, and pi^h trains on HIQL's pair.
  * ti_goal_clip (default on): where the high-level goal g lies on the own trajectory before s_z, the target
    is g itself, as HIQL's pi^h target is s_{min(t+H, g)}; TI thus learns to hand g to pi^h near the goal, and
    no near-goal switch is needed (direct_goal_steps = 0).
  * ti_head: "absolute" (literal) = a unit-std Gaussian over s_z; "residual" (default) = the same around
    s + Delta(s, g); "categorical" = a softmax over Z + {g} ("TI selects z in Z", App. G.10's distribution over
    regions), whose choice is a region (or g); what pi^h receives for a region is a concrete state of it,
    `ti_entry`: "nearest" (default) = the region's entry state in the data nearest the agent in the cluster
    features (x-y on the mazes), "medoid" = its one representative entry (region_medoids).
  * ti_goal_class_weight (categorical): the goal-clip rows (class g) weigh "one" (default) or "eq10": Eq. 10's
    weight like every region class, with TE(g, g) := the value of being at g (0 on HIQL's scale, 1 under Eq. 9's
    reward), not the network's estimate. Under per-step weights a goal row's A/d = (1 - gamma^k) / ((1 - gamma) d)
    is at most 1, the same bound as a region row on a shortest path, so "eq10" does not pull the head to g more
    than a right-way region does; weight 1 instead gives class g a few percent of the TI weight
    (ti_goal_weight_share against ti_goal_adv_weight_share in the rows).
  * ti_baseline: A^TI's second term is TE(s_t, g) (Eq. 10, default) or V(s_t, g) ("value"), for a TE trained
    only at entries (te_starts="entries") read at arbitrary s_t.
  * ti_weighting: "beta-d" (literal) = exp(beta^d A^TI) (beta = ti_alpha, None = the task's AWR temperature
    high_alpha, Eq. 10's beta being Eq. 3's; beta^d capped at TI_TEMPERATURE_CAP); "per-step" (default) =
    exp(ti_alpha A^TI / d), the advantage per step of the macro-step, so near and far right-way targets are
    weighed alike. Both clip at 100 (HIQL).
  * TI goals are HIQL's high-level goals (future state of the trajectory, or random w.p. high_p_randomgoal);
    pi^h's target for the goal s_z is s_{min(t+H, z)}.

Each head kind is one object (`ti_head(cfg)`), chosen once from `ti_head`: what its network outputs, which
samples it can learn, how it imitates s_z, how it chooses g^TI when acting and when a held g^TI is reached.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Protocol

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import hiql
from algorithms.common.networks import (
    AWR_WEIGHT_CLIP,
    AgentState,
    GaussianHead,
    awr_weights,
    gaussian_log_prob,
    gaussian_sample,
)
from algorithms.rdhrl.config import RDHRLConfig
from algorithms.rdhrl.te import masked_mean, steps_to_goal, te_values
from harness.data.samplers import Tables

TI_TEMPERATURE_CAP = 1e4  # cap on beta^d (Eq. 10) so beta > 1 and long d cannot overflow to inf


# ---------------------------------------------------------------- the head kinds


class TIHead(Protocol):
    """What differs between TI's head kinds; `ti_head(cfg)` picks one, the rest of RD-HRL asks it."""

    def out_dim(self, obs_dim: int, n_regions: int) -> int:
        """The width of TI's network output."""

    def output(self, raw: jax.Array, obs: jax.Array) -> jax.Array:
        """The head's output (a Gaussian mean, or logits) from the network's `raw` output at `obs`."""

    def trainable(self, valid: jax.Array, to_goal: jax.Array, region: jax.Array) -> jax.Array:
        """Which samples with a target (`valid`) the head can learn (`region`: the target's class, -1 outside Z)."""

    def prediction(self, state: AgentState, obs: jax.Array, out: jax.Array, goals: jax.Array) -> jax.Array:
        """The most likely g^TI (the mean, or the state of the arg-max class)."""

    def imitation(
        self, state: AgentState, out: jax.Array, batch: dict, adv_weights: jax.Array, to_goal: jax.Array
    ) -> tuple[jax.Array, jax.Array, dict]:
        """Eq. 10's terms on the batch's rows: the AWR weights (from `adv_weights`), log TI(s_z | s, g), and
        the head's own diagnostics."""

    def choose(
        self,
        state: AgentState,
        obs: jax.Array,
        goal: jax.Array,
        out: jax.Array,
        key: jax.Array,
        temperature: jax.Array | float,
        exclude: jax.Array | None,
    ) -> tuple[jax.Array, jax.Array]:
        """g^TI ~ TI(. | s, g) (the mean or arg-max class at temperature 0) and its class (-1: none), never the
        class `exclude` (per row; -1: none)."""

    def region(self, state: AgentState, obs: jax.Array) -> jax.Array:
        """The region class the agent is in while acting (-1: none, or not tracked)."""

    def reached(self, state: AgentState, memory: dict, obs: jax.Array, here: jax.Array) -> jax.Array:
        """Whether the held g^TI (`memory`) counts as reached at `obs` (in region `here`)."""


@dataclass(frozen=True)
class GaussianTI:
    """TI(g^TI | s, g) = N(mean, I) over the observation: the network's output ("absolute", Eq. 10 read
    literally) or s + Delta(s, g) ("residual"). Acting, it tracks no region; a held g^TI is reached once V
    says it is within ti_reached_steps, or (ti_reached_distance > 0) once the agent is that near it in the
    reach features (x-y on the mazes), as the full-state V test rarely fires on the ant's 29-D g^TI."""

    residual: bool

    def out_dim(self, obs_dim: int, n_regions: int) -> int:
        return obs_dim

    def output(self, raw: jax.Array, obs: jax.Array) -> jax.Array:
        return obs + raw if self.residual else raw

    def trainable(self, valid: jax.Array, to_goal: jax.Array, region: jax.Array) -> jax.Array:
        return valid  # any state is a target

    def prediction(self, state: AgentState, obs: jax.Array, out: jax.Array, goals: jax.Array) -> jax.Array:
        return out

    def imitation(
        self, state: AgentState, out: jax.Array, batch: dict, adv_weights: jax.Array, to_goal: jax.Array
    ) -> tuple[jax.Array, jax.Array, dict]:
        return adv_weights, gaussian_log_prob(out, batch["ti_targets"]), {}

    def choose(
        self,
        state: AgentState,
        obs: jax.Array,
        goal: jax.Array,
        out: jax.Array,
        key: jax.Array,
        temperature: jax.Array | float,
        exclude: jax.Array | None,
    ) -> tuple[jax.Array, jax.Array]:
        return gaussian_sample(key, out, temperature), jnp.full(obs.shape[:-1], -1, jnp.int32)

    def region(self, state: AgentState, obs: jax.Array) -> jax.Array:
        return jnp.full(obs.shape[:-1], -1, jnp.int32)

    def reached(self, state: AgentState, memory: dict, obs: jax.Array, here: jax.Array) -> jax.Array:
        cfg = state.config
        by_value = jnp.zeros(obs.shape[:-1], bool)  # ti_reached_steps <= 0: no V test
        if cfg.ti_reached_steps > 0:
            by_value = steps_to_goal(state, obs, memory["target"]) <= cfg.ti_reached_steps
        if cfg.ti_reached_distance <= 0:
            return by_value
        return by_value | near_in_reach_features(state, obs, memory["target"])


@dataclass(frozen=True)
class CategoricalTI:
    """TI selects z in Z (App. G.10): logits over Z + {g}; g^TI is a state of the chosen region (ti_entry) or g.
    Acting, it never re-chooses the region the agent last entered, and a held g^TI is reached once the agent
    is in the chosen region (its nearest cluster centre, Eq. 5)."""

    def out_dim(self, obs_dim: int, n_regions: int) -> int:
        return n_regions + 1

    def output(self, raw: jax.Array, obs: jax.Array) -> jax.Array:
        return raw

    def trainable(self, valid: jax.Array, to_goal: jax.Array, region: jax.Array) -> jax.Array:
        return valid & (to_goal | (region >= 0))  # only regions (and g) are classes

    def prediction(self, state: AgentState, obs: jax.Array, out: jax.Array, goals: jax.Array) -> jax.Array:
        return ti_choice(state, obs, goals, jnp.argmax(out, -1))

    def imitation(
        self, state: AgentState, out: jax.Array, batch: dict, adv_weights: jax.Array, to_goal: jax.Array
    ) -> tuple[jax.Array, jax.Array, dict]:
        if state.config.ti_goal_class_weight == "one":  # class g weighs 1 (see the module docstring)
            adv_weights = jnp.where(to_goal > 0, 1.0, adv_weights)
        log_prob = jnp.take_along_axis(jax.nn.log_softmax(out), batch["ti_label"][:, None], -1)[:, 0]
        rows = batch["ti_valid"] * (1.0 - to_goal)  # region targets
        errors = entry_errors(state, batch["observations"], batch["ti_targets"], batch["ti_label"], rows)
        return adv_weights, log_prob, errors

    def choose(
        self,
        state: AgentState,
        obs: jax.Array,
        goal: jax.Array,
        out: jax.Array,
        key: jax.Array,
        temperature: jax.Array | float,
        exclude: jax.Array | None,
    ) -> tuple[jax.Array, jax.Array]:
        if exclude is not None:
            out = jnp.where(jnp.arange(out.shape[-1]) == exclude[..., None], -jnp.inf, out)
        sampled = jax.random.categorical(key, out / jnp.maximum(temperature, 1e-6))
        classes = jnp.where(temperature > 0, sampled, jnp.argmax(out, -1))
        return ti_choice(state, obs, goal, classes), classes

    def region(self, state: AgentState, obs: jax.Array) -> jax.Array:
        return region_of(state, obs)

    def reached(self, state: AgentState, memory: dict, obs: jax.Array, here: jax.Array) -> jax.Array:
        inside = (here >= 0) & (here == memory["target_class"])
        if state.config.ti_reached_distance <= 0:
            return inside
        return inside | near_in_reach_features(state, obs, memory["target"])


TI_HEADS: dict[str, TIHead] = {
    "absolute": GaussianTI(residual=False),
    "residual": GaussianTI(residual=True),
    "categorical": CategoricalTI(),
}


def ti_head(cfg: RDHRLConfig) -> TIHead:
    """The head object of `ti_head`."""
    return TI_HEADS[cfg.ti_head]


@cache
def ti_network(cfg: RDHRLConfig, obs_dim: int, n_regions: int) -> GaussianHead:
    """TI's network on [s, g]: a Gaussian mean over the observation, or logits over Z + {g}."""
    return GaussianHead(cfg.ti_hidden_dims, ti_head(cfg).out_dim(obs_dim, n_regions))


def n_regions(state: AgentState) -> int:
    """|Z|, the number of transition regions (the categorical head's classes are Z and, last, g)."""
    return state.constants["region_states"].shape[0]


def ti_head_output(state: AgentState, params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    """The TI head's output: the Gaussian mean of g^TI (absolute), s + Delta (residual), or logits over
    Z + {g} (categorical)."""
    raw = ti_network(state.config, state.obs_dim, n_regions(state)).apply(params, obs, goals)
    return ti_head(state.config).output(raw, obs)


def ti_prediction(state: AgentState, obs: jax.Array, out: jax.Array, goals: jax.Array) -> jax.Array:
    """The most likely g^TI (the mean, or the state of the arg-max class)."""
    return ti_head(state.config).prediction(state, obs, out, goals)


# ---------------------------------------------------------------- targets (Eq. 10, 3)


def ti_batch(batch: dict[str, jax.Array], tables: Tables, cfg: RDHRLConfig) -> dict[str, jax.Array]:
    """Eq. 10's target s_z for each sampled t (with goal g = HIQL's high-level goal), its distance
    d = z - t, and pi^h's pair for the goal g := s_z (Eq. 3): target s_{min(t+H, z)}.

    ti_target: "next-entry" = the own trajectory's next region entry strictly after t, the episode's
    last state where there is none (Eq. 10 read literally; those are counted in `ti_fallback`);
    "region-h" = the first entry of a region other than the one t last entered, >= H steps ahead
    (none: the sample is masked out of the TI loss and pi^h trains on HIQL's own pair instead);
    "2H" = s_{min(t+2H, end)} (RD-HRL-TRE). ti_goal_clip: where g is a state of the own trajectory
    reached before s_z (or there is no s_z), g itself is the target (class "g" of the categorical
    head), as HIQL's pi^h target is s_{min(t+H, g)}.
    """
    idx = batch["indices"]
    end = tables["end_index"][idx]
    if cfg.ti_target == "next-entry":
        z = tables["next_entry_index"][idx]
        fallback = ~tables["has_next_entry"][idx]
        valid = jnp.ones(idx.shape, bool)
    elif cfg.ti_target == "region-h":
        z = tables["far_entry_index"][idx]
        valid = tables["far_entry_valid"][idx]
        fallback = ~valid
    else:
        z = jnp.minimum(idx + 2 * cfg.waysteps, end)
        valid = jnp.ones(idx.shape, bool)
        fallback = jnp.zeros(idx.shape, bool)
    to_goal = jnp.zeros(idx.shape, bool)
    if cfg.ti_goal_clip:
        goal = batch["high_actor_goal_index"]
        to_goal = ~batch["high_actor_random"] & (~valid | (goal <= z))
        z = jnp.where(to_goal, goal, z)
        valid = valid | to_goal
    goal_class = tables["region_class"].max() + 1  # |Z|: the categorical head's class g
    region = tables["region_class"][tables["labels"][z]]
    label = jnp.where(to_goal, goal_class, jnp.maximum(region, 0))  # class of the categorical head
    valid = ti_head(cfg).trainable(valid, to_goal, region)
    obs = tables["observations"]
    keep = valid[:, None]
    return {
        "ti_targets": obs[z],
        "ti_distance": z - idx,
        "ti_target_index": z,
        "ti_label": label,
        "ti_valid": valid.astype(jnp.float32),
        "ti_fallback": fallback.astype(jnp.float32),
        "ti_to_goal": to_goal.astype(jnp.float32),
        "ti_high_goals": jnp.where(keep, obs[z], batch["high_actor_goals"]),
        "subgoal_targets": jnp.where(keep, obs[jnp.minimum(idx + cfg.waysteps, z)], batch["high_actor_targets"]),
    }


# ---------------------------------------------------------------- a region's state (categorical)


def region_of(state: AgentState, obs: jax.Array) -> jax.Array:
    """The region class of each observation's nearest cluster centre (Eq. 5), -1 outside Z."""
    features = obs[..., state.constants["cluster_dims"]]
    centers = state.constants["cluster_centers"]
    cluster = jnp.argmin(jnp.square(features[..., None, :] - centers).sum(-1), axis=-1)
    return state.constants["region_class"][cluster]


def near_in_reach_features(state: AgentState, obs: jax.Array, target: jax.Array) -> jax.Array:
    """Whether `target` is within ti_reached_distance of `obs` in the reach features (the agent's x-y on the
    mazes, the goal dims elsewhere)."""
    dims = state.constants["reach_dims"]
    return jnp.linalg.norm(obs[..., dims] - target[..., dims], axis=-1) <= state.config.ti_reached_distance


def medoid_entry(state: AgentState, classes: jax.Array) -> jax.Array:
    """Each region class's one representative entry state (region_medoids)."""
    return state.constants["region_states"][classes]


def entries_by_class(entry_class: np.ndarray, n: int) -> np.ndarray:
    """(n, M) int32: the indices of each region class's entries in data order, padded with -1 to the
    largest count M (entries of clusters outside Z are in no row)."""
    members = [np.flatnonzero(entry_class == c) for c in range(n)]
    out = np.full((n, max([1, *map(len, members)])), -1, np.int32)
    for c, idx in enumerate(members):
        out[c, : len(idx)] = idx
    return out


def nearest_entry(state: AgentState, obs: jax.Array, classes: jax.Array) -> jax.Array:
    """The entry state of region `classes` (per row) in the data nearest `obs` in the cluster features
    (the first such in data order); only the chosen region's entries are compared."""
    c = state.constants
    idx = c["entry_by_class"][classes]  # (..., M)
    dist = jnp.square(obs[..., c["cluster_dims"]][..., None, :] - c["entry_features"][jnp.maximum(idx, 0)]).sum(-1)
    best = jnp.take_along_axis(idx, jnp.argmin(jnp.where(idx >= 0, dist, jnp.inf), -1)[..., None], -1)[..., 0]
    return c["entry_states"][jnp.maximum(best, 0)]


def onto_entries(state: AgentState, points: jax.Array) -> jax.Array:
    """Each point's nearest region entry state of the data (`ti_project="nearest-entry"`), each dim in units of
    its std over the entries (the first such in data order)."""
    entries = state.constants["entry_states"]
    scale = entries.std(0) + 1e-6
    e, p = entries / scale, points / scale
    dist = jnp.square(p).sum(-1)[..., None] - 2.0 * p @ e.T + jnp.square(e).sum(-1)
    return entries[dist.argmin(-1)]


def ti_choice(state: AgentState, obs: jax.Array, goals: jax.Array, classes: jax.Array) -> jax.Array:
    """g^TI for categorical `classes` at `obs`: a state of the chosen region (`ti_entry`), or g (last class)."""
    n = n_regions(state)
    regions = jnp.minimum(classes, n - 1)
    if state.config.ti_entry == "nearest":
        entry = nearest_entry(state, obs, regions)
    else:
        entry = medoid_entry(state, regions)
    return jnp.where((classes == n)[..., None], goals, entry)


# ---------------------------------------------------------------- weights and loss (Eq. 10)


def ti_weights(adv: jax.Array, distance: jax.Array, cfg: RDHRLConfig) -> jax.Array:
    """Eq. 10's AWR weight: exp(beta^d A^TI) ("beta-d"), or exp(ti_alpha A^TI / d) ("per-step": the
    advantage per step of the macro-step, so far and near right-way targets are weighed alike);
    clipped at 100 as HIQL's."""
    d = jnp.maximum(distance, 1).astype(jnp.float32)
    beta = cfg.high_alpha if cfg.ti_alpha is None else cfg.ti_alpha
    if cfg.ti_weighting == "per-step":
        return awr_weights(adv / d, beta)
    return awr_weights(adv, jnp.minimum(jnp.power(beta, d), TI_TEMPERATURE_CAP))


def value_at_goal(cfg: RDHRLConfig) -> float:
    """TE(g, g): 0 on HIQL's scale (-1 per step until g), 1 under Eq. 9's reward (g reached)."""
    return 1.0 if cfg.te_reward == "paper" else 0.0


def ti_loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    """Eq. 10: AWR on s_z with weight ti_weights(A^TI), A^TI = TE(s_z, g) - TE(s_t, g) (or V), over the
    samples that have a target; and the diagnostics of TI's quality on them."""
    cfg = state.config
    obs, goals, s_z, mask = batch["observations"], batch["high_actor_goals"], batch["ti_targets"], batch["ti_valid"]
    b = obs.shape[0]
    stacked = hiql.pairs((s_z, goals), (obs, goals))
    value = hiql.state_networks(state).value if cfg.train_value else None
    if cfg.ti_advantage == "te":
        v = te_values(cfg, jax.lax.stop_gradient(params["te"]), *stacked)
    else:
        v = hiql.goal_values(value, jax.lax.stop_gradient(params["value"]), *stacked)
    at_target, baseline = v[:b], v[b:]
    to_goal = batch["ti_to_goal"] * mask
    if cfg.ti_goal_class_weight == "eq10":  # TE(g, g) := the value of being at g (class g by Eq. 10)
        at_target = jnp.where(to_goal > 0, value_at_goal(cfg), at_target)
    if cfg.ti_baseline == "value":  # A^TI = TE(s_z, g) - V(s_t, g)
        baseline = hiql.goal_values(value, jax.lax.stop_gradient(params["value"]), obs, goals)
    adv = at_target - baseline  # Eq. 10's A^TI
    adv_weights = ti_weights(adv, batch["ti_distance"], cfg)
    out = ti_head_output(state, params["ti"], obs, goals)
    weights, log_prob, extra = ti_head(cfg).imitation(state, out, batch, adv_weights, to_goal)
    loss = -masked_mean(weights * log_prob, mask)
    dims = state.constants["goal_dims"]
    error = jnp.linalg.norm((ti_prediction(state, obs, out, goals) - s_z)[:, dims], axis=-1)
    stay = jnp.linalg.norm((obs - s_z)[:, dims], axis=-1)
    return loss, {
        **extra,
        "ti_goal_weight_share": (weights * to_goal).sum() / jnp.maximum((weights * mask).sum(), 1e-12),
        "ti_goal_adv_weight_share": (adv_weights * to_goal).sum() / jnp.maximum((adv_weights * mask).sum(), 1e-12),
        "ti_loss": loss,
        "ti_adv": masked_mean(adv, mask),
        "ti_weight": masked_mean(weights, mask),
        "ti_clip_frac": masked_mean((weights >= AWR_WEIGHT_CLIP).astype(jnp.float32), mask),
        "ti_distance": masked_mean(batch["ti_distance"].astype(jnp.float32), mask),
        "ti_error": masked_mean(error, mask),
        "ti_stay_error": masked_mean(stay, mask),
        "ti_beats_stay": masked_mean((error < stay).astype(jnp.float32), mask),
        "ti_fallback_frac": batch["ti_fallback"].mean(),
        "ti_valid_frac": mask.mean(),
        "ti_goal_frac": batch["ti_to_goal"].mean(),
    }


def entry_errors(state: AgentState, obs: jax.Array, s_z: jax.Array, label: jax.Array, rows: jax.Array) -> dict:
    """How far each rule's state for the *true* region (the label) lies from the true s_z, in the
    cluster features, on `rows` (region targets): the categorical head's placement error alone."""
    dims = state.constants["cluster_dims"]
    regions = jnp.minimum(label, n_regions(state) - 1)
    return {
        f"ti_{name}_entry_error": masked_mean(jnp.linalg.norm((entry - s_z)[:, dims], axis=-1), rows)
        for name, entry in (("nearest", nearest_entry(state, obs, regions)), ("medoid", medoid_entry(state, regions)))
    }
