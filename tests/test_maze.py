"""Maze geometry from a dataset's meta, and the observation dims the figures draw."""

from __future__ import annotations

import numpy as np

from harness.data.dataset import GoalDataset
from harness.data.maze import POSITION_DIMS, Maze, maze_of, plane_dims
from harness.data.views import in_wall


def test_maze_of_reads_the_meta_with_its_defaults() -> None:
    maze = maze_of({"maze_map": [[1, 1], [1, 0]]})
    assert maze is not None
    np.testing.assert_array_equal(maze.walls, [[1, 1], [1, 0]])
    assert (maze.unit, maze.offset) == (4.0, 4.0)
    np.testing.assert_array_equal(maze.offsets, [4.0, 4.0])
    given = maze_of({"maze_map": [[0]], "maze_unit": 2.0, "maze_offset": [1.0, 3.0]})
    assert given is not None and given.unit == 2.0
    np.testing.assert_array_equal(given.offsets, [1.0, 3.0])
    assert maze_of({}) is None and maze_of({"maze_map": None, "task": "x"}) is None


def test_as_meta_writes_what_maze_of_reads() -> None:
    maze = Maze(np.array([[1, 0], [0, 0]]), 2.0, [1.0, 3.0])
    meta = maze.as_meta()
    assert meta == {"maze_map": [[1, 0], [0, 0]], "maze_unit": 2.0, "maze_offset": [1.0, 3.0]}  # plain, JSON-ready
    back = maze_of({"task": "t", **meta})
    assert back is not None and (back.unit, back.offset) == (2.0, [1.0, 3.0])
    np.testing.assert_array_equal(back.walls, maze.walls)


def test_in_wall_uses_the_cell_layout() -> None:
    maze = maze_of({"maze_map": [[1, 1], [1, 0]]})  # cell (i, j) centred at (4 j - 4, 4 i - 4)
    assert in_wall(np.array([[0.0, 0.0], [-4.0, 0.0], [0.0, -4.0], [9.0, 0.0]]), maze).tolist() == [
        False,
        True,
        True,
        True,  # outside the map
    ]


def test_plane_dims_are_the_position_in_a_maze_else_the_first_two_goal_dims() -> None:
    obs = np.zeros((2, 5), np.float32)
    ends = np.array([False, True])
    ant = GoalDataset(obs, np.zeros((2, 2)), obs, ends, (2, 3, 4, 0), meta={"maze_map": [[0]]})
    other = GoalDataset(obs, np.zeros((2, 2)), obs, ends, (3, 1, 4))
    assert plane_dims(ant) == list(POSITION_DIMS) == [0, 1]
    assert plane_dims(other) == [3, 1]
