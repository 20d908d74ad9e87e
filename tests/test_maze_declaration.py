"""A maze is declared once (suites/locomaze.py's MAZES) and both generated maze suites read it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.cell import resolve_config
from harness.errors import HarnessError
from harness.registry import get_suite, suite_of_task
from harness.results import Cell
from suites import locomaze

SIZES = {"paper": (10, 101), "cpu": (10, 101), "smoke": (3, 41)}
LAYOUT = (
    (1, 1, 1, 1, 1, 1),
    (1, 0, 0, 0, 0, 1),
    (1, 0, 1, 1, 0, 1),
    (1, 0, 0, 0, 0, 1),
    (1, 1, 1, 1, 1, 1),
)
TINY = locomaze.LocoMaze(
    "tiny",
    episode_limit=300,
    settings=(("*", "rdhrl", {"n_clusters": 7}), ("antmaze-*", "hierarchical", {"discount": 0.97})),
    sizes={"navigate": SIZES, "stitch": SIZES},
    layout=LAYOUT,
    eval_cells=(((1, 1), (3, 4)), ((3, 4), (1, 1))),
)


@pytest.fixture
def tiny(monkeypatch: pytest.MonkeyPatch) -> locomaze.LocoMaze:
    """The project's mazes plus one more: the single edit that adds a maze."""
    monkeypatch.setattr(locomaze, "MAZES", (*locomaze.MAZES, TINY))
    return TINY


def test_a_declared_maze_is_a_task_of_both_suites_with_its_settings(tiny: locomaze.LocoMaze) -> None:
    point, ant = get_suite("pointmaze"), get_suite("antmaze")
    assert point.tasks[-2:] == ("pointmaze-tiny-navigate", "pointmaze-tiny-stitch")
    assert ant.tasks[-2:] == ("antmaze-tiny-navigate", "antmaze-tiny-stitch")
    assert suite_of_task("antmaze-tiny-stitch") is ant
    for suite in (point, ant):
        task = f"{suite.name}-tiny-stitch"
        rdhrl = resolve_config(Cell(suite.name, task, "rdhrl", 0, "cpu"))
        assert (rdhrl.n_clusters, rdhrl.min_future_clusters) == (7, 4)  # its row, then the data protocol's
        assert rdhrl.high_p_randomgoal == 0.5  # the suite's stitch row reaches it too
        cpu = suite.profiles["cpu"]
        assert cpu.steps_for(task) == cpu.steps_for(f"{suite.name}-large-stitch")  # a maze beyond medium
        assert [t.name for t in suite.eval_tasks(task)] == ["task1", "task2"]
    hiql = {
        s: resolve_config(Cell(s, f"{s}-tiny-navigate", "hiql", 0, "cpu")).discount for s in ("pointmaze", "antmaze")
    }
    assert hiql == {
        "pointmaze": resolve_config(Cell("pointmaze", "pointmaze-medium-navigate", "hiql", 0, "cpu")).discount,
        "antmaze": 0.97,
    }
    assert resolve_config(Cell("antmaze", "antmaze-tiny-stitch", "rdhrl", 0, "cpu")).cluster_features == "xy"


def test_without_the_declaration_there_is_no_such_task() -> None:
    with pytest.raises(HarnessError, match="unknown task 'pointmaze-tiny-stitch'"):
        get_suite("pointmaze").algo_overrides("pointmaze-tiny-stitch", "rdhrl")
    with pytest.raises(HarnessError, match="unknown maze 'tiny'; declared: medium, large, giant, ultra"):
        locomaze.maze_named("tiny")


def test_a_declared_maze_generates_its_data_and_evaluates(
    tiny: locomaze.LocoMaze, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two worker processes (whose own MAZES lack the maze: the declaration travels with their jobs) make its
    data in its layout; its eval env has its time limit and evaluation cells."""
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path))
    point = get_suite("pointmaze")
    data = point.generate("pointmaze-tiny-stitch", "smoke", workers=2)
    assert data.num_episodes == 3 and data.meta["maze_map"] == [list(row) for row in LAYOUT]
    env = point.make_env("pointmaze-tiny-stitch")
    cells = np.array([env.env.xy_to_ij(xy) for xy in data.observations])
    assert (np.asarray(LAYOUT)[cells[:, 0], cells[:, 1]] == 0).all()
    assert env.max_episode_steps == 300
    start, goal = env.reset(point.eval_tasks("pointmaze-tiny-stitch")[0], seed=0)
    assert (tuple(env.env.xy_to_ij(start)), tuple(env.env.xy_to_ij(goal))) == ((1, 1), (3, 4))


def test_a_layout_comes_with_its_evaluation_cells() -> None:
    with pytest.raises(HarnessError, match="maze 'bad': a layout needs its eval_cells"):
        locomaze.LocoMaze("bad", episode_limit=100, layout=LAYOUT)
