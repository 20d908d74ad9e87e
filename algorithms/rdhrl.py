"""RD-HRL (Reliability-Driven HRL, "Generating Reliable Sub-Goals for Long-Horizon Sparse-Reward
Tasks") and its ablations, one code path built on `algorithms.hiql`; every variant is a config.

The reliability-driven decision mechanism is added to HIQL:
  TRE (offline, `prepare`, Eq. 5-6): K-Means blocks of the states, transition regions Z by FDI,
      the skeleton tau_hat of every trajectory, the CSR index of region entry states, the TI
      targets of every step and one representative entry state per region.
  TE (Eq. 8-9): a twin goal value TE(s, g) updated only between consecutive region entries
      s_{t1} in z_i -> s_{t2} in z_{i+1}, where s_{t2} is any trajectory's entry state of z_{i+1}
      (cross-trajectory backup), discount gamma^d and the reward of reaching g on [t1, t2'] (Eq. 9).
  TI (Eq. 10): TI(g^TI | s, g), AWR-trained on the own trajectory's region entry s_z with a weight
      from A^TI = TE(s_z, g) - TE(s_t, g).
  pi^h (Eq. 3 with g := s_z), pi^l (Eq. 4) and V (Eq. 11) are HIQL's (hiql.actor_losses / value_loss).
Acting (Eq. 7, Algorithm 2): g^TI = TI(s, g), g^h = pi^h(s, g^TI), a = pi^l(s, g^h).

Variants (Section 4.3, App. G.3, G.7), all `RDHRLConfig` fields:
  rdhrl-paper  Eq. 10 / Eq. 9 read literally (see "decision-level target" below)
  rdhrl-tre  ti_target="2H"          TI learns s_{min(t+2H, end)} instead of a region entry
  rdhrl-hp   use_high_policy=False   no pi^h at acting time: pi^l receives phi(s, g^TI)
  rdhrl-te   ti_advantage="value"    A^TI = V(s_z, g) - V(s_t, g) instead of TE (TE still trained, unused)
  rdhrl-cu   cross_trajectory=False  TE bootstraps from the own trajectory's entry s_{t2'} only
  rdhrl-ti   use_ti=False            no TI; pi^h trained on HIQL's goals with A^h from TE; acts as HIQL
  rdhgcbc    HGCBC's config (no V, BC temperatures 0, pi^h over raw states) + TI/TE

The decision-level target (the paper leaves its details open; each is a field, so the literal
reading, `rdhrl-paper`, stays runnable and every choice sweepable; reports/rdhrl-diagnosis.md
has the measurements behind the defaults):
  * ti_target: "next-entry" (literal) = the next region entry strictly after t, the episode's last
    state where there is none; "region-h" (default) = the first entry, at least H steps ahead, of
    a region other than the one t last entered (far_region_entries), so g^TI is never nearer than
    pi^h's own horizon (Sec. 4.4: g^TI is "more long-term than g^h") and never a re-entry; a step
    without one has no target: it is masked out of the TI loss, and pi^h trains on HIQL's pair.
  * ti_goal_clip (default on): where the high-level goal g lies on the own trajectory before s_z,
    the target is g itself, as HIQL's pi^h target is s_{min(t+H, g)}; TI thus learns to hand g
    to pi^h near the goal, and no near-goal switch is needed (direct_goal_steps = 0).
  * ti_head: "absolute" (literal) = a unit-std Gaussian over s_z; "residual" (default) = the same
    around s + Delta(s, g); "categorical" = a softmax over Z + {g} ("TI selects z in Z", App. G.10's
    distribution over regions), whose choice is a region (or g); what pi^h receives for a region is
    a concrete state of it, `ti_entry`: "nearest" (default) = the region's entry state in the data
    nearest the agent in the cluster features (x-y on the mazes), "medoid" = its one representative
    entry (region_medoids). The categorical head's goal-clip rows (class g) weigh 1: their advantage
    TE(g, g) - TE(s_t, g) is the largest possible by construction and would pull the head towards g.
  * ti_weighting: "beta-d" (literal) = exp(beta^d A^TI) (beta = ti_alpha, None = the task's AWR
    temperature high_alpha, Eq. 10's beta being Eq. 3's; beta^d capped at TI_TEMPERATURE_CAP);
    "per-step" (default) = exp(ti_alpha A^TI / d), the advantage per step of
    the macro-step, so near and far right-way targets are weighed alike. Both clip at 100 (HIQL).
  * Acting holds g^TI (App. E, Fig. 5: a new target once the old one is reached): it is re-planned
    after ti_hold_steps (None = H; which also ends a stall) or once V says it is within
    ti_reached_steps; ti_hold_steps = 0 re-plans every step. The categorical head never re-chooses
    the region the agent last entered, and re-plans once the agent is in the region it chose (the
    nearest cluster centre in the cluster features). direct_goal_steps > 0 restores a V-based
    near-goal switch.

Other choices where the paper is silent:
  * TRE's K-Means features (`cluster_features`, Eq. 5 says "states"): "goal" (default) = the suite's
    goal dims, i.e. x-y on pointmaze but the whole 29-D state on antmaze (full-state goals), where
    K-Means then splits by joint configuration and a trajectory "enters" a new block every few
    steps; "xy" = the agent's position (dims 0-1 of a maze observation), blocks that are places;
    "suite:NAME" = the index set NAME the suite declares in its data's meta["feature_sets"] (e.g.
    manipspace's "task": the objects' state, not the arm's, so blocks are stages of the task).
  * TE start states s_{t1}: region ENTRY steps that have a next entry on their own trajectory
    (uniform over them); s_{t2} a uniform entry state of z_{i+1} = c_{s_{t2'}} from any trajectory.
  * TE goals: HIQL's value-goal mixture relative to t1 (current / geometric future / random).
  * TE rewards (`te_reward`): "negative" (default) is HIQL's -1 per step summed over the macro-step,
    r = -(1 - gamma^k) / (1 - gamma) with k = steps until g is reached on [t1, t2'] (then the
    backup stops) or k = d, so TE lives on V's scale; "paper" is Eq. 9 literally, r in {0, 1}, which
    puts TE in [0, 1] and makes A^TI tiny, so exp(beta^d A^TI) ~ 1. Eq. 8 writes an L2 norm; we use
    HIQL's machinery instead: IQL expectile loss (`te_expectile`) on the twin TE, the min of the
    twin target TE for the target and a Polyak target network (tau as HIQL).
  * TI goals are HIQL's high-level goals (future state of the trajectory, or random w.p.
    high_p_randomgoal); pi^h's target for the goal s_z is s_{min(t+H, z)}.
  * direct_goal_steps: V = -(1 - gamma^k) / (1 - gamma) gives k = log(1 + (1 - gamma) V) / log(gamma);
    without V (RD-HGCBC) TE = gamma^k gives k = log(TE) / log(gamma).
  * RD-HRL-HP still trains pi^h (it is simply not called when acting), so the variant changes
    only the acting path.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import hiql
from algorithms.common.networks import (
    AWR_WEIGHT_CLIP,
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
    Skeleton,
    build_region_index,
    choose_n_clusters,
    cluster_states,
    extract_skeletons,
    far_region_entries,
    future_cluster_counts,
    future_diversity_index,
    plot_regions,
    region_medoids,
    transition_region_mask,
)
from harness.data.dataset import GoalDataset
from harness.data.maze import POSITION_DIMS, maze_of, plane_dims
from harness.data.samplers import Tables, hierarchical_batch, mixed_goals
from harness.errors import HarnessError
from harness.plugin import Algorithm, Prepared, Spec

TI_TEMPERATURE_CAP = 1e4  # cap on beta^d (Eq. 10) so beta > 1 and long d cannot overflow to inf
TI_TARGETS = ("next-entry", "region-h", "2H")
TI_HEADS = ("absolute", "residual", "categorical")
TI_WEIGHTINGS = ("beta-d", "per-step")
TI_ENTRIES = ("nearest", "medoid")
CLUSTER_FEATURES = ("goal", "full", "xy")
SUITE_FEATURES = "suite:"  # cluster_features "suite:NAME": the dataset's meta["feature_sets"][NAME]


@dataclass(frozen=True)
class RDHRLConfig(hiql.HierarchicalConfig):
    # TRE (Eq. 5-6, App. C)
    n_clusters: int | None = 60  # N; None = automatic (App. C, third difference of WCSS)
    n_clusters_candidates: tuple[int, ...] = (10, 20, 30, 40, 50, 60, 70, 80, 90, 100)
    min_future_clusters: int = 3  # Z = {c : FDI(c) * N + 2 >= this}; 3 is the paper's FDI > 0
    # "goal": the suite's goal dims; "full": all dims; "xy": a maze agent's position; "suite:NAME": a suite's set
    cluster_features: str = "goal"
    tre_seed: int = 0
    # TE (Eq. 8-9) and TI (Eq. 10)
    te_hidden_dims: tuple[int, ...] = (512, 512, 512)
    ti_hidden_dims: tuple[int, ...] = (256, 256)
    ti_alpha: float | None = 10.0  # beta of Eq. 10 ("beta-d": exp(beta^d A^TI)); None = high_alpha
    # "per-step": exp(ti_alpha * A^TI / d)
    ti_weighting: str = "per-step"  # "beta-d" (Eq. 10 literally) | "per-step" (A^TI normalised by d)
    ti_head: str = "residual"  # "absolute" (Gaussian over s_z) | "residual" (s + Delta) | "categorical"
    ti_entry: str = "nearest"  # categorical: a region's g^TI = its entry nearest the agent | its "medoid"
    ti_goal_clip: bool = True  # g itself is the TI target when the own trajectory reaches g before s_z
    te_expectile: float = 0.7
    te_reward: str = "negative"  # "negative": HIQL's -1 per step over the macro-step; "paper": Eq. 9's {0, 1}
    # ablations (Section 4.3, App. G.3)
    cross_trajectory: bool = True  # False = RD-HRL-CU
    ti_target: str = "region-h"  # "next-entry" (Eq. 10 literally) | "region-h" | "2H" (RD-HRL-TRE)
    use_high_policy: bool = True  # False = RD-HRL-HP
    ti_advantage: str = "te"  # "te" | "value" (RD-HRL-TE)
    use_ti: bool = True  # False = RD-HRL-TI
    # acting (the paper is silent; see the module docstring)
    ti_hold_steps: int | None = None  # keep g^TI up to this many steps; None = H; 0 = re-plan every step
    ti_reached_steps: float = 5.0  # with ti_hold_steps > 0: re-plan once V says g^TI is this near
    direct_goal_steps: int | None = 0  # g replaces g^TI when V says g is this near; None = 2H; 0 = never

    def __post_init__(self) -> None:  # a bad value fails where the config is made (e.g. --set), in one line
        validate(self)


def validate(cfg: RDHRLConfig) -> None:
    named_set = cfg.cluster_features.startswith(SUITE_FEATURES) and len(cfg.cluster_features) > len(SUITE_FEATURES)
    if cfg.cluster_features not in CLUSTER_FEATURES and not named_set:
        raise HarnessError(
            f"cluster_features must be one of {', '.join(CLUSTER_FEATURES)} or {SUITE_FEATURES}NAME (a feature set "
            f"the suite declares); got {cfg.cluster_features!r}"
        )
    for name, value, valid in (
        ("ti_target", cfg.ti_target, TI_TARGETS),
        ("ti_head", cfg.ti_head, TI_HEADS),
        ("ti_weighting", cfg.ti_weighting, TI_WEIGHTINGS),
        ("ti_entry", cfg.ti_entry, TI_ENTRIES),
    ):
        if value not in valid:
            raise HarnessError(f"{name} must be one of {', '.join(valid)}; got {value!r}")
    if cfg.ti_head == "categorical" and cfg.ti_target == "2H":
        raise HarnessError("ti_head='categorical' chooses among regions; ti_target='2H' is not one (use 'residual')")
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


def tre_tables(
    labels: np.ndarray, episode_ends: np.ndarray, n_clusters: int, min_future_clusters: int, waysteps: int
) -> tuple[dict[str, np.ndarray], dict, Skeleton]:
    """From cluster ids c_{s_t}: FDI (Eq. 6), Z, skeletons, the region index and the TI targets."""
    fdi = future_diversity_index(labels, episode_ends, n_clusters)
    mask = transition_region_mask(fdi, n_clusters, min_future_clusters)
    if not mask.any():
        most = int(future_cluster_counts(fdi, n_clusters).max())
        raise HarnessError(
            f"TRE found no transition region (N={n_clusters}, min_future_clusters={min_future_clusters}: "
            f"no cluster has more than {most} future clusters); set min_future_clusters <= {most} "
            "or change n_clusters"
        )
    skeleton = extract_skeletons(labels, mask, episode_ends)
    te_start = skeleton.entry_index[skeleton.has_next_entry[skeleton.entry_index]]
    if len(te_start) == 0:
        raise HarnessError(
            f"no trajectory enters two transition regions (N={n_clusters}, min_future_clusters="
            f"{min_future_clusters}); change n_clusters or lower min_future_clusters"
        )
    index = build_region_index(labels, skeleton, n_clusters)
    far_index, far_valid = far_region_entries(skeleton, episode_ends, waysteps)
    regions = np.flatnonzero(mask)
    region_class = np.full(n_clusters, -1, np.int32)
    region_class[regions] = np.arange(len(regions), dtype=np.int32)
    tables = {
        "labels": np.asarray(labels, np.int32),
        "next_entry_index": skeleton.next_entry_index,
        "has_next_entry": skeleton.has_next_entry,
        "far_entry_index": far_index,  # first entry of another region >= H steps ahead (region-h)
        "far_entry_valid": far_valid,
        "region_class": region_class,  # cluster id -> index into Z (categorical TI), -1 outside Z
        "te_start_index": te_start.astype(np.int32),  # entry steps t1 with a next entry on their trajectory
        "region_entry_ptr": index.region_entry_ptr,
        "region_entry_idx": index.region_entry_idx,
    }
    info = {
        "n_clusters": int(n_clusters),
        "n_regions": int(mask.sum()),
        "n_entries": len(skeleton.entry_index),
        "n_te_starts": len(te_start),
        "regions": regions.tolist(),
        "fdi": fdi.tolist(),
    }
    return tables, info, skeleton


def cluster_dims(dataset: GoalDataset, config: RDHRLConfig) -> list[int]:
    """The observation dims K-Means (Eq. 5) sees. "goal": the suite's goal dims (all where goals are
    full states, as on antmaze); "full": all; "xy": POSITION_DIMS, the agent's position in a maze
    dataset, so blocks are places, not joint configurations; "suite:NAME": the dims the suite lists under NAME
    in the dataset's meta["feature_sets"] (e.g. manipspace's objects, not the arm)."""
    if config.cluster_features.startswith(SUITE_FEATURES):
        name = config.cluster_features[len(SUITE_FEATURES) :]
        sets = dataset.meta.get("feature_sets") or {}
        if name not in sets:
            raise HarnessError(
                f"cluster_features={config.cluster_features!r}: this dataset declares no feature set {name!r} "
                f"(it declares: {', '.join(sets) or 'none'})"
            )
        return [int(d) for d in sets[name]]
    if config.cluster_features == "xy":
        if maze_of(dataset.meta) is None:
            raise HarnessError(
                f"cluster_features='xy' needs a maze dataset (observation dims {POSITION_DIMS} = the agent's x-y); "
                "use 'goal'"
            )
        return list(POSITION_DIMS)
    return dataset.goal_index.tolist() if config.cluster_features == "goal" else list(range(dataset.obs_dim))


def prepare(dataset: GoalDataset, config: RDHRLConfig) -> Prepared:
    """TRE: features -> K-Means (Eq. 5, N fixed or by App. C) -> FDI (Eq. 6) -> Z -> skeletons,
    plus each region's representative entry state (the categorical TI's g^TI for that region)."""
    obs = dataset.observations
    dims = cluster_dims(dataset, config)
    features = obs[:, dims]
    auto = {}
    n = config.n_clusters
    if n is None:
        n, wcss = choose_n_clusters(features, config.n_clusters_candidates, config.tre_seed)
        auto = {"n_clusters_candidates": list(config.n_clusters_candidates), "wcss": wcss.tolist()}
    clustering = cluster_states(features, n, config.tre_seed)
    tables, info, skeleton = tre_tables(
        clustering.labels, dataset.episode_ends, n, config.min_future_clusters, config.waysteps
    )
    medoids = region_medoids(features, skeleton, np.asarray(info["regions"]))
    goal_dims = dataset.goal_index.tolist()
    info = {
        **info,
        **auto,
        "region_states": obs[medoids].astype(np.float32),
        "entry_states": obs[skeleton.entry_index].astype(np.float32),  # every region entry of the data
        "entry_class": tables["region_class"][skeleton.entry_region],
        "goal_dims": goal_dims,
        "cluster_dims": dims,
        "cluster_centers": clustering.centers.astype(np.float32),
        "region_class": tables["region_class"],
    }
    return Prepared(tables=tables, info=info)


def report_prepared(dataset: GoalDataset, prepared: Prepared, config: RDHRLConfig, out: Path) -> str:
    """Paper Fig. 4 for exactly the regions training uses (clusters, Z, region representatives),
    written to `out`, and describe_prepared's summary."""
    info = prepared.info
    mask = np.zeros(info["n_clusters"], bool)
    mask[info["regions"]] = True
    dims = plane_dims(dataset)
    written = plot_regions(
        dataset.observations[:, dims],
        np.asarray(prepared.tables["labels"]),
        mask,
        maze_of(dataset.meta),
        out,
        representatives=np.asarray(info["region_states"])[:, dims],
    )
    return describe_prepared(prepared, config) + "\n" + "\n".join(f"wrote {p}" for p in written)


def describe_prepared(prepared: Prepared, config: RDHRLConfig) -> str:
    """One paragraph on TRE's output: N, |Z|, the FDI histogram, entries and TI target coverage."""
    info, tables = prepared.info, prepared.tables
    n = info["n_clusters"]
    counts = future_cluster_counts(info["fdi"], n)
    hist = ", ".join(f"{k}: {v}" for k, v in zip(*np.unique(counts, return_counts=True)))
    lines = [
        f"N = {n} clusters, |Z| = {info['n_regions']} transition regions (FDI*N+2 >= {config.min_future_clusters})",
        f"future clusters per cluster (FDI*N+2): {hist}",
        f"{info['n_entries']} region entries, {info['n_te_starts']} TE start states",
        f"steps with a next entry: {np.mean(tables['has_next_entry']):.1%}; with an entry of another region "
        f">= H={config.waysteps} steps ahead: {np.mean(tables['far_entry_valid']):.1%}",
    ]
    if "wcss" in info:
        lines.insert(
            0,
            "WCSS curve: " + ", ".join(f"N={c}: {w:.4g}" for c, w in zip(info["n_clusters_candidates"], info["wcss"])),
        )
    return "\n".join(lines)


# ---------------------------------------------------------------- networks


@dataclass(frozen=True)
class RDNets:
    hier: hiql.HierarchicalNets  # V, pi^h, pi^l exactly as HIQL / HGCBC
    te: GoalValue  # twin TE(s, g) on [s, g]
    ti: GaussianHead | None  # TI(g^TI | s, g): a mean over the observation, or logits over Z + {g}


@cache
def networks(cfg: RDHRLConfig, obs_dim: int, action_dim: int, n_regions: int) -> RDNets:
    ti_out = n_regions + 1 if cfg.ti_head == "categorical" else obs_dim
    return RDNets(
        hier=hiql.networks(cfg, obs_dim, action_dim),
        te=GoalValue(cfg.te_hidden_dims, ensemble=2, layer_norm=cfg.layer_norm, rep_dim=None),
        ti=GaussianHead(cfg.ti_hidden_dims, ti_out) if cfg.use_ti else None,
    )


def state_networks(state: AgentState) -> RDNets:
    return networks(state.config, state.obs_dim, state.action_dim, state.constants["region_states"].shape[0])


def init(key: jax.Array, spec: Spec, config: RDHRLConfig) -> AgentState:
    region_states = jnp.asarray(spec.prepared.get("region_states", np.zeros((0, spec.obs_dim))), jnp.float32)
    goal_dims = jnp.asarray(spec.prepared.get("goal_dims", range(spec.obs_dim)), jnp.int32)
    dims = jnp.asarray(spec.prepared.get("cluster_dims", goal_dims), jnp.int32)
    nets = networks(config, spec.obs_dim, spec.action_dim, region_states.shape[0])
    k_hier, k_te, k_ti = jax.random.split(key, 3)
    params = hiql.init_params(k_hier, nets.hier, spec.obs_dim, spec.action_dim, config)
    obs = jnp.zeros((1, spec.obs_dim))
    params["te"] = nets.te.init(k_te, obs, obs)
    if nets.ti is not None:
        params["ti"] = nets.ti.init(k_ti, obs, obs)
    entries = jnp.asarray(spec.prepared.get("entry_states", region_states), jnp.float32)
    entry_class = np.asarray(spec.prepared.get("entry_class", np.arange(region_states.shape[0])))
    constants = {
        "region_states": region_states,
        "goal_dims": goal_dims,
        "cluster_dims": dims,
        "cluster_centers": jnp.asarray(spec.prepared.get("cluster_centers", np.zeros((0, len(dims)))), jnp.float32),
        "region_class": jnp.asarray(spec.prepared.get("region_class", np.zeros(0)), jnp.int32),
        "entry_states": entries,
        "entry_features": entries[:, dims],
        "entry_by_class": jnp.asarray(entries_by_class(entry_class, region_states.shape[0])),
    }
    return new_state(params, ["value", "te"], config.lr, config, spec.obs_dim, spec.action_dim, constants=constants)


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
    goal = mixed_goals(
        k_goal, t1, tables, s.value_p_curgoal, s.value_p_trajgoal, s.value_p_randomgoal, s.value_geom_sample, s.discount
    )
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
        "te_indices": t1,
        "te_next_entry": t2_own,
        "te_target_index": t2,
        "te_goal_index": goal,
    }


def te_rewards(goal_offset: jax.Array, d: jax.Array, reached: jax.Array, cfg: RDHRLConfig) -> jax.Array:
    """Macro-step reward: Eq. 9's indicator ("paper"), or HIQL's -1 per step summed over the k steps
    until the goal (k = goal - t1 if reached, else d): -(1 - gamma^k) / (1 - gamma) ("negative")."""
    if cfg.te_reward == "paper":
        return reached
    k = jnp.where(reached > 0, goal_offset, d).astype(jnp.float32)
    return -(1.0 - jnp.power(cfg.discount, k)) / (1.0 - cfg.discount)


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
    n_regions = tables["region_class"].max() + 1
    region = tables["region_class"][tables["labels"][z]]
    label = jnp.where(to_goal, n_regions, jnp.maximum(region, 0))  # class of the categorical head
    if cfg.ti_head == "categorical":
        valid = valid & (to_goal | (region >= 0))  # only regions (and g) are classes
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


def sample(key: jax.Array, tables: Tables, config: RDHRLConfig) -> dict:
    k_hiql, k_te = jax.random.split(key)
    batch = hierarchical_batch(k_hiql, tables, config.batch_size, config.sampling())
    batch.update(te_batch(k_te, tables, config))
    if config.use_ti:
        batch.update(ti_batch(batch, tables, config))
    return batch


# ---------------------------------------------------------------- losses


def te_values(nets: RDNets, te_params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    return nets.te.apply(te_params, obs, goals).mean(0)


def te_loss(params: dict, target_params: dict, nets: RDNets, batch: dict, cfg: RDHRLConfig) -> tuple[jax.Array, dict]:
    """Eq. 8 through HIQL's own value_loss: expectile loss on the twin TE, min/mean of the target TE."""
    te_view = {
        "observations": batch["te_observations"],
        "next_observations": batch["te_next_observations"],
        "value_goals": batch["te_goals"],
        "rewards": batch["te_rewards"],
        "masks": batch["te_masks"],
    }
    loss, m = hiql.value_loss(
        params,
        target_params,
        dataclasses.replace(nets.hier, value=nets.te),
        te_view,
        dataclasses.replace(cfg, expectile=cfg.te_expectile),
    )
    return loss, {
        "te_loss": loss,
        "te_mean": m["v_mean"],
        "te_adv_mean": m["adv_mean"],
        "te_cross_frac": batch["te_cross"].mean(),
        "te_distance": batch["te_distance"].mean(),
    }


def ti_head_output(state: AgentState, params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    """The TI head's raw output: the Gaussian mean of g^TI (absolute), s + Delta (residual), or
    logits over Z + {g} (categorical)."""
    out = state_networks(state).ti.apply(params, obs, goals)
    return obs + out if state.config.ti_head == "residual" else out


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


def ti_choice(state: AgentState, obs: jax.Array, goals: jax.Array, classes: jax.Array) -> jax.Array:
    """g^TI for categorical `classes` at `obs`: a state of the chosen region (`ti_entry`), or g (last class)."""
    n = state.constants["region_states"].shape[0]
    regions = jnp.minimum(classes, n - 1)
    if state.config.ti_entry == "nearest":
        entry = nearest_entry(state, obs, regions)
    else:
        entry = medoid_entry(state, regions)
    return jnp.where((classes == n)[..., None], goals, entry)


def ti_prediction(state: AgentState, obs: jax.Array, out: jax.Array, goals: jax.Array) -> jax.Array:
    """The most likely g^TI (the mean, or the state of the arg-max class)."""
    if state.config.ti_head == "categorical":
        return ti_choice(state, obs, goals, jnp.argmax(out, -1))
    return out


def ti_weights(adv: jax.Array, distance: jax.Array, cfg: RDHRLConfig) -> jax.Array:
    """Eq. 10's AWR weight: exp(beta^d A^TI) ("beta-d"), or exp(ti_alpha A^TI / d) ("per-step": the
    advantage per step of the macro-step, so far and near right-way targets are weighed alike);
    clipped at 100 as HIQL's."""
    d = jnp.maximum(distance, 1).astype(jnp.float32)
    beta = cfg.high_alpha if cfg.ti_alpha is None else cfg.ti_alpha
    if cfg.ti_weighting == "per-step":
        return awr_weights(adv / d, beta)
    return awr_weights(adv, jnp.minimum(jnp.power(beta, d), TI_TEMPERATURE_CAP))


def masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    return (x * mask).sum() / jnp.maximum(mask.sum(), 1.0)


def ti_loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    """Eq. 10: AWR on s_z with weight ti_weights(A^TI), A^TI = TE(s_z, g) - TE(s_t, g) (or V), over the
    samples that have a target; and the diagnostics of TI's quality on them."""
    cfg, nets = state.config, state_networks(state)
    obs, goals, s_z, mask = batch["observations"], batch["high_actor_goals"], batch["ti_targets"], batch["ti_valid"]
    b = obs.shape[0]
    stacked = hiql.pairs((s_z, goals), (obs, goals))
    if cfg.ti_advantage == "te":
        v = te_values(nets, jax.lax.stop_gradient(params["te"]), *stacked)
    else:
        v = hiql.goal_values(nets.hier, jax.lax.stop_gradient(params["value"]), *stacked)
    adv = v[:b] - v[b:]
    adv_weights = ti_weights(adv, batch["ti_distance"], cfg)
    to_goal = batch["ti_to_goal"] * mask
    out = ti_head_output(state, params["ti"], obs, goals)
    extra = {}
    if cfg.ti_head == "categorical":
        weights = jnp.where(to_goal > 0, 1.0, adv_weights)  # class g: no advantage (see the docstring)
        log_prob = jnp.take_along_axis(jax.nn.log_softmax(out), batch["ti_label"][:, None], -1)[:, 0]
        extra = entry_errors(state, obs, s_z, batch["ti_label"], mask * (1.0 - to_goal))
    else:
        weights = adv_weights
        log_prob = gaussian_log_prob(out, s_z)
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
    n = state.constants["region_states"].shape[0]
    regions = jnp.minimum(label, n - 1)
    return {
        f"ti_{name}_entry_error": masked_mean(jnp.linalg.norm((entry - s_z)[:, dims], axis=-1), rows)
        for name, entry in (("nearest", nearest_entry(state, obs, regions)), ("medoid", medoid_entry(state, regions)))
    }


def rdhrl_loss(params: dict, state: AgentState, batch: dict) -> tuple[jax.Array, dict]:
    cfg, nets = state.config, state_networks(state)
    if cfg.use_ti:  # Eq. 3 with g := s_z: target s_{min(t+H, z)}, A^h = V(s_{t+H}, s_z) - V(s_t, s_z)
        loss, metrics = hiql.actor_losses(
            params, nets.hier, batch, cfg, batch["ti_high_goals"], batch["subgoal_targets"]
        )
        ti, ti_metrics = ti_loss(params, state, batch)
        loss, metrics = loss + ti, {**metrics, **ti_metrics}
    else:  # RD-HRL-TI (App. G.3): HIQL's goals, A^h = TE(s_{t+H}, g) - TE(s_t, g)
        goals, targets = batch["high_actor_goals"], batch["high_actor_targets"]
        b = goals.shape[0]
        v = te_values(
            nets, jax.lax.stop_gradient(params["te"]), *hiql.pairs((targets, goals), (batch["observations"], goals))
        )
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


def decision_target(
    state: AgentState,
    obs: jax.Array,
    goal: jax.Array,
    key: jax.Array,
    temperature: jax.Array | float,
    exclude: jax.Array | None = None,
) -> tuple[jax.Array, jax.Array]:
    """g^TI ~ TI(. | s, g) (Eq. 7; the mean or arg-max class at temperature 0), or g itself where
    V says g is within direct_goal_steps; and the chosen class (categorical: a region, |Z| = g;
    -1 for the Gaussian heads). `exclude` (categorical): a region class per row that may not be
    chosen (-1: none), the region last entered, as in training's "region-h" targets."""
    cfg = state.config
    out = ti_head_output(state, state.params["ti"], obs, goal)
    n = state.constants["region_states"].shape[0]
    if cfg.ti_head == "categorical":
        if exclude is not None:
            out = jnp.where(jnp.arange(out.shape[-1]) == exclude[..., None], -jnp.inf, out)
        sampled = jax.random.categorical(key, out / jnp.maximum(temperature, 1e-6))
        classes = jnp.where(temperature > 0, sampled, jnp.argmax(out, -1))
        g_ti = ti_choice(state, obs, goal, classes)
    else:
        classes = jnp.full(obs.shape[:-1], -1, jnp.int32)
        g_ti = gaussian_sample(key, out, temperature)
    limit = 2 * cfg.waysteps if cfg.direct_goal_steps is None else cfg.direct_goal_steps
    if limit > 0:
        near = steps_to_goal(state, obs, goal) <= limit
        g_ti = jnp.where(near[..., None], goal, g_ti)
        classes = jnp.where(near & (classes >= 0), n, classes)
    return g_ti, classes


def act_init(state: AgentState, obs: jax.Array, goal: jax.Array) -> dict[str, jax.Array]:
    """Per-episode memory: the held g^TI and its class (-1: a Gaussian head's), how many steps it has
    been held (full: plan at once) and the region class last entered (-1: none yet)."""
    return {
        "target": jnp.asarray(goal, jnp.float32),
        "target_class": jnp.full(obs.shape[:1], -1, jnp.int32),
        "age": jnp.full(obs.shape[:1], max(hold_steps(state.config), 1), jnp.int32),
        "last_region": jnp.full(obs.shape[:1], -1, jnp.int32),
    }


def region_of(state: AgentState, obs: jax.Array) -> jax.Array:
    """The region class of each observation's nearest cluster centre (Eq. 5), -1 outside Z."""
    features = obs[..., state.constants["cluster_dims"]]
    centers = state.constants["cluster_centers"]
    cluster = jnp.argmin(jnp.square(features[..., None, :] - centers).sum(-1), axis=-1)
    return state.constants["region_class"][cluster]


def hold_steps(cfg: RDHRLConfig) -> int:
    return cfg.waysteps if cfg.ti_hold_steps is None else cfg.ti_hold_steps


def reached(state: AgentState, memory: dict, obs: jax.Array, here: jax.Array) -> jax.Array:
    """Whether the held g^TI counts as reached. Categorical: the agent is in the region it chose
    (`here`, its region in the cluster features); Gaussian heads: V says g^TI is within
    ti_reached_steps."""
    if state.config.ti_head == "categorical":
        return (here >= 0) & (here == memory["target_class"])
    return steps_to_goal(state, obs, memory["target"]) <= state.config.ti_reached_steps


def act_step(
    state: AgentState, memory: dict, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: jax.Array | float
) -> tuple[jax.Array, dict, dict[str, jax.Array]]:
    """Eq. 7 / Algorithm 2 with a held decision-level target (App. E, Fig. 5: a new g^TI once the
    old one is reached): re-plan g^TI when ti_hold_steps have passed (which also ends a stall) or,
    with holding, once the held g^TI is `reached`; then g^h = pi^h(s, g^TI), a = pi^l(s, g^h).
    ti_hold_steps = 0 re-plans every step. The categorical TI never re-chooses the region the
    agent last entered (training's "region-h" targets never are that region)."""
    cfg = state.config
    if not cfg.use_ti:  # RD-HRL-TI: HIQL's acting on the task goal
        return hiql.act_towards(state, obs, goal, key, temperature), memory, {}
    k_ti, k_act = jax.random.split(key)
    categorical = cfg.ti_head == "categorical"
    here = region_of(state, obs) if categorical else None
    replan = memory["age"] >= hold_steps(cfg)
    if hold_steps(cfg) > 0 and (categorical or cfg.ti_reached_steps > 0):
        replan = replan | reached(state, memory, obs, here)
    last = jnp.where(here >= 0, here, memory["last_region"]) if categorical else memory["last_region"]
    planned, classes = decision_target(state, obs, goal, k_ti, temperature, last if categorical else None)
    target = jnp.where(replan[:, None], planned, memory["target"])
    memory = {
        "target": target,
        "target_class": jnp.where(replan, classes, memory["target_class"]),
        "age": jnp.where(replan, 1, memory["age"] + 1),
        "last_region": last,
    }
    if cfg.use_high_policy:
        actions = hiql.act_towards(state, obs, target, k_act, temperature)
    else:  # RD-HRL-HP: pi^l directly on phi(s, g^TI) (the raw g^TI where there is no representation)
        rep = hiql.representation(state_networks(state).hier, state.params["value"], obs, target)
        actions = hiql.act_low(state, obs, rep, k_act, temperature)
    return actions, memory, {"g^TI": target}


def act(
    state: AgentState, obs: jax.Array, goal: jax.Array, key: jax.Array, temperature: jax.Array | float
) -> jax.Array:
    """One step of act_step from a fresh memory (g^TI planned now); a single observation works too."""
    if obs.ndim == 1:
        return act(state, obs[None], goal[None], key, temperature)[0]
    return act_step(state, act_init(state, obs, goal), obs, goal, key, temperature)[0]


# ---------------------------------------------------------------- plugins


# The config fields `prepare` (TRE) reads: cells that agree on them share one K-Means / TRE result.
PREPARE_READS = (
    "cluster_features",
    "n_clusters",
    "n_clusters_candidates",
    "tre_seed",
    "min_future_clusters",
    "waysteps",
)


def _algorithm(
    name: str,
    display_name: str,
    description: str,
    paper: RDHRLConfig,
    families: tuple[str, ...] = ("hierarchical", "hierarchical-awr", "rdhrl"),
) -> Algorithm:
    return Algorithm(
        name=name,
        display_name=display_name,
        description=description,
        configs=profiles(paper),
        init=init,
        update=update,
        act=act,
        sample=sample,
        prepare=prepare,
        act_init=act_init,
        act_step=act_step,
        report_prepared=report_prepared,
        prepare_reads=PREPARE_READS,
        families=families,
    )


RDHRL = _algorithm(
    "rdhrl",
    "RD-HRL",
    "RD-HRL: HIQL + TRE transition regions, TE region value, TI decision-level targets",
    RDHRLConfig(),
)
RDHRL_PAPER = _algorithm(
    "rdhrl-paper",
    "RD-HRL (literal)",
    "RD-HRL read literally: TI = Gaussian over the next region entry (episode end if none), "
    "weight exp(beta^d A), Eq. 9's {0,1} TE reward, re-planned every step",
    RDHRLConfig(
        ti_target="next-entry",
        ti_goal_clip=False,
        ti_head="absolute",
        ti_weighting="beta-d",
        ti_alpha=None,  # beta = the task's AWR temperature (Eq. 10's beta is Eq. 3's)
        te_reward="paper",
        ti_hold_steps=0,
    ),
)
RDHRL_TRE = _algorithm(
    "rdhrl-tre",
    "RD-HRL-TRE",
    "RD-HRL-TRE: TI learns s_{t+2H} instead of transition regions",
    RDHRLConfig(ti_target="2H", ti_head="residual"),
)  # s_{t+2H} is no region: a state head
RDHRL_HP = _algorithm(
    "rdhrl-hp",
    "RD-HRL-HP",
    "RD-HRL-HP: no high-level policy; pi^l receives phi(s, g^TI)",
    RDHRLConfig(use_high_policy=False),
)
RDHRL_TE = _algorithm(
    "rdhrl-te", "RD-HRL-TE", "RD-HRL-TE: TI advantage from V instead of TE", RDHRLConfig(ti_advantage="value")
)
RDHRL_CU = _algorithm(
    "rdhrl-cu", "RD-HRL-CU", "RD-HRL-CU: TE without cross-trajectory updates", RDHRLConfig(cross_trajectory=False)
)
RDHRL_TI = _algorithm(
    "rdhrl-ti", "RD-HRL-TI", "RD-HRL-TI: no TI; HIQL's pi^h trained with the TE advantage", RDHRLConfig(use_ti=False)
)
RDHGCBC = _algorithm(
    "rdhgcbc",
    "RD-HGCBC",
    "RD-HGCBC: HGCBC + the reliability-driven decision mechanism (TI/TE)",
    RDHRLConfig(low_alpha=0.0, high_alpha=0.0, rep_dim=None, train_value=False, high_p_randomgoal=0.0),
    families=("hierarchical", "rdhrl"),  # HGCBC's base: no value, AWR temperatures 0
)
