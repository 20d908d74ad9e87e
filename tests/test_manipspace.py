"""The manipspace suite: OGBench's manipulation data generated here with OGBench's oracles (smoke sizes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.errors import HarnessError
from suites import generation
from suites import manipspace as M

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::DeprecationWarning")

TASK = "cube-single-play"


@pytest.fixture(scope="module")
def home(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("manip_home")


@pytest.fixture
def in_home(home: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("HARNESS_HOME", str(home))
    return home


@pytest.fixture
def smoke(in_home: Path):  # noqa: ANN201
    """cube-single-play at the smoke profile (4 training + 1 validation episodes of 201 states), made once."""
    return M.SUITE.generate(TASK, "smoke", workers=1)


def test_generation_is_deterministic_per_episode_and_worker_independent() -> None:
    one = M.generate_arrays("cube-double-play", 3, 40, workers=1, progress=False)
    two = M.generate_arrays("cube-double-play", 3, 40, workers=2, progress=False)
    assert one.keys() == two.keys()
    for key in one:
        np.testing.assert_array_equal(one[key], two[key], err_msg=key)
    other = M.generate_arrays("cube-double-play", 3, 40, seed=1, workers=1, progress=False)
    assert not np.array_equal(one["observations"], other["observations"])
    # An episode does not depend on the episodes run before it in its process's env: episode 2 in a fresh env.
    fresh = M.make_data_env(M.ENVS["cube-double"], 40)
    seed = generation.episode_seed("cube-double-play", 0, 2)
    alone, _ = M.run_episode(M.ENVS["cube-double"], "play", fresh, seed)
    for key in alone:
        np.testing.assert_array_equal(alone[key], one[key][80:], err_msg=key)


def test_arrays_follow_ogbench_layout_per_env() -> None:
    """Every env: OGBench's observation size, qpos/qvel of the state, button_states only where there are buttons."""
    dims = {"cube-single": (28, 21, 0), "cube-double": (37, 28, 0), "scene": (40, 25, 2), "puzzle-3x3": (55, 23, 9)}
    for env, (obs_dim, nq, buttons) in dims.items():
        a = M.generate_arrays(f"{env}-play", 1, 12, workers=1, progress=False)
        assert a["observations"].shape == (12, obs_dim) and a["observations"].dtype == np.float32, env
        assert a["actions"].shape == (12, 5) and np.abs(a["actions"]).max() <= 1.0
        assert a["qpos"].shape == (12, nq) and a["qvel"].dtype == np.float32
        assert a["terminals"].dtype == bool and a["terminals"].tolist() == [False] * 11 + [True]
        if buttons:
            assert a["button_states"].shape == (12, buttons) and a["button_states"].dtype == np.int64
        else:
            assert "button_states" not in a
        layout = M.observation_layout(M.ENVS[env])
        assert layout["objects"][-1] == obs_dim - 1 and set(layout["task"]) <= set(layout["objects"])


def test_task_features_are_the_objects_state() -> None:
    """The `task` feature set reads the env's own object state (scene: cube xyz, button states, drawer, window)."""
    spec = M.ENVS["scene"]
    env = M.make_data_env(spec, 10)
    ob, info = env.reset(seed=3)
    task = ob[M.observation_layout(spec)["task"]]
    cube = (info["privileged/block_0_pos"] - np.array([0.425, 0.0, 0.0])) * 10.0
    buttons = np.concatenate([np.eye(2)[int(info[f"privileged/button_{i}_state"])] for i in range(2)])
    drawer, window = info["privileged/drawer_pos"][0] * 18.0, info["privileged/window_pos"][0] * 15.0
    np.testing.assert_allclose(task, np.concatenate([cube, buttons, [drawer, window]]), rtol=1e-5, atol=1e-6)


def test_a_new_target_is_set_when_the_oracle_finishes() -> None:
    """Within one episode the oracle finishes targets and gets new ones: the puzzle's buttons change several times."""
    a = M.generate_arrays("puzzle-3x3-play", 1, 150, workers=1, progress=False)
    assert a["new_targets"][0] >= 2
    presses = (np.diff(a["button_states"], axis=0) != 0).any(axis=1).sum()
    assert presses >= 2  # more than the first target's press
    cube = M.generate_arrays("cube-single-noisy", 1, 201, workers=1, progress=False)
    assert cube["new_targets"][0] >= 1


def test_scene_health_check() -> None:
    qpos = np.zeros((5, 25))
    qpos[:, 14:17] = [0.4, 0.0, 0.02]  # on the table, in view
    assert M.scene_is_healthy(qpos)
    right = qpos.copy()
    right[3, 15] = 0.29  # too far right
    assert not M.scene_is_healthy(right)
    left = qpos.copy()
    left[2, 15:17] = [-0.31, 0.02]  # too far left, below the drawer
    assert not M.scene_is_healthy(left)
    drawer = qpos.copy()
    drawer[2, 15:17] = [-0.31, 0.07]  # as far left, but in the drawer
    assert M.scene_is_healthy(drawer)


def test_an_unhealthy_scene_episode_is_made_again_from_its_retry_seed(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    real = M.scene_is_healthy
    monkeypatch.setattr(M, "scene_is_healthy", lambda qpos: bool(calls.append(1)) or len(calls) > 1)
    part = M._generate_episodes(("scene-noisy", 0, [0], 20))
    assert part["attempts"].tolist() == [2]
    env = M.make_data_env(M.ENVS["scene"], 20)
    retry, _ = M.run_episode(M.ENVS["scene"], "noisy", env, generation.episode_seed("scene-noisy", 0, 0, attempt=1))
    np.testing.assert_array_equal(part["observations"], retry["observations"])
    first, _ = M.run_episode(M.ENVS["scene"], "noisy", env, generation.episode_seed("scene-noisy", 0, 0))
    assert not np.array_equal(first["observations"], retry["observations"]) and real(first["qpos"])


def test_dataset_is_cached_with_ogbench_files_that_ogbench_loads(smoke, in_home: Path) -> None:  # noqa: ANN001
    import ogbench
    from ogbench.utils import load_dataset

    path = M.SUITE.dataset_path(TASK, "smoke")
    train_file, val_file = generation.ogbench_path(path), generation.ogbench_path(path, "-val")
    assert path.is_file() and train_file.is_file() and val_file.is_file()
    assert smoke.size == 4 * 200 and smoke.num_episodes == 4 and smoke.goal_dims is None
    assert set(smoke.extras) == {"qpos", "qvel"} and smoke.extras["qpos"].shape == (800, 21)
    train = load_dataset(str(train_file), add_info=True)
    np.testing.assert_array_equal(train["observations"], smoke.observations)
    np.testing.assert_array_equal(train["next_observations"], smoke.next_observations)
    np.testing.assert_array_equal(train["actions"], smoke.actions)
    np.testing.assert_array_equal(train["terminals"].astype(bool), smoke.episode_ends)
    np.testing.assert_array_equal(train["qpos"], smoke.extras["qpos"])
    compact = load_dataset(str(train_file), compact_dataset=True)
    assert len(compact["observations"]) == 4 * 201 and compact["valids"].sum() == 800
    train2, val = ogbench.make_env_and_datasets(
        M.ogbench_name(TASK), dataset_path=str(train_file), dataset_only=True, add_info=True
    )
    assert len(train2["observations"]) == 800 and len(val["observations"]) == 200  # 1 validation episode
    assert not np.array_equal(val["observations"], train["observations"][:200])
    again = M.SUITE.dataset(TASK, "smoke")  # cached: read back, not generated
    np.testing.assert_array_equal(again.observations, smoke.observations)
    assert again.meta["feature_sets"]["task"] == [19, 20, 21]


def test_a_damaged_cached_dataset_is_named_and_regenerated(smoke, capsys: pytest.CaptureFixture) -> None:  # noqa: ANN001
    path = M.SUITE.dataset_path(TASK, "smoke")
    path.write_bytes(path.read_bytes()[:1000])
    again = M.SUITE.generate(TASK, "smoke", workers=1)
    err = capsys.readouterr().err
    assert f"cached dataset {path} is unreadable (BadZipFile" in err and "regenerating it" in err
    np.testing.assert_array_equal(again.observations, smoke.observations)


def interrupted_after_two_jobs(monkeypatch: pytest.MonkeyPatch) -> list[list[int]]:
    """Generate TASK's smoke data (5 jobs of one episode), stopped after 2 jobs; from then on, the list returned
    collects the episodes of each job that runs."""
    real, ran = M._generate_episodes, []

    def stopped_after_two(job):  # noqa: ANN001, ANN202
        if len(ran) == 2:
            raise KeyboardInterrupt
        ran.append(job[2])
        return real(job)

    monkeypatch.setattr(M, "_generate_episodes", stopped_after_two)
    with pytest.raises(KeyboardInterrupt):
        M.SUITE.generate(TASK, "smoke", workers=1)
    ran.clear()
    monkeypatch.setattr(M, "_generate_episodes", lambda job: ran.append(job[2]) or real(job))
    return ran


def test_an_interrupted_generation_starts_again_from_its_finished_jobs(
    smoke,  # noqa: ANN001
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A generation stopped after 2 of its 5 jobs (one episode each): the finished ones wait in
    `<stem>-partial/`; the next generation runs only the jobs not there (a damaged part counts as not there),
    makes the dataset an uninterrupted generation makes, and removes the spool."""
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path))
    ran = interrupted_after_two_jobs(monkeypatch)
    spool = M.SUITE.dataset_path(TASK, "smoke").with_name(f"{TASK}-smoke-seed0-partial")
    assert sorted(p.name for p in spool.iterdir()) == ["job-00000.npz", "job-00001.npz"]
    (spool / "job-00001.npz").write_bytes((spool / "job-00001.npz").read_bytes()[:500])  # cut short
    again = M.SUITE.generate(TASK, "smoke", workers=1)
    assert ran == [[1], [2], [3], [4]]  # episode 0 came from the spool
    np.testing.assert_array_equal(again.observations, smoke.observations)
    np.testing.assert_array_equal(again.actions, smoke.actions)
    assert not spool.exists()


def test_bad_input_ends_in_one_line(in_home: Path, capsys: pytest.CaptureFixture) -> None:
    from harness.cli import main

    with pytest.raises(HarnessError, match="unknown task 'cube-triple-play'; valid choices: cube-single-play"):
        M.SUITE.dataset("cube-triple-play", "smoke")
    with pytest.raises(HarnessError, match="unknown profile 'tiny' for scene-play; valid: paper, cpu, smoke"):
        M.SUITE.dataset("scene-play", "tiny")
    assert main(["data", "generate", "scene-play", "--profile", "tiny"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown profile 'tiny'" in err
    with pytest.raises(HarnessError, match="unknown task"):
        M.SUITE.eval_tasks("scene-v0")


def test_evaluation_is_ogbench_own_env() -> None:
    tasks = M.SUITE.eval_tasks("puzzle-3x3-noisy")
    assert [t.options for t in tasks] == [{"task_id": i} for i in range(1, 6)]
    env = M.SUITE.make_env("puzzle-3x3-noisy")
    assert env.env.spec.id == "puzzle-3x3-v0" and env.max_episode_steps == 500
    ob, goal = env.reset(tasks[0], seed=0)
    assert ob.shape == goal.shape == (55,)
    # The env's own random steps before it records the goal are seeded too: one seed, one goal observation.
    again, other = env.reset(tasks[0], seed=0), env.reset(tasks[0], seed=1)
    np.testing.assert_array_equal(again[0], ob)
    np.testing.assert_array_equal(again[1], goal)
    assert not np.array_equal(other[1], goal)


def test_ogbench_settings_reach_hiql_and_the_hierarchical_family() -> None:
    from harness import registry

    def config(algo: str, task: str = "scene-noisy"):  # noqa: ANN202
        return registry.get_algorithm(algo).config("cpu", M.SUITE.algo_overrides(task, algo))

    hiql = config("hiql")
    assert (hiql.waysteps, hiql.low_alpha, hiql.high_alpha, hiql.high_p_randomgoal) == (10, 3.0, 3.0, 0.0)
    for algo in ("hgcbc", "rdhrl", "rdhrl-te", "rdhgcbc"):
        assert config(algo, "cube-double-play").waysteps == 10, algo
    assert config("hgcbc").low_alpha == 0.0  # behaviour cloning keeps no temperature
    assert config("rdhrl").cluster_features == "suite:task"
    assert config("gciql").expectile == 0.9


def test_tre_clusters_on_the_suite_feature_set(smoke) -> None:  # noqa: ANN001
    import dataclasses

    from algorithms import rdhrl
    from harness import registry

    cfg = registry.get_algorithm("rdhrl").config("smoke", M.SUITE.algo_overrides(TASK, "rdhrl"))
    assert rdhrl.cluster_dims(smoke, cfg) == [19, 20, 21]  # the cube's xyz, not the arm
    prepared = rdhrl.prepare(smoke, dataclasses.replace(cfg, n_clusters=10))
    assert prepared.info["cluster_dims"] == [19, 20, 21] and prepared.info["n_regions"] > 0
    with pytest.raises(HarnessError, match="declares no feature set 'hands' \\(it declares: arm, objects, task\\)"):
        rdhrl.cluster_dims(smoke, dataclasses.replace(cfg, cluster_features="suite:hands"))
    with pytest.raises(HarnessError, match="or 'suite:NAME'"):
        dataclasses.replace(cfg, cluster_features="suite:")


def test_profiles_and_dataset_sizes() -> None:
    """paper: OGBench's protocol and data sizes; cpu: the (uncalibrated) placeholder budget; smoke: tiny data."""
    paper, cpu = M.SUITE.profiles["paper"], M.SUITE.profiles["cpu"]
    assert (paper.train_steps, paper.eval_every, paper.eval_episodes) == (1_000_000, 100_000, 50)
    assert (cpu.train_steps, cpu.eval_every, cpu.eval_episodes) == (200_000, 25_000, 10)
    assert M.dataset_size("scene-noisy", "paper") == M.dataset_size("scene-noisy", "cpu") == (1000, 100, 1001)
    assert M.dataset_size("scene-noisy", "smoke") == (4, 1, 201)


@pytest.mark.parametrize(
    ("task", "names"),
    [
        ("scene-play", ["cube_0", "button_0", "button_1", "drawer", "window"]),
        ("cube-double-play", ["cube_0", "cube_1"]),
        ("puzzle-3x3-play", [f"button_{i}" for i in range(9)]),
    ],
)
def test_sub_tasks_are_the_env_goal_conditions(task: str, names: list[str]) -> None:
    env, (first, *_) = M.SUITE.make_env(task), M.SUITE.eval_tasks(task)
    env.reset(first, seed=3)
    start = M.SUITE.sub_tasks(env)
    assert list(start) == names and not all(start.values())  # an evaluation task starts unsolved
    rng = np.random.default_rng(0)
    for _ in range(5):  # the env's own success is all its conditions at once
        _, success, _ = env.step(rng.uniform(-1, 1, env.env.action_space.shape))
        assert success == float(all(M.SUITE.sub_tasks(env).values()))


def test_a_generation_records_its_numerics_and_remakes_parts_spooled_under_others(
    smoke,  # noqa: ANN001
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The data record the numerical code paths they were made under (kept in the cache file, so in a run's
    manifest); a part spooled under other ones (an interrupted generation resumed with another OpenBLAS kernel,
    say) is made again rather than mixed in."""
    from harness.data.dataset import fingerprint

    assert smoke.meta["made_with"] == generation.numerics()
    assert fingerprint(smoke)["made_with"] == generation.numerics()
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path))
    ran = interrupted_after_two_jobs(monkeypatch)
    other = {"openblas": "Other", "numpy_simd": "X86_V3"}
    monkeypatch.setattr(generation, "numerics", lambda: other)
    again = M.SUITE.generate(TASK, "smoke", workers=1)
    assert ran == [[0], [1], [2], [3], [4]]  # nothing came from the spool
    assert again.meta["made_with"] == other
    assert M.SUITE.generate(TASK, "smoke", workers=1).meta["made_with"] == other  # read back from the cache file
