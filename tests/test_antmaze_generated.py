"""Antmaze on a fresh machine: the shipped ant expert, OGBench-protocol generation, the offline task list."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import jax
import numpy as np
import pytest
from flax.traverse_util import flatten_dict

from datagen import ant_expert_sac
from harness.data.dataset import file_digest, fingerprint
from harness.data.loaders import load_ogbench_npz
from suites import ant_expert, locomaze
from suites import antmaze as A
from tests.helpers import harness

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::DeprecationWarning")


SHIPPED = ant_expert.ant_expert_path()
needs_shipped = pytest.mark.skipif(
    not SHIPPED.is_file(), reason="no ant expert shipped yet (reports/antmaze-expert.md)"
)


@pytest.fixture(scope="module")
def expert(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shipped expert, or (until one passes the gate) an untrained actor: generation's mechanics
    (determinism, formats, the cell) do not depend on how well the ant walks."""
    if SHIPPED.is_file():
        return SHIPPED
    path = tmp_path_factory.mktemp("expert") / "untrained.npz"
    config = ant_expert_sac.SACConfig()
    ant_expert_sac.save_expert(path, ant_expert_sac.init_state(0, config).params["actor"], {"config": asdict(config)})
    return path


@pytest.fixture
def offline(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, expert: Path) -> Path:
    """No D4RL files anywhere, an empty $HARNESS_HOME, and the expert generation uses."""
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path / "home"))
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    monkeypatch.setenv("HARNESS_ANT_EXPERT", str(expert))
    return tmp_path


@pytest.fixture(scope="module")
def generated_home(tmp_path_factory: pytest.TempPathFactory, expert: Path) -> Path:
    """A fresh $HARNESS_HOME (no D4RL files) in which antmaze-medium-stitch's smoke data was generated, once
    for the module's tests that read it (generation is most of their cost)."""
    root = tmp_path_factory.mktemp("generated")
    with pytest.MonkeyPatch.context() as env:
        env.setenv("HARNESS_HOME", str(root / "home"))
        env.setenv("MINARI_DATASETS_PATH", str(root / "minari"))
        env.setenv("HARNESS_ANT_EXPERT", str(expert))
        A.SUITE.dataset("antmaze-medium-stitch", "smoke")
    return root / "home"


def _displacement(expert: ant_expert.ExpertPolicy, direction: np.ndarray, steps: int = 100) -> np.ndarray:
    env = ant_expert_sac.make_online_env(seed=3)
    ob, _ = env.reset(seed=3)
    start = env.unwrapped.data.qpos[:2].copy()
    for _ in range(steps):
        ob, _, terminated, _, _ = env.step(expert(ob[None, :-2], direction[None])[0])
        assert not terminated, "the expert flipped the ant"
    return env.unwrapped.data.qpos[:2] - start


@needs_shipped
@pytest.mark.parametrize("angle", [0.0, 2.0, 4.0])
def test_shipped_expert_walks_the_commanded_direction(angle: float) -> None:
    expert = ant_expert.ExpertPolicy()
    direction = np.array([np.cos(angle), np.sin(angle)], np.float32)
    moved = _displacement(expert, direction)
    along = float(moved @ direction)
    across = abs(float(moved @ np.array([-direction[1], direction[0]])))
    assert along > 2.0 and across < along / 2, (moved, direction)  # 100 steps = 10 s of ant time


@needs_shipped
def test_shipped_expert_card_records_how_it_was_made() -> None:
    card = ant_expert.ExpertPolicy().card
    assert card["command"].startswith("harness data expert ant") and card["git_revision"]
    assert card["config"]["lr"] == 1e-4 and card["config"]["batch_size"] == 256
    selection = card["training"]["selection"]
    assert str(selection["chosen_env_steps"]) in selection["screening_success"]
    assert selection["chosen_env_steps"] == card["training"]["shipped_directional"]["env_steps"]
    gate = card["quality_gate"]["oracle_success"]
    assert set(gate) == {"medium", "large"} and min(gate.values()) >= ant_expert_sac.GATE_THRESHOLD


def test_generation_is_deterministic_and_worker_independent(offline: Path) -> None:
    task = "antmaze-medium-navigate"
    a = locomaze.generate_arrays(task, "ant", "medium", "navigate", (4, 40), workers=1, progress=False)
    b = locomaze.generate_arrays(task, "ant", "medium", "navigate", (4, 40), workers=2, progress=False)
    c = locomaze.generate_arrays(task, "ant", "medium", "navigate", (4, 40), seed=1, workers=1, progress=False)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["observations"], c["observations"])
    assert a["observations"].shape == (160, 29) and a["actions"].shape == (160, 8)
    assert np.abs(a["actions"]).max() <= 1.0
    np.testing.assert_allclose(a["observations"][:, :15], a["qpos"], atol=1e-6)  # OGBench's layout: qpos, qvel


def test_generated_dataset_round_trips_through_the_ogbench_loader(
    offline: Path, expert: Path, generated_home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("HARNESS_HOME", str(generated_home))  # the module's generation, made in a fresh home
    data = A.SUITE.dataset("antmaze-medium-stitch", "smoke")
    assert data.meta["inputs"] == {expert.name: file_digest(expert)}  # the expert it walks with: in the manifest
    assert fingerprint(data)["inputs"] == data.meta["inputs"]
    episodes, steps = locomaze.maze_named("medium").dataset_size("stitch", "smoke")
    assert data.num_episodes == episodes and data.obs_dim == 29 and data.goal_dims is None
    path = A.GENERATED.dataset_path("antmaze-medium-stitch", "smoke")
    raw = load_ogbench_npz(path.with_name(path.stem + "-ogbench.npz"))
    np.testing.assert_array_equal(raw.observations, data.observations)
    np.testing.assert_array_equal(raw.actions, data.actions)
    np.testing.assert_array_equal(raw.episode_ends, data.episode_ends)
    assert data.meta["maze_map"] == locomaze.maze_named("medium").walls("ant").tolist()  # `data plot` draws the walls
    from ogbench.utils import load_dataset  # OGBench's own loader reads the file as one of its datasets

    theirs = load_dataset(str(path.with_name(path.stem + "-ogbench.npz")))
    np.testing.assert_array_equal(theirs["observations"], data.observations)
    np.testing.assert_array_equal(theirs["next_observations"], data.next_observations)


def test_tasks_work_offline_and_the_run_says_which(
    offline: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import harness.grid
    from harness import cli

    assert set(A.GENERATED.tasks) == {
        f"antmaze-{m}-{k}" for m in ("medium", "large", "giant", "ultra") for k in ("navigate", "stitch")
    }
    assert A.SUITE.tasks == A.D4RL_TASKS + A.D4RL_GEN.tasks + A.GENERATED.tasks
    seen: list = []
    monkeypatch.setattr(harness.grid, "run_grid", lambda cells, configs, opts, argv: seen.extend(cells) or 0)
    assert (
        cli.main(
            [
                "run",
                "--suite",
                "antmaze",
                "--algos",
                "hiql,rdhrl",
                "--seeds",
                "3",
                "--profile",
                "cpu",
                "--out",
                str(offline / "run"),
            ]
        )
        == 0
    )
    first = capsys.readouterr().out.splitlines()[0]
    assert "no D4RL files" in first and "generated" in first
    assert {c.task for c in seen} == set(A.GENERATED.tasks) and len(seen) == 8 * 2 * 3
    # With a D4RL dataset in place, the D4RL tasks run as before.
    metadata = offline / "minari" / "D4RL/antmaze/medium-diverse-v1" / "data" / "metadata.json"
    metadata.parent.mkdir(parents=True)
    metadata.write_text("{}")
    assert A.SUITE.default_tasks()[0] == ("antmaze-medium-diverse",)


def test_generated_task_settings_reach_the_whole_family() -> None:
    from harness import registry

    for algo in ("hiql", "hgcbc", "rdhrl", "rdhrl-te", "rdhgcbc"):
        config = registry.get_algorithm(algo).config("cpu", A.SUITE.algo_overrides("antmaze-ultra-stitch", algo))
        assert (config.waysteps, config.high_p_randomgoal, config.discount) == (50, 0.5, 0.995), algo
    hiql = registry.get_algorithm("hiql").config("cpu", A.SUITE.algo_overrides("antmaze-large-navigate", "hiql"))
    assert (hiql.low_alpha, hiql.high_alpha, hiql.high_p_randomgoal, hiql.waysteps) == (3.0, 3.0, 0.0, 25)
    rdhrl = registry.get_algorithm("rdhrl").config("cpu", A.SUITE.algo_overrides("antmaze-giant-stitch", "rdhrl"))
    assert (rdhrl.n_clusters, rdhrl.min_future_clusters, rdhrl.discount) == (66, 4, 0.995)
    assert rdhrl.cluster_features == "xy"  # K-Means on the ant's position, not its joints


def test_cpu_budget_is_per_maze_and_the_command_line_overrides_it() -> None:
    """The calibrated cpu budgets: 50k updates on medium, 200k on the larger mazes; --steps wins."""
    from harness.cell import budget_for
    from harness.results import Cell

    def budget(task: str, steps: int | None = None) -> tuple[int, int]:
        b = budget_for(Cell("antmaze", task, "hiql", 0, "cpu"), train_steps=steps)
        return b.train_steps, b.eval_every

    assert budget("antmaze-medium-navigate") == budget("antmaze-medium-stitch") == (50_000, 10_000)
    assert budget("antmaze-large-navigate") == budget("antmaze-ultra-stitch") == (200_000, 25_000)
    assert budget("antmaze-large-navigate", steps=30_000) == (30_000, 25_000)
    assert budget("antmaze-large-diverse") == (50_000, 10_000)  # the D4RL tasks: not calibrated here


def test_pointmaze_cpu_budget_is_per_maze() -> None:
    """Pointmaze's cpu budget: 18k updates on medium, 50k on the larger mazes (the calibration's figures)."""
    from harness.cell import budget_for
    from harness.results import Cell

    def budget(task: str) -> tuple[int, int]:
        b = budget_for(Cell("pointmaze", task, "rdhrl", 0, "cpu"))
        return b.train_steps, b.eval_every

    assert budget("pointmaze-medium-navigate") == budget("pointmaze-medium-stitch") == (18_000, 9_000)
    assert budget("pointmaze-large-navigate") == budget("pointmaze-giant-stitch") == (50_000, 10_000)


def test_oracle_gate_measures_a_controller() -> None:
    """The gate's measurement on the point mass: following the oracle direction reaches every goal."""
    assert locomaze.oracle_success_rate("point", "medium", locomaze.controller("point"), episodes_per_task=1) == 1.0
    assert locomaze.oracle_success_rate("point", "medium", lambda ob, d: -d, episodes_per_task=1) == 0.0


def test_sac_trains_a_few_fused_steps() -> None:
    cfg = ant_expert_sac.SACConfig(train_steps=96, seed_steps=32, num_envs=4, final_eval_episodes=2)
    params, figures = ant_expert_sac.train(cfg, seed=0, log=lambda _: None)
    assert figures["updates"] == (96 - 32) + 4 and figures["evaluations"][-1]["episodes"] == 2
    trained = flatten_dict(params, sep="/")
    start = flatten_dict(jax.device_get(ant_expert_sac.init_state(0, cfg).params["actor"]), sep="/")  # train's start
    assert trained.keys() == start.keys() and all(np.isfinite(np.asarray(v)).all() for v in trained.values())
    moved = {k: float(np.abs(np.asarray(trained[k]) - np.asarray(v)).max()) for k, v in start.items()}
    assert all(m > 1e-4 for m in moved.values()), moved  # 68 Adam updates at lr 1e-4 move every actor weight


def test_retrain_ships_the_best_screened_snapshot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """retrain keeps the late snapshots, screens them on episodes the gate does not use, ships the best."""
    calls = []

    def fake_rate(loco: str, maze: str, act: object, episodes_per_task: int = 10, seed: int = 0) -> float:
        calls.append((maze, episodes_per_task, seed))
        screened = sum(1 for call in calls if call[2] == ant_expert_sac.SCREEN_SEED)
        return {1: 0.5, 2: 0.95, 3: 0.95, 4: 0.6}[screened] if seed == ant_expert_sac.SCREEN_SEED else 0.92

    monkeypatch.setattr(locomaze, "oracle_success_rate", fake_rate)
    cfg = ant_expert_sac.SACConfig(
        train_steps=96, seed_steps=32, num_envs=4, eval_every=12, eval_episodes=1, final_eval_episodes=1
    )
    card = ant_expert_sac.retrain(tmp_path / "ant.npz", seed=0, cfg=cfg, log=lambda _: None)
    selection = card["training"]["selection"]  # evaluations every 12 steps; candidates from 0.6 x 96 on
    assert selection["screening_success"] == {"60": 0.5, "72": 0.95, "84": 0.95, "96": 0.6}
    assert selection["chosen_env_steps"] == 84  # the best; of a tie, the later snapshot
    assert card["quality_gate"]["oracle_success"] == {"medium": 0.92, "large": 0.92}
    assert card["command"] == "harness data expert ant --seed 0 --steps 96"
    assert {seed for _, _, seed in calls} == {0, ant_expert_sac.SCREEN_SEED}
    assert (tmp_path / "ant.npz").is_file() and not (tmp_path / "ant-rejected.npz").exists()


def test_generated_antmaze_cell_end_to_end(
    offline: Path, expert: Path, generated_home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The default suite's antmaze cell: generated smoke data (the expert in its fingerprint), 200 GCBC updates,
    one evaluation (an episode on each of the task's evaluation goals, the real ant) written as the cell's row,
    checkpoint and done marker. In process, the body of a grid's Ray task (`run_group`), without Ray's start-up;
    `harness run` itself on antmaze: test_generated_antmaze_smoke_cell (slow)."""
    from harness.cell import Budget, prepare, resolve_config, run_group
    from harness.registry import get_algorithm
    from harness.results import Cell, ResultsStore, load_results

    monkeypatch.setenv("HARNESS_HOME", str(generated_home))  # the module's generation, made in a fresh home
    cell = Cell("antmaze", "antmaze-medium-stitch", "gcbc", 0, "smoke")
    data = A.SUITE.dataset(cell.task, "smoke")
    assert fingerprint(data)["inputs"] == {expert.name: file_digest(expert)}
    store = ResultsStore(offline / "run")
    budget = Budget(train_steps=200, eval_every=200, eval_episodes=1, chunk=100)
    run_group([cell], store, data, prepare(get_algorithm(cell.algo), data, resolve_config(cell)), budget)
    assert store.is_done(cell), (store.root / "logs" / f"{cell.cell_id}.log").read_text()[-2000:]
    assert store.checkpoint_steps(cell.cell_id) == [200]
    (row,) = load_results([store.root]).to_dict("records")
    assert (row["step"], row["final"], row["suite"], row["task"]) == (200, True, "antmaze", cell.task)
    assert {k for k in row if k.startswith("task/")} == {f"task/{t.name}" for t in A.SUITE.eval_tasks(cell.task)}
    metrics = {k: v for k, v in row.items() if k.startswith("metric/")}
    assert metrics and all(np.isfinite(v) for v in metrics.values()) and 0.0 <= row["score"] <= 100.0


@pytest.mark.slow  # ~1.5 min on 2 cores: generation, Ray, a cell, 5 ant episodes of 1000 steps
def test_generated_antmaze_smoke_cell(offline: Path, expert: Path) -> None:
    proc = harness(
        "run",
        "--suite",
        "antmaze",
        "--tasks",
        "antmaze-medium-stitch",
        "--algos",
        "gcbc",
        "--seeds",
        "1",
        "--profile",
        "smoke",
        "--steps",
        "100",
        "--eval-every",
        "100",
        "--eval-episodes",
        "1",
        "--quiet",
        "--out",
        str(offline / "run"),
        env={"HARNESS_HOME": str(offline / "home")},
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert len(list((offline / "run" / "rows").glob("*/*.json"))) == 1
    (entry,) = json.loads((offline / "run" / "manifest.json").read_text())["cells"].values()
    assert entry["data"]["inputs"] == {expert.name: file_digest(expert)} and entry["data"]["arrays"].startswith(
        "blake2b:"
    )
