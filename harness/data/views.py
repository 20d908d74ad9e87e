"""Human-facing views of a dataset: statistics, a trajectory plot, the transition-region picture."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.data.dataset import GoalDataset


def describe(dataset: GoalDataset) -> str:
    lengths = np.diff(np.concatenate([[-1], np.flatnonzero(dataset.episode_ends)]))
    lines = [
        f"source        {dataset.meta.get('source', dataset.meta.get('task', '?'))}",
        f"transitions   {dataset.size}",
        f"episodes      {dataset.num_episodes} (length min {lengths.min()}, mean {lengths.mean():.1f}, "
        f"max {lengths.max()})",
        f"obs dim       {dataset.obs_dim}",
        f"action dim    {dataset.action_dim}",
        f"goal dims     {dataset.goal_index.tolist()}",
        f"goal range    min {np.round(dataset.goals(dataset.observations).min(0), 2).tolist()} "
        f"max {np.round(dataset.goals(dataset.observations).max(0), 2).tolist()}",
        f"extras        {', '.join(sorted(dataset.extras)) or '-'}",
    ]
    return "\n".join(lines)


def draw_maze_walls(ax: object, maze_map: object, unit: float = 4.0, offset: float = 4.0) -> None:
    """Grey squares for the wall cells (maze_map == 1); cell (i, j) is centred at (j*unit - offset, i*unit - offset)."""
    from matplotlib.patches import Rectangle

    for i, j in zip(*np.nonzero(np.asarray(maze_map) == 1)):
        ax.add_patch(Rectangle((j * unit - offset - unit / 2, i * unit - offset - unit / 2), unit, unit,
                               facecolor="0.6", edgecolor="none"))


def plot_dataset(dataset: GoalDataset, out: Path, max_episodes: int = 200, seed: int = 0) -> Path:
    """Maze walls and the xy (first two goal dims) of up to `max_episodes` trajectories."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 6))
    ax = fig.add_subplot()
    if dataset.meta.get("maze_map") is not None:
        draw_maze_walls(ax, dataset.meta["maze_map"], dataset.meta.get("maze_unit", 4.0),
                        dataset.meta.get("maze_offset", 4.0))
    xy = dataset.goals(dataset.observations)[:, :2]
    starts = dataset.start_index
    ends = np.flatnonzero(dataset.episode_ends)
    chosen = np.random.default_rng(seed).permutation(len(ends))[:max_episodes]
    colors = matplotlib.colormaps["viridis"](np.linspace(0, 1, len(chosen)))
    for color, e in zip(colors, chosen):
        seg = xy[starts[ends[e]]: ends[e] + 1]
        ax.plot(seg[:, 0], seg[:, 1], lw=0.6, alpha=0.7, color=color)
    ax.set_aspect("equal")
    ax.set_title(f"{dataset.meta.get('task', '')}: {len(chosen)} of {len(ends)} episodes")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120, bbox_inches="tight")
    return out


def regions_report(dataset: GoalDataset, out: Path, n_clusters: str, min_future_clusters: int, seed: int) -> str:
    """Cluster the goal-space states (Eq. 5), compute FDI (Eq. 6), draw Z as in the paper's Fig. 4."""
    from algorithms.common import transition_regions as tre

    features = dataset.goals(dataset.observations)
    lines = []
    if n_clusters == "auto":
        candidates = [10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
        n, wcss = tre.choose_n_clusters(features, candidates, seed)
        lines.append("WCSS curve: " + ", ".join(f"N={c}: {w:.4g}" for c, w in zip(candidates, wcss)))
    else:
        n = int(n_clusters)
    clustering = tre.cluster_states(features, n, seed)
    fdi = tre.future_diversity_index(clustering.labels, dataset.episode_ends, n)
    mask = tre.transition_region_mask(fdi, n, min_future_clusters)
    counts = np.rint(fdi * n + 2).astype(int)
    hist = {int(k): int(v) for k, v in zip(*np.unique(counts, return_counts=True))}
    tre.plot_regions(features[:, :2], clustering.labels, mask, dataset.meta.get("maze_map"), out,
                     dataset.meta.get("maze_unit", 4.0), dataset.meta.get("maze_offset", 4.0))
    lines += [
        f"N = {n} clusters, |Z| = {int(mask.sum())} transition regions (FDI*N+2 >= {min_future_clusters})",
        "future clusters per cluster (FDI*N+2): " + ", ".join(f"{k}: {v}" for k, v in hist.items()),
        f"wrote {out}",
    ]
    return "\n".join(lines)
