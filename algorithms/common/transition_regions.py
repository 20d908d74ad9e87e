"""Transition Region Extraction (TRE), RD-HRL Section 3.1 and Appendix C.

Pipeline: cluster the states into N blocks (Eq. 5, N chosen by the WCSS third-difference rule of
Appendix C, Eq. 12), score each block by its Future Diversity Index (Eq. 6), keep the blocks with
enough distinct one-step futures as transition regions Z, then cut every trajectory into its
skeleton tau_hat = (..., z_i, z_{i+1}, ...) of region visits (Section 3.2, used by Eq. 8 and 10).

Pure numpy + scikit-learn: the outputs are plain integer arrays that JAX code can index directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from sklearn.cluster import KMeans, MiniBatchKMeans

if TYPE_CHECKING:
    from harness.data.maze import Maze

N_INIT = 3
MINIBATCH_SIZE = 4096
WCSS_CHUNK = 1 << 18  # rows per chunk when summing squared distances (bounds the temporary's memory)


@dataclass(frozen=True)
class Clustering:
    """Result of Eq. (5): cluster id c_{s_t} of every state, the centroids mu_i, and WCSS (Eq. 12)."""

    labels: np.ndarray  # (n,) int32, 0 <= c_{s_t} < N
    centers: np.ndarray  # (N, d)
    wcss: float


def within_cluster_sum_of_squares(features: np.ndarray, labels: np.ndarray, centers: np.ndarray) -> float:
    """Eq. (12): WCSS = sum_i sum_{s in C_i} ||s - mu_i||^2, accumulated in float64 over row chunks."""
    total = 0.0
    for lo in range(0, len(features), WCSS_CHUNK):
        diff = np.asarray(features[lo : lo + WCSS_CHUNK], dtype=np.float64) - centers[labels[lo : lo + WCSS_CHUNK]]
        total += float(np.einsum("ij,ij->", diff, diff))
    return total


def _kmeans(n_clusters: int, seed: int, minibatch: bool) -> KMeans | MiniBatchKMeans:
    if minibatch:
        return MiniBatchKMeans(n_clusters, random_state=seed, n_init=N_INIT, batch_size=MINIBATCH_SIZE)
    return KMeans(n_clusters, n_init=N_INIT, random_state=seed)


def cluster_states(
    features: np.ndarray,
    n_clusters: int,
    seed: int,
    minibatch: bool = True,
    max_samples: int | None = 200_000,
) -> Clustering:
    """Eq. (5): C = K-Means({s | s ~ D}, N) (mini-batch K-Means of Sculley (2010) by default).

    With more than `max_samples` rows the centroids are fitted on a seeded uniform subsample
    (without replacement); every row is then assigned to its nearest centroid and WCSS (Eq. 12) is
    computed on all rows.
    """
    features = np.asarray(features)
    fit_rows = features
    if max_samples is not None and len(features) > max_samples:
        rng = np.random.default_rng(seed)
        fit_rows = features[np.sort(rng.choice(len(features), size=max_samples, replace=False))]
    model = _kmeans(n_clusters, seed, minibatch).fit(fit_rows)
    labels = model.predict(features).astype(np.int32)
    centers = np.asarray(model.cluster_centers_)
    return Clustering(labels=labels, centers=centers, wcss=within_cluster_sum_of_squares(features, labels, centers))


def future_diversity_index(labels: np.ndarray, episode_ends: np.ndarray, n_clusters: int) -> np.ndarray:
    """Eq. (6): FDI(c) = (|{c_{s_{t+1}} : s_t in c, s_{t+1} in D}| - 2) / N for every cluster c.

    The successor set counts c itself (staying in the block) and is built only from pairs
    (s_t, s_{t+1}) inside one episode: for the last transition of an episode the successor is that
    transition's next observation, which is not clustered, so those t are skipped (never paired
    with the first state of the following episode). A cluster with no counted transition has
    FDI = -2/N.
    """
    labels = np.asarray(labels, dtype=np.int64)
    episode_ends = np.asarray(episode_ends, dtype=bool)
    t = np.flatnonzero(~episode_ends[:-1])  # s_{t+1} = observations[t+1] is in t's episode
    pairs = np.unique(labels[t] * n_clusters + labels[t + 1])  # distinct (c_{s_t}, c_{s_{t+1}})
    successor_counts = np.bincount(pairs // n_clusters, minlength=n_clusters)
    return (successor_counts - 2) / n_clusters


def future_cluster_counts(fdi: np.ndarray, n_clusters: int) -> np.ndarray:
    """FDI(c) * N + 2: the number of distinct future clusters of each cluster (Eq. 6 inverted)."""
    return np.rint(np.asarray(fdi) * n_clusters).astype(np.int64) + 2


def transition_region_mask(fdi: np.ndarray, n_clusters: int, min_future_clusters: int = 3) -> np.ndarray:
    """Z = {c : FDI(c) * N + 2 >= min_future_clusters}, a (N,) bool mask over cluster ids.

    FDI(c) * N + 2 is the number of distinct future clusters of c (Eq. 6 inverted). The default 3 is
    the paper's Z = {c | FDI(c) > 0} (Section 3.1); Table 11 sweeps 1, 2, 3.
    """
    fdi = np.asarray(fdi)
    if fdi.shape != (n_clusters,):
        raise ValueError(f"fdi has shape {fdi.shape}, expected ({n_clusters},)")
    return future_cluster_counts(fdi, n_clusters) >= min_future_clusters


def third_difference_elbow(candidates: Sequence[int], wcss: np.ndarray) -> int:
    """Appendix C: the candidate N with the maximum third-order difference of the WCSS curve.

    Differences are taken over the candidate index i (not divided by the spacing N_{i+1} - N_i):
        Delta^3 W_i = W_{i+3} - 3 W_{i+2} + 3 W_{i+1} - W_i,   i = 0 .. n-4,
    and Delta^3 W_i is associated with candidate N_{i+2}. Rationale: on a curve that falls steeply
    up to the elbow N_k and is flat after it, the second difference Delta^2 W_j (stencil
    W_j, W_{j+1}, W_{j+2}) peaks at j = k-1, so Delta^3 W_i = Delta^2 W_{i+1} - Delta^2 W_i peaks at
    i = k-2, whose stencil W_{k-2} .. W_{k+1} has the elbow at offset 2. (Associating with N_{i+1}
    returns N_{k-1}, one before the elbow, on well-separated blobs.) Hence N_0, N_1 and N_{n-1} can
    never be chosen; put the expected elbow strictly inside the candidate range.
    """
    candidates = np.asarray(candidates)
    wcss = np.asarray(wcss, dtype=np.float64)
    if len(candidates) < 4 or len(candidates) != len(wcss):
        raise ValueError(f"need >= 4 candidates with one WCSS each, got {len(candidates)} and {len(wcss)}")
    if np.any(np.diff(candidates) <= 0):
        raise ValueError(f"candidates must be strictly increasing, got {candidates.tolist()}")
    third_difference = np.diff(wcss, n=3)  # exactly W_{i+3} - 3W_{i+2} + 3W_{i+1} - W_i
    return int(candidates[int(np.argmax(third_difference)) + 2])


def choose_n_clusters(
    features: np.ndarray,
    candidates: Sequence[int],
    seed: int,
    minibatch: bool = True,
    max_samples: int | None = 200_000,
) -> tuple[int, np.ndarray]:
    """Appendix C: WCSS (Eq. 12) of the K-Means clustering (Eq. 5) for every candidate N, then the
    third-difference elbow (`third_difference_elbow`). Returns (N, wcss per candidate)."""
    wcss = np.array(
        [cluster_states(features, int(n), seed, minibatch, max_samples).wcss for n in candidates],
        dtype=np.float64,
    )
    return third_difference_elbow(candidates, wcss), wcss


@dataclass(frozen=True)
class Skeleton:
    """Per-transition view of the skeletons tau_hat = (..., z_i, z_{i+1}, ...) of all trajectories.

    An entry step is the first step of a visit to a transition region. `entry_index` lists the
    dataset indices of all entry steps in ascending order; episode e's entries are
    entry_index[episode_entry_ptr[e] : episode_entry_ptr[e + 1]].
    """

    in_region: np.ndarray  # (n,) bool: c_{s_t} in Z
    entry: np.ndarray  # (n,) bool: t starts a visit to a region
    # (n,) int32: next entry strictly after t in t's episode (s_z of Eq. 10), else the episode's last index
    next_entry_index: np.ndarray
    has_next_entry: np.ndarray  # (n,) bool
    entry_index: np.ndarray  # (E,) int32, ascending
    entry_region: np.ndarray  # (E,) int32: region id of each entry
    episode_start: np.ndarray  # (num_episodes,) int32: first transition of each episode
    episode_entry_ptr: np.ndarray  # (num_episodes + 1,) int32 CSR pointer into entry_index

    @property
    def num_episodes(self) -> int:
        return len(self.episode_start)

    def episode_skeleton(self, episode_idx: int) -> tuple[np.ndarray, np.ndarray]:
        """tau_hat of one trajectory: (ordered region ids, entry times relative to the episode start)."""
        lo, hi = self.episode_entry_ptr[episode_idx], self.episode_entry_ptr[episode_idx + 1]
        return self.entry_region[lo:hi], self.entry_index[lo:hi] - self.episode_start[episode_idx]


def extract_skeletons(labels: np.ndarray, region_mask: np.ndarray, episode_ends: np.ndarray) -> Skeleton:
    """Skeleton tau_hat of every trajectory (Section 3.2): its ordered visits to transition regions Z.

    entry[t] = in_region[t] and (t starts its episode or c_{s_{t-1}} != c_{s_t} or not in_region[t-1]);
    the last clause is implied by the second (in_region is a function of the label) and kept for
    clarity. next_entry_index[t] is the smallest entry step t' > t within t's episode, i.e. the state
    s_z = s_{t'} where t's own trajectory next enters a region (Eq. 10, d(s_t, s_z) = t' - t).
    """
    labels = np.asarray(labels)
    region_mask = np.asarray(region_mask, dtype=bool)
    episode_ends = np.asarray(episode_ends, dtype=bool)
    n = len(labels)
    if len(episode_ends) != n or not episode_ends[-1]:
        raise ValueError("episode_ends must have one flag per label and end with True")
    ends = np.flatnonzero(episode_ends)
    episode_start = np.concatenate([[0], ends[:-1] + 1])
    is_start = np.zeros(n, dtype=bool)
    is_start[episode_start] = True

    in_region = region_mask[labels]
    prev_labels = np.concatenate([[-1], labels[:-1]])
    prev_in_region = np.concatenate([[False], in_region[:-1]])
    entry = in_region & (is_start | (prev_labels != labels) | ~prev_in_region)

    entry_index = np.flatnonzero(entry)
    steps = np.arange(n)
    end_index = ends[np.searchsorted(ends, steps)]
    following = np.append(entry_index, n)[np.searchsorted(entry_index, steps, side="right")]
    has_next_entry = following <= end_index
    next_entry_index = np.where(has_next_entry, following, end_index)
    return Skeleton(
        in_region=in_region,
        entry=entry,
        next_entry_index=next_entry_index.astype(np.int32),
        has_next_entry=has_next_entry,
        entry_index=entry_index.astype(np.int32),
        entry_region=labels[entry_index].astype(np.int32),
        episode_start=episode_start.astype(np.int32),
        episode_entry_ptr=np.searchsorted(entry_index, np.append(episode_start, n)).astype(np.int32),
    )


def far_region_entries(skeleton: Skeleton, episode_ends: np.ndarray, min_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """For every step t: the first entry step t' >= t + min_steps of t's own episode whose region
    differs from the region t last entered (at or before t), and whether one exists.

    This is the decision-level target of `ti_target="region-h"`: a transition region at least H
    steps ahead, so g^TI is never nearer than pi^h's own horizon, and never a re-entry of the
    region the agent is in (or just left). With no such entry the target is absent: the returned
    index is then the episode's last step and the flag False; callers must mask, not use it.
    """
    episode_ends = np.asarray(episode_ends, dtype=bool)
    n = len(episode_ends)
    ends = np.flatnonzero(episode_ends)
    steps = np.arange(n)
    end_index = ends[np.searchsorted(ends, steps)]
    start_index = np.concatenate([[0], ends[:-1] + 1])[np.searchsorted(ends, steps)]
    entries, regions = skeleton.entry_index.astype(np.int64), skeleton.entry_region.astype(np.int64)
    e = len(entries)
    if e == 0:
        return end_index.astype(np.int32), np.zeros(n, bool)
    # next_diff[j]: the first j' > j whose region differs from entry j's (e if none)
    run_start = np.flatnonzero(np.concatenate([[True], regions[1:] != regions[:-1]]))
    run_of = np.cumsum(np.concatenate([[True], regions[1:] != regions[:-1]])) - 1
    next_run = np.append(run_start, e)[run_of + 1]
    # the region t last entered within its episode (-1 if none yet)
    last = np.searchsorted(entries, steps, side="right") - 1
    has_last = (last >= 0) & (entries[np.maximum(last, 0)] >= start_index)
    current = np.where(has_last, regions[np.maximum(last, 0)], -1)
    j = np.searchsorted(entries, steps + min_steps, side="left")
    j_safe = np.minimum(j, e - 1)
    cand = np.where(regions[j_safe] != current, j_safe, next_run[j_safe])
    valid = (j < e) & (cand < e)
    cand_safe = np.minimum(cand, e - 1)
    valid &= entries[cand_safe] <= end_index
    return np.where(valid, entries[cand_safe], end_index).astype(np.int32), valid


def region_medoids(features: np.ndarray, skeleton: Skeleton, regions: np.ndarray) -> np.ndarray:
    """For each region in `regions`: the dataset index of its entry state nearest (in `features`)
    to the mean of its entry states, a real state that stands for the region (categorical TI)."""
    features = np.asarray(features, dtype=np.float64)
    out = np.empty(len(regions), np.int32)
    for k, r in enumerate(regions):
        idx = skeleton.entry_index[skeleton.entry_region == r]
        f = features[idx]
        out[k] = idx[int(np.argmin(np.square(f - f.mean(0)).sum(1)))]
    return out


@dataclass(frozen=True)
class RegionIndex:
    """Entry states of every region, for the cross-trajectory TE target s_{t_2} in z_2 of Eq. (8).

    CSR layout: the entry steps into region r are
    region_entry_idx[region_entry_ptr[r] : region_entry_ptr[r + 1]] (ascending dataset indices);
    a uniform entry state of r is
    region_entry_idx[ptr[r] + floor(u * (ptr[r + 1] - ptr[r]))] with u ~ U[0, 1). Regions outside Z
    (and clusters without states) have no entries.
    """

    region_entry_ptr: np.ndarray  # (N + 1,) int32
    region_entry_idx: np.ndarray  # (E,) int32

    def entries(self, region: int) -> np.ndarray:
        return self.region_entry_idx[self.region_entry_ptr[region] : self.region_entry_ptr[region + 1]]


def build_region_index(labels: np.ndarray, skeleton: Skeleton, n_clusters: int) -> RegionIndex:
    """Group the skeleton's entry steps by region id (stable, so ascending within a region)."""
    regions = np.asarray(labels)[skeleton.entry_index]
    order = np.argsort(regions, kind="stable")
    counts = np.bincount(regions, minlength=n_clusters)
    return RegionIndex(
        region_entry_ptr=np.concatenate([[0], np.cumsum(counts)]).astype(np.int32),
        region_entry_idx=skeleton.entry_index[order].astype(np.int32),
    )


def plot_regions(
    xy: np.ndarray,
    labels: np.ndarray,
    region_mask: np.ndarray,
    maze: Maze | None,
    path: str | Path,
    max_points: int | None = 200_000,
    seed: int = 0,
    representatives: np.ndarray | None = None,
) -> list[Path]:
    """Figure 4 style plot: states coloured by cluster, transition regions Z drawn bigger with black
    edges and labelled with their cluster id, the maze's walls (if a maze is given) as grey squares, and the
    `representatives` (one xy per region), if given, as red stars.

    At most `max_points` states (seeded subsample) are drawn. Writes `path` with suffix .png, and
    also `path` itself when it ends with .pdf; returns the written paths.
    """
    from matplotlib.figure import Figure  # Agg canvas, no pyplot global state

    from harness.data.views import draw_maze_walls

    xy = np.asarray(xy)
    labels = np.asarray(labels)
    region_mask = np.asarray(region_mask, dtype=bool)
    shown = np.arange(len(xy))
    if max_points is not None and len(xy) > max_points:
        shown = np.sort(np.random.default_rng(seed).choice(len(xy), size=max_points, replace=False))
    in_region = region_mask[labels[shown]]

    fig = Figure(figsize=(8, 8))
    ax = fig.add_subplot()
    if maze is not None:
        draw_maze_walls(ax, maze)
    colours = labels[shown] % 20
    other, region = shown[~in_region], shown[in_region]
    ax.scatter(
        xy[other, 0],
        xy[other, 1],
        c=colours[~in_region],
        cmap="tab20",
        vmin=0,
        vmax=19,
        s=1,
        alpha=0.3,
        linewidths=0,
    )
    ax.scatter(
        xy[region, 0],
        xy[region, 1],
        c=colours[in_region],
        cmap="tab20",
        vmin=0,
        vmax=19,
        s=12,
        edgecolors="black",
        linewidths=0.3,
    )
    for r in np.flatnonzero(region_mask):
        members = xy[labels == r]
        if len(members):
            cx, cy = members.mean(axis=0)
            ax.annotate(str(r), (cx, cy), ha="center", va="center", fontsize=7, fontweight="bold")
    if representatives is not None:  # one real entry state per region (the categorical TI's g^TI)
        ax.scatter(
            representatives[:, 0],
            representatives[:, 1],
            marker="*",
            s=120,
            c="red",
            edgecolors="black",
            linewidths=0.5,
            zorder=5,
            label="region representative",
        )
        ax.legend(loc="upper right", fontsize=7)
    ax.set_aspect("equal")
    ax.set_title(f"{int(region_mask.sum())} transition regions of {len(region_mask)} clusters")

    path = Path(path)
    written = [path.with_suffix(".png")]
    if path.suffix == ".pdf":
        written.append(path)
    for out in written:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=150, bbox_inches="tight")
    return written
