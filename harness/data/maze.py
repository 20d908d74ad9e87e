"""Maze geometry, the keys maze datasets carry in their meta (`maze_map`, `maze_unit`, `maze_offset`),
written in one place (`Maze.as_meta`) and read in one (`maze_of`), and the observation dims that hold
the agent's position. A suite whose tasks are mazes puts `Maze(...).as_meta()` into each dataset's meta
(the `Suite` protocol's maze metadata, harness/suite.py); `harness data plot` and `harness rollouts`
then draw its walls."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from harness.data.dataset import GoalDataset

POSITION_DIMS: tuple[int, int] = (0, 1)
"""The observation dims of the agent's x-y in a maze dataset: point, ant and humanoid maze
observations (OGBench's and D4RL's) all start with the agent's x-y position."""


@dataclass(frozen=True, eq=False)  # eq=False: `walls` is an array, so compare fields, not Mazes
class Maze:
    """A maze in the observations' x-y frame: `walls[i, j] == 1` marks a wall cell, a square of side
    `unit` centred at (j * unit - offset_x, i * unit - offset_y); `offset` is one number for both
    axes, or (x, y)."""

    walls: np.ndarray
    unit: float
    offset: float | Sequence[float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "walls", np.asarray(self.walls))

    @property
    def offsets(self) -> np.ndarray:
        """(offset_x, offset_y)."""
        return np.broadcast_to(np.asarray(self.offset, dtype=np.float64), (2,))

    def as_meta(self) -> dict[str, Any]:
        """The dataset meta keys `maze_of` reads back: what a maze suite writes into its datasets' meta."""
        return {"maze_map": self.walls.tolist(), "maze_unit": self.unit, "maze_offset": self.offset}


def maze_of(meta: dict[str, Any]) -> Maze | None:
    """The maze a dataset's meta describes (unit and offset 4.0 where absent); None without a maze_map."""
    if meta.get("maze_map") is None:
        return None
    return Maze(np.asarray(meta["maze_map"]), meta.get("maze_unit", 4.0), meta.get("maze_offset", 4.0))


def plane_dims(dataset: GoalDataset) -> list[int]:
    """The two observation dims the figures draw: the agent's x-y in a maze, else the first two goal dims."""
    if maze_of(dataset.meta) is not None:
        return list(POSITION_DIMS)
    return dataset.goal_index[:2].tolist()
