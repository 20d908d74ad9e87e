"""D4RL's antmaze protocol: its cell-to-point conversion, goal and reset sampling (shared by the D4RL tasks'
evaluation in suites/antmaze.py and the D4RL-protocol data generated here).

Sources (D4RL frame: the centre of maze cell (i, j) is (s*j - tx, s*i - ty), s = 4, the origin at the reset
cell R's centre; every map here has R at (1, 1), so this is OGBench's frame too):
- Farama-Foundation/D4RL `d4rl/locomotion/maze_env.py` (medium, large): `_rowcol_to_xy` is the cell's centre,
  plus U(0, s/4) per axis with `add_random_noise`; `goal_sampler` adds U(0, 0.5) * s/4 per axis to a noisy
  `_rowcol_to_xy` and clips at 0; `_get_reset_location` adds U(0, 0.5) * s/2 per axis to the noiseless point,
  clipped at 0.
- ZhengyaoJiang/d4rl (TAP's fork, which made antmaze-ultra; commit d3a2d37) and HIQL's `d4rl_ext`
  (seohongpark/HIQL `d4rl_ext/locomotion/maze_env.py`, which evaluates antmaze-ultra): the same functions with
  `_rowcol_to_xy` shifted by -s/8 per axis, once on the point and once more with the noise. Its ultra
  evaluation goal, cell (10, 14) at (52, 36), is therefore drawn from x in [51, 52.5], y in [35, 36.5] (D4RL's
  unshifted sampler would draw it from [52, 53.5] x [36, 37.5], about 1 m per axis away).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

SCALING = 4.0  # maze_size_scaling of every D4RL antmaze
TAP_SHIFT = -SCALING / 8  # ZhengyaoJiang/d4rl's and HIQL d4rl_ext's `_rowcol_to_xy`: "- 0.125*self._maze_size_scaling"
# The conversion each maze's data and evaluation used: D4RL's own (medium, large), TAP's shifted one (ultra).
CELL_SHIFT = {"medium": 0.0, "large": 0.0, "ultra": TAP_SHIFT}


def rowcol_to_xy(
    centre: Sequence[float], shift: float, rng: np.random.Generator | None = None, scaling: float = SCALING
) -> np.ndarray:
    """`_rowcol_to_xy` from a cell's centre: the centre + `shift`; with `rng` (add_random_noise), plus
    U(0, s/4) + `shift` per axis."""
    xy = np.asarray(centre, dtype=np.float64) + shift
    if rng is not None:
        xy = xy + rng.uniform(0.0, 0.25 * scaling, 2) + shift
    return xy


def goal_xy(centre: Sequence[float], shift: float, rng: np.random.Generator, scaling: float = SCALING) -> np.ndarray:
    """`goal_sampler`'s point in a chosen cell: a noisy `_rowcol_to_xy` plus U(0, 0.5) * s/4 per axis, clipped at 0."""
    noisy = rowcol_to_xy(centre, shift, rng, scaling)
    return np.maximum(noisy + rng.uniform(0.0, 0.5, 2) * 0.25 * scaling, 0.0)


def reset_xy(centre: Sequence[float], shift: float, rng: np.random.Generator, scaling: float = SCALING) -> np.ndarray:
    """`_get_reset_location`'s point in a chosen cell: the noiseless `_rowcol_to_xy` plus U(0, 0.5) * s/2 per
    axis, clipped at 0."""
    return np.maximum(rowcol_to_xy(centre, shift) + rng.uniform(0.0, 0.5, 2) * 0.5 * scaling, 0.0)
