"""The offline pointmaze suite: generated data follow OGBench's protocol and the maze's walls."""

from __future__ import annotations

import numpy as np
import pytest

from suites import locomaze
from suites.maze_oracle import MazeOracle, bfs_distances, vertex_cells
from suites.pointmaze import MAZES_DATA, SUITE


def make_maze(maze: str):  # noqa: ANN201
    return locomaze.maze_named(maze).env("point")


def _cells(env, xy: np.ndarray) -> np.ndarray:  # noqa: ANN001
    return np.array([env.xy_to_ij(p) for p in xy])


@pytest.mark.parametrize("task", ["pointmaze-medium-navigate", "pointmaze-ultra-stitch", "pointmaze-large-stitch"])
def test_trajectories_never_enter_walls(task: str) -> None:
    arrays = MAZES_DATA.arrays(task, "smoke", workers=1, progress=False, size=(10, 120))
    maze, _ = MAZES_DATA.parse(task)
    env = make_maze(maze)
    cells = _cells(env, arrays["observations"])
    assert (env.maze_map[cells[:, 0], cells[:, 1]] == 0).all()


def test_noise_free_oracle_reaches_stitch_goals() -> None:
    """With noise 0 every stitch episode ends in a cell 4 BFS steps from where it started."""
    arrays = MAZES_DATA.arrays("pointmaze-medium-stitch", "smoke", workers=1, progress=False, size=(40, 201), noise=0.0)
    env = make_maze("medium")
    oracle = MazeOracle(env.maze_map)
    obs = arrays["observations"].reshape(40, 201, 2)
    reached = [oracle.distance(env.xy_to_ij(ep[0]), env.xy_to_ij(ep[-1])) == locomaze.STITCH_CELLS for ep in obs]
    assert np.mean(reached) >= 0.95


def test_noise_free_navigate_keeps_reaching_goals() -> None:
    """Navigate episodes walk to successive vertex cells: with noise 0 they visit many cells."""
    arrays = MAZES_DATA.arrays(
        "pointmaze-medium-navigate", "smoke", workers=1, progress=False, size=(3, 1001), noise=0.0
    )
    env = make_maze("medium")
    visited = {tuple(c) for c in _cells(env, arrays["observations"])}
    assert len(visited) >= 0.5 * len(MazeOracle(env.maze_map).cells)


def test_generation_is_deterministic_and_worker_independent() -> None:
    a = MAZES_DATA.arrays("pointmaze-medium-stitch", "smoke", workers=1, progress=False, size=(6, 30))
    b = MAZES_DATA.arrays("pointmaze-medium-stitch", "smoke", workers=2, progress=False, size=(6, 30))
    c = MAZES_DATA.arrays("pointmaze-medium-stitch", "smoke", seed=1, workers=1, progress=False, size=(6, 30))
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["observations"], c["observations"])


def test_stitch_episodes_are_short_and_navigate_long() -> None:
    medium = locomaze.maze_named("medium")
    for profile in ("paper", "cpu"):
        nav_eps, nav_len = medium.dataset_size("navigate", profile)
        st_eps, st_len = medium.dataset_size("stitch", profile)
        assert (nav_eps, nav_len, st_eps, st_len) == (1000, 1001, 5000, 201)
        assert locomaze.maze_named("giant").dataset_size("navigate", profile) == (500, 2001)


def test_suite_dataset_is_cached_and_in_ogbench_format(medium_stitch, session_home) -> None:  # noqa: ANN001
    from harness.data.loaders import load_ogbench_npz

    path = SUITE.dataset_path("pointmaze-medium-stitch", "smoke")
    assert path.exists()
    raw = load_ogbench_npz(path.with_name(path.stem + "-ogbench.npz"), goal_dims=(0, 1))
    np.testing.assert_array_equal(raw.observations, medium_stitch.observations)
    np.testing.assert_array_equal(raw.episode_ends, medium_stitch.episode_ends)
    lengths = np.diff(np.concatenate([[-1], np.flatnonzero(medium_stitch.episode_ends)]))
    assert (lengths == 50).all()  # 51 stored states -> 50 transitions per stitch episode
    again = SUITE.dataset("pointmaze-medium-stitch", "smoke")
    np.testing.assert_array_equal(again.actions, medium_stitch.actions)


def test_ultra_layout_and_eval_tasks() -> None:
    env = make_maze("ultra")
    np.testing.assert_array_equal(env.maze_map, locomaze.maze_named("ultra").walls("point"))
    layout = locomaze.ultra_layout()["maze_map"]
    start = next((i, j) for i, row in enumerate(layout) for j, v in enumerate(row) if v == "R")
    goal = next((i, j) for i, row in enumerate(layout) for j, v in enumerate(row) if v == "G")
    assert locomaze.ULTRA_EVAL_TASKS[0] == (start, goal)
    for a, b in locomaze.ULTRA_EVAL_TASKS:
        assert env.maze_map[a] == 0 and env.maze_map[b] == 0 and bfs_distances(env.maze_map, a)[b] > 0
    assert len(SUITE.eval_tasks("pointmaze-ultra-navigate")) == 5


def test_eval_env_success_radius() -> None:
    """Success within 1.0 of the goal xy (OGBench's point-maze radius)."""
    env = SUITE.make_env("pointmaze-medium-navigate")
    task = SUITE.eval_tasks("pointmaze-medium-navigate")[0]
    _, goal = env.reset(task, seed=0)
    env.env.set_xy(goal + np.array([0.9, 0.0]))
    assert env.step(np.zeros(2))[1] == 1.0
    env.reset(task, seed=0)
    env.env.set_xy(goal + np.array([1.5, 0.0]))
    assert env.step(np.zeros(2))[1] == 0.0


def test_vertex_cells_exclude_hallways() -> None:
    maze = np.array([[1, 1, 1, 1, 1], [1, 0, 0, 0, 1], [1, 1, 1, 0, 1], [1, 1, 1, 1, 1]])
    assert vertex_cells(maze) == [(1, 1), (1, 3), (2, 3)]


def test_a_damaged_generated_dataset_is_regenerated(tmp_path, monkeypatch, capsys) -> None:
    """A truncated cache file is named in one line and made again (it is ours, not the user's)."""
    from suites.pointmaze import SUITE

    monkeypatch.setenv("HARNESS_HOME", str(tmp_path))
    first = SUITE.generate("pointmaze-medium-stitch", "smoke", workers=1)
    path = SUITE.dataset_path("pointmaze-medium-stitch", "smoke")
    path.write_bytes(path.read_bytes()[:1000])
    again = SUITE.generate("pointmaze-medium-stitch", "smoke", workers=1)
    err = capsys.readouterr().err
    assert f"cached dataset {path} is unreadable (BadZipFile" in err and "regenerating it" in err
    np.testing.assert_array_equal(again.observations, first.observations)
