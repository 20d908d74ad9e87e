"""`harness rollouts --summary`: hand-made episodes in a hand-made maze, aggregated per cell (successes, failed
steps, each target's share of them in a wall, stalled failures, each target's share of all steps at the goal), and the
command's one-line errors; `--pick`: the first solved and failed episodes drawn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness import rollouts
from harness.cli import main
from harness.data.maze import Maze
from harness.errors import HarnessError
from harness.rollouts import Episode, pick_episodes, summarize, summary_table

# one free cell (1, 1) of side 4 centred at (0, 0), walls all round: (4, 0) is in a wall, (0, 0) is not
MAZE = Maze(np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]]), 4.0, 4.0)
WALL, FREE = np.array([4.0, 0.0]), np.array([0.0, 0.0])


def jitter(n: int, std: float) -> np.ndarray:
    """n positions alternating ±std on both axes around (0.5, 0.5): a position std of exactly `std`."""
    return 0.5 + std * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)[:, None] * np.ones((1, 2))


def episodes() -> list[Episode]:
    """One success; three failures: one that stalls (tail std 1.0 x-y unit, a quarter cell) with g^TI in a wall
    for half its 300 steps, one that keeps moving with g^TI free, and a short one (150 steps, under the stall
    window) that holds another target, pi^h, in a wall throughout."""
    line = np.linspace(-10, 10, 300)[:, None] * np.ones((1, 2))
    return [
        Episode("task1", np.zeros((100, 2)), FREE, {"g^TI": np.tile(WALL, (100, 1))}, success_step=50),
        Episode(
            "task2",
            jitter(300, 1.0),
            FREE,
            {"g^TI": np.concatenate([np.tile(WALL, (150, 1)), np.zeros((150, 2))])},
            None,
        ),
        Episode("task3", line, FREE, {"g^TI": np.zeros((300, 2))}, None),
        Episode("task4", jitter(150, 0.0), FREE, {"pi^h": np.tile(WALL, (150, 1))}, None),
    ]


def test_summarize_aggregates_the_episodes_figures() -> None:
    s = summarize("cell", 1000, episodes(), MAZE, stall_cells=0.5)  # a stall: tail std under 2 x-y units
    assert (s.episodes, s.succeeded, s.failed_steps, s.stalls) == (4, 1, 750, 1)
    assert s.in_wall == {"g^TI": pytest.approx(150 / 600), "pi^h": 1.0}  # failed episodes' steps only
    assert summarize("cell", 1000, episodes(), MAZE, stall_cells=0.2).stalls == 0  # 0.8 x-y units: 1.0 is above
    # at g (within 0.1 cells, 0.4 x-y units, of the goal (0, 0)), over every episode's steps: g^TI 150 + 300 of 700
    assert s.at_goal == {"g^TI": pytest.approx(450 / 700), "pi^h": 0.0}


def test_summary_table_has_a_wall_column_per_target_and_dashes_without_a_maze() -> None:
    table = summary_table([summarize("a", 1000, episodes(), MAZE, 0.5), summarize("b", 500, episodes()[:2], None, 0.5)])
    assert table.splitlines() == [
        "| cell | step | succeeded | failed-episode steps | g^TI in a wall | pi^h in a wall | stalled failures "
        "| g^TI at g (all steps) | pi^h at g (all steps) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        "| a | 1000 | 1/4 | 750 | 25.0 % | 100.0 % | 1/3 | 64.3 % | 0.0 % |",
        "| b | 500 | 1/2 | 300 | – | – | – | – | – |",
    ]


def test_the_command(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path / "home"))
    asked = []

    def replay(run_dir: Path, cell_id: str, step: int | None, n: int | None, acting: dict) -> tuple:
        asked.append((cell_id, step, n, acting))
        return episodes(), MAZE, 1000

    monkeypatch.setattr(rollouts, "replay", replay)
    argv = ["rollouts", str(tmp_path), "--cell", "a", "--cell", "b", "--summary", "--acting", "ti_hold_steps=5"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[2:] == [
        "| a | 1000 | 1/4 | 750 | 25.0 % | 100.0 % | 1/3 | 64.3 % | 0.0 % |",
        "| b | 1000 | 1/4 | 750 | 25.0 % | 100.0 % | 1/3 | 64.3 % | 0.0 % |",
    ]
    assert asked == [("a", None, None, {"ti_hold_steps": "5"}), ("b", None, None, {"ti_hold_steps": "5"})]
    for extra, message in (
        (["--summary", "--out", "x.png"], "--summary draws nothing"),
        (["--out", "x.png", "--cell", "b"], "a figure is of one --cell"),
        (["--summary", "--acting", "ti_hold_steps"], "--acting takes FIELD=V"),
        (["--summary", "--stall-cells", "0"], "--stall-cells must be above 0"),
        (["--summary", "--episodes", "0"], "--episodes must be at least 1"),
    ):
        assert main(["rollouts", str(tmp_path), "--cell", "a", *extra]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1


def test_pick_episodes_finds_the_first_of_each_kind_in_the_order_asked() -> None:
    eps = episodes()  # solved, failed, failed, failed
    assert pick_episodes(eps, ["failed", "solved"]) == ([1, 0], [])
    assert pick_episodes(eps[1:], ["solved", "failed"]) == ([0], ["solved"])
    with pytest.raises(HarnessError, match="--pick takes solved or failed"):
        pick_episodes(eps, ["won"])


def test_the_command_draws_only_the_picked_episodes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path / "home"))
    drawn: list[list[str]] = []
    asked: list[int | None] = []

    def replay(run_dir: Path, cell_id: str, step: int | None, n: int | None, acting: dict) -> tuple:
        asked.append(n)
        return episodes()[1:] if cell_id == "lost" else episodes(), MAZE, 1000

    monkeypatch.setattr(rollouts, "replay", replay)
    monkeypatch.setattr(rollouts, "plot_episodes", lambda eps, maze, title, out: drawn.append([e.task for e in eps]))
    fig = str(tmp_path / "x.png")
    assert main(["rollouts", str(tmp_path), "--cell", "a", "--pick", "failed,solved", "--out", fig]) == 0
    out = capsys.readouterr().out.splitlines()
    assert drawn == [["task2", "task1"]] and asked == [None]  # --pick replays all of the evaluation's episodes
    assert out[0].startswith("episode 1: task2: failed after 300 steps") and out[1].startswith("episode 0: task1")
    assert out[2] == f"1/4 succeeded; wrote {fig}"
    assert main(["rollouts", str(tmp_path), "--cell", "lost", "--pick", "solved,failed", "--out", fig]) == 0
    assert "no solved episode among the 3 replayed" in capsys.readouterr().out
    assert main(["rollouts", str(tmp_path), "--cell", "lost", "--pick", "solved", "--out", fig]) == 2
    err = capsys.readouterr().err
    assert "no solved episode among the 3 replayed: nothing to draw" in err and len(err.strip().splitlines()) == 1
    before = len(asked)
    assert main(["rollouts", str(tmp_path), "--cell", "a", "--pick", "won", "--out", fig]) == 2
    assert "--pick takes solved or failed" in capsys.readouterr().err and len(asked) == before  # no replay first
    assert main(["rollouts", str(tmp_path), "--cell", "a", "--summary", "--pick", "solved"]) == 2
    assert "drop --out and --pick" in capsys.readouterr().err
