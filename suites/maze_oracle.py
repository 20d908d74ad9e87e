"""BFS shortest-path oracle over maze cells (OGBench's locomaze data protocol: pointmaze and antmaze), as lookup tables.

OGBench's generator runs a BFS at every environment step; the tables here hold the same answers
(distance from every cell to every goal cell) computed once, so generation costs only physics.
Cells are (i, j) = (row, column) of the maze map; 1 = wall, 0 = free.
"""

from __future__ import annotations

from collections import deque

import numpy as np

NEIGHBOURS = ((-1, 0), (0, -1), (1, 0), (0, 1))  # OGBench's tie-break order


def bfs_distances(maze_map: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """Steps from `source` to every cell through free cells; -1 where unreachable or a wall."""
    dist = np.full(maze_map.shape, -1, dtype=np.int32)
    dist[source] = 0
    queue = deque([source])
    while queue:
        i, j = queue.popleft()
        for di, dj in NEIGHBOURS:
            ni, nj = i + di, j + dj
            if (
                0 <= ni < maze_map.shape[0]
                and 0 <= nj < maze_map.shape[1]
                and maze_map[ni, nj] == 0
                and dist[ni, nj] == -1
            ):
                dist[ni, nj] = dist[i, j] + 1
                queue.append((ni, nj))
    return dist


def free_cells(maze_map: np.ndarray) -> list[tuple[int, int]]:
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(maze_map == 0))]


def vertex_cells(maze_map: np.ndarray) -> list[tuple[int, int]]:
    """Free cells that are not straight hallway cells (OGBench samples navigate goals from these)."""
    out = []
    for i, j in free_cells(maze_map):
        vertical = (
            maze_map[i - 1, j] == 0 and maze_map[i + 1, j] == 0 and maze_map[i, j - 1] == 1 and maze_map[i, j + 1] == 1
        )
        horizontal = (
            maze_map[i, j - 1] == 0 and maze_map[i, j + 1] == 0 and maze_map[i - 1, j] == 1 and maze_map[i + 1, j] == 1
        )
        if not (vertical or horizontal):
            out.append((i, j))
    return out


class MazeOracle:
    """Next cell on a shortest path from any cell to any goal cell."""

    def __init__(self, maze_map: np.ndarray) -> None:
        self.maze_map = np.asarray(maze_map)
        self.cells = free_cells(self.maze_map)
        self._dist = {goal: bfs_distances(self.maze_map, goal) for goal in self.cells}

    def distance(self, start: tuple[int, int], goal: tuple[int, int]) -> int:
        return int(self._dist[goal][start])

    def next_cell(self, start: tuple[int, int], goal: tuple[int, int]) -> tuple[int, int]:
        """The neighbour of `start` with the smallest distance to `goal` (strictly smaller than
        start's own), or `start` itself when it is the goal or the goal is unreachable."""
        dist = self._dist[goal]
        best = start
        for di, dj in NEIGHBOURS:
            ni, nj = start[0] + di, start[1] + dj
            if (
                0 <= ni < self.maze_map.shape[0]
                and 0 <= nj < self.maze_map.shape[1]
                and self.maze_map[ni, nj] == 0
                and dist[ni, nj] < dist[best]
            ):
                best = (ni, nj)
        return best

    def cells_at_distance(self, start: tuple[int, int], steps: int) -> list[tuple[int, int]]:
        dist = self._dist[start]
        return [(int(i), int(j)) for i, j in zip(*np.nonzero(dist == steps))]
