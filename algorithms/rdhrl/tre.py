"""TRE, transition-region extraction (offline, `prepare`; Eq. 5-6, App. C): K-Means blocks of the states,
transition regions Z by FDI, the skeleton tau_hat of every trajectory, the CSR index of region entry states,
the TI targets of every step and one representative entry state per region; `report_prepared` draws them
(Fig. 4).

TRE's K-Means features (`cluster_features`; Eq. 5 says "states", the paper is silent on which): "goal"
(default) = the suite's goal dims, i.e. x-y on pointmaze but the whole 29-D state on antmaze (full-state
goals), where K-Means then splits by joint configuration and a trajectory "enters" a new block every few
steps; "xy" = the agent's position (dims 0-1 of a maze observation), blocks that are places; "suite:NAME" =
the index set NAME the suite declares in its data's meta["feature_sets"] (e.g. manipspace's "task": the
objects' state, not the arm's, so blocks are stages of the task).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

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
from algorithms.rdhrl.config import SUITE_FEATURES, RDHRLConfig
from harness.data.dataset import GoalDataset
from harness.data.maze import POSITION_DIMS, maze_of, plane_dims
from harness.errors import HarnessError
from harness.plugin import Prepared

# The config fields `prepare` (TRE) reads: cells that agree on them share one K-Means / TRE result.
PREPARE_READS = (
    "cluster_features",
    "n_clusters",
    "n_clusters_candidates",
    "tre_seed",
    "min_future_clusters",
    "waysteps",
)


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
        "te_every_index": np.flatnonzero(skeleton.has_next_entry).astype(np.int32),  # any such step (te_starts)
        "entry_steps": skeleton.entry_index,  # every region entry step (TE's and V's error at entries)
        "is_entry": skeleton.entry,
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


def reach_dims(dataset: GoalDataset) -> list[int]:
    """The dims a held g^TI's distance test reads (ti_reached_distance): the agent's x-y (POSITION_DIMS) in a maze
    dataset, whose goals may be full states (the ant's 29), else the suite's goal dims."""
    return list(POSITION_DIMS) if maze_of(dataset.meta) is not None else dataset.goal_index.tolist()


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
        "reach_dims": reach_dims(dataset),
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
