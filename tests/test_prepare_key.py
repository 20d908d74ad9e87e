"""`prepare` runs once per (task, prepare function, the config fields it reads), not once per config."""

from __future__ import annotations

import dataclasses
from typing import Any

from harness.cell import resolve_config
from harness.grid import expand_cells, prepare_key
from harness.registry import algorithms, get_algorithm


class _Reads:
    """A config stand-in that records which fields are read."""

    def __init__(self, config: Any) -> None:
        self._config, self.read = config, set()

    def __getattr__(self, name: str) -> Any:
        self.read.add(name)
        return getattr(self._config, name)


def test_prepare_reads_only_the_fields_it_declares(medium_navigate) -> None:  # noqa: ANN001
    for name, algo in algorithms().items():
        if algo.prepare is None or algo.prepare_reads is None:
            continue
        config = _Reads(algo.config("smoke"))
        algo.prepare(medium_navigate, config)
        assert config.read <= set(algo.prepare_reads), (name, config.read - set(algo.prepare_reads))
        assert set(algo.prepare_reads) <= {f.name for f in dataclasses.fields(algo.config("smoke"))}


def test_a_learning_rate_sweep_shares_one_prepare() -> None:
    cells = expand_cells(
        "pointmaze",
        ["pointmaze-medium-navigate"],
        ["rdhrl", "rdhrl-te"],
        [0, 1],
        "cpu",
        ["rdhrl.lr=1e-4,3e-4", "rdhrl-te.lr=1e-4,3e-4"],
    )
    keys = {prepare_key(c.task, get_algorithm(c.algo), resolve_config(c)) for c in cells}
    assert len(cells) == 8 and len(keys) == 1  # 2 algorithms x 2 lr x 2 seeds, one K-Means
    swept = expand_cells("pointmaze", ["pointmaze-medium-navigate"], ["rdhrl"], [0], "cpu", ["rdhrl.n_clusters=10,20"])
    assert len({prepare_key(c.task, get_algorithm(c.algo), resolve_config(c)) for c in swept}) == 2
