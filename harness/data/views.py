"""Human-facing views of a dataset: statistics, a trajectory plot, the transition-region picture."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.data.dataset import GoalDataset
from harness.data.maze import Maze, maze_of, plane_dims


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
        *ant_episode_facts(dataset),
    ]
    return "\n".join(lines)


GOAL_RADIUS = 0.5  # D4RL's and OGBench's antmaze success radius


def upside_down(quaternions: np.ndarray) -> np.ndarray:
    """Rows whose torso up axis points below the horizon: 1 - 2 (qx^2 + qy^2) < 0 for quaternions (w, x, y, z)."""
    return 1.0 - 2.0 * (quaternions[:, 1] ** 2 + quaternions[:, 2] ** 2) < 0.0


def episode_any(flags: np.ndarray, episode_ends: np.ndarray) -> np.ndarray:
    """Per episode: whether any of its rows is flagged."""
    episode = np.concatenate([[0], np.cumsum(episode_ends)[:-1]])
    return np.bincount(episode, weights=flags.astype(np.float64), minlength=int(episode_ends.sum())) > 0


def ant_episode_facts(dataset: GoalDataset) -> list[str]:
    """On an ant's data (observations x, y, z, torso quaternion, ...): the share of episodes with a flip, and, where
    the rows carry their episode's goal (`infos/goal`, D4RL's layout), the share of episodes that come within 0.5
    of it. Nothing for other data."""
    if dataset.meta.get("loco") != "ant":
        return []
    observations, ends = np.asarray(dataset.observations), np.asarray(dataset.episode_ends, dtype=bool)
    flipped = upside_down(observations[:, 3:7])
    lines = [f"flipped       {episode_any(flipped, ends).mean():.3f} of episodes, {flipped.mean():.3f} of states"]
    if "infos/goal" in dataset.extras:
        near = np.linalg.norm(observations[:, :2] - np.asarray(dataset.extras["infos/goal"])[:, :2], axis=1)
        lines.append(f"goal reached  {episode_any(near <= GOAL_RADIUS, ends).mean():.3f} of episodes (within 0.5)")
    return lines


def draw_maze_walls(ax: object, maze: Maze) -> None:
    """Grey squares for the maze's wall cells, laid out as `Maze` describes."""
    from matplotlib.patches import Rectangle

    ox, oy = maze.offsets
    unit = maze.unit
    for i, j in zip(*np.nonzero(maze.walls == 1)):
        ax.add_patch(
            Rectangle(
                (j * unit - ox - unit / 2, i * unit - oy - unit / 2),
                unit,
                unit,
                facecolor="0.6",
                edgecolor="none",
            )
        )


def in_wall(xy: np.ndarray, maze: Maze) -> np.ndarray:
    """Whether each xy lies in a wall cell (or outside the map), with draw_maze_walls' cell layout."""
    walls = maze.walls
    ij = np.floor((np.asarray(xy)[..., ::-1] + maze.offsets[::-1]) / maze.unit + 0.5).astype(int)
    inside = (ij >= 0).all(-1) & (ij[..., 0] < walls.shape[0]) & (ij[..., 1] < walls.shape[1])
    clipped = np.clip(ij, 0, np.array(walls.shape) - 1)
    return ~inside | (walls[clipped[..., 0], clipped[..., 1]] == 1)


def plot_dataset(dataset: GoalDataset, out: Path, max_episodes: int = 200, seed: int = 0) -> Path:
    """Maze walls and the `plane_dims` of up to `max_episodes` trajectories."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 6))
    ax = fig.add_subplot()
    maze = maze_of(dataset.meta)
    if maze is not None:
        draw_maze_walls(ax, maze)
    xy = dataset.observations[:, plane_dims(dataset)]
    starts = dataset.start_index
    ends = np.flatnonzero(dataset.episode_ends)
    chosen = np.random.default_rng(seed).permutation(len(ends))[:max_episodes]
    colors = matplotlib.colormaps["viridis"](np.linspace(0, 1, len(chosen)))
    for color, e in zip(colors, chosen):
        seg = xy[starts[ends[e]] : ends[e] + 1]
        ax.plot(seg[:, 0], seg[:, 1], lw=0.6, alpha=0.7, color=color)
    ax.set_aspect("equal")
    ax.set_title(f"{dataset.meta.get('task', '')}: {len(chosen)} of {len(ends)} episodes")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120, bbox_inches="tight")
    return out
