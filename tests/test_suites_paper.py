"""The paper suites (antmaze, kitchen, calvin, ogbench): data in the real published formats, evaluation on
the real envs, the published goal/success definitions on known states, and fast offline failures.

Each suite gets a tiny dataset written the way its real one is (Minari's DataCollector on the real env,
a D4RL-layout HDF5, HIQL's calvin.gz pickle layout, an OGBench npz), loaded through the suite, a GCBC
smoke cell trained on it and a few evaluation steps on the env (a stand-in simulator for CALVIN, whose
`calvin_env` is not installable from PyPI).
"""

from __future__ import annotations

import gzip
import os
import pickle
import subprocess
import sys
import time
import warnings
from pathlib import Path

import h5py
import jax
import minari
import mujoco
import numpy as np
import pytest

from harness.errors import DatasetError, HarnessError
from harness.evaluate import rollout_steps
from harness.suite import EvalTask
from suites import antmaze as A
from suites import calvin as C
from suites import kitchen as K
from suites import ogbench_suite as O

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::DeprecationWarning")

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def homes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every data location the suites read, pointed at an empty temporary directory."""
    monkeypatch.setenv("HARNESS_HOME", str(tmp_path / "home"))
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    monkeypatch.setenv("OGBENCH_DATA_DIR", str(tmp_path / "ogbench"))
    return tmp_path


def _gym_make(env_id: str, **kwargs):  # noqa: ANN202
    import gymnasium as gym

    A._register_gymnasium_robotics()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs)


def _collect_minari(env, dataset_id: str, episodes: int) -> minari.MinariDataset:  # noqa: ANN001
    """A few random-action episodes on the real env, recorded with Minari's DataCollector."""
    collector = minari.DataCollector(env)
    for seed in range(episodes):
        collector.reset(seed=seed)
        collector.action_space.seed(seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = collector.step(collector.action_space.sample())
            done = terminated or truncated
    dataset = collector.create_dataset(
        dataset_id,
        algorithm_name="random",
        author="test",
        author_email="t@example.com",
        code_permalink="none",
        description="test",
    )
    collector.close()
    return dataset


def _train_smoke(dataset, steps: int = 200):  # noqa: ANN001, ANN202
    """A GCBC smoke cell: `steps` updates in chunks of 100; the temperature-0 policy."""
    from algorithms.gcbc import GCBC
    from harness.data.samplers import device_tables
    from harness.plugin import Spec
    from harness.train import Trainer, init_state, make_policy

    config = GCBC.config("smoke")
    trainer = Trainer(GCBC, config, device_tables(dataset), chunk=100)
    state, key = init_state(GCBC, Spec(dataset.obs_dim, dataset.action_dim), config, seed=0)
    state, key, metrics = trainer.run(state, key, 0, steps)
    assert np.isfinite(metrics["actor_loss"])
    return make_policy(GCBC, state)


def _run_eval(policy, suite, task: str, envs, steps: int = 4) -> np.ndarray:  # noqa: ANN001
    """A few lockstep evaluation steps on `envs` over the task's evaluation tasks; final progress."""
    tasks = suite.eval_tasks(task)
    for env in envs:
        env.max_episode_steps = steps
    chosen = [tasks[i % len(tasks)] for i in range(len(envs))]
    progress, env_steps = rollout_steps(policy, envs, chosen, list(range(len(envs))), jax.random.PRNGKey(0))
    assert 0 < env_steps.sum() <= steps * len(envs)
    assert ((progress >= 0) & (progress <= 1)).all()
    assert 0.0 <= suite.score(progress) <= 100.0
    return progress


def _place_ant(env: A.AntMazeEvalEnv, xy: np.ndarray) -> None:
    ant = env.unwrapped.ant_env
    qpos = ant.data.qpos.copy()
    qpos[:2] = xy
    ant.set_state(qpos, np.zeros_like(ant.data.qvel))


# ================================================================ antmaze


def test_antmaze_tasks_env_ids_and_overrides() -> None:
    assert A.D4RL_TASKS == (
        "antmaze-medium-diverse",
        "antmaze-medium-play",
        "antmaze-large-diverse",
        "antmaze-large-play",
        "antmaze-ultra-diverse",
        "antmaze-ultra-play",
    )
    assert A.MINARI_IDS["antmaze-large-play"] == "D4RL/antmaze/large-play-v1"
    assert A.ENV_IDS["antmaze-medium-diverse"] == "AntMaze_Medium_Diverse_GR-v4"
    assert A.ENV_IDS["antmaze-large-play"] == "AntMaze_Large-v4"
    assert A.ultra_path("diverse").name == "Ant_maze_ultra_noisy_multistart_True_multigoal_True_sparse.hdf5"
    assert A.ultra_path("play").name == "Ant_maze_ultra_noisy_multistart_True_multigoal_False_sparse.hdf5"
    paper = A.SUITE.profiles["paper"]
    assert (paper.train_steps, paper.eval_every, paper.eval_episodes) == (1_000_000, 100_000, 50)

    from harness import registry

    assert registry.get_suite("antmaze") is A.SUITE
    hiql, gciql = registry.get_algorithm("hiql"), registry.get_algorithm("gciql")
    ultra = hiql.config("paper", A.SUITE.algo_overrides("antmaze-ultra-play", "hiql"))
    assert ultra.waysteps == 50
    assert hiql.config("paper", A.SUITE.algo_overrides("antmaze-large-play", "hiql")).waysteps == 25
    iql = gciql.config("paper", A.SUITE.algo_overrides("antmaze-ultra-diverse", "gciql"))
    assert (iql.discount, iql.expectile, iql.alpha) == (0.995, 0.7, 1.0)
    iql = gciql.config("paper", A.SUITE.algo_overrides("antmaze-medium-play", "gciql"))
    assert (iql.discount, iql.expectile, iql.alpha) == (0.99, 0.9, 3.0)
    for suite in (A.SUITE, K.SUITE, C.SUITE, O.SUITE):  # every override names a real config field
        for task in suite.tasks[:6]:
            for name, algo in registry.algorithms().items():
                algo.config("smoke", suite.algo_overrides(task, name))


def test_ultra_frames_put_d4rl_walls_start_and_goal_where_the_env_has_them() -> None:
    """D4RL (maze_env.py) puts the block of wall cell (i, j) at (s*j - tx, s*i - ty) with the torso at the
    reset cell; the converted positions must be exactly the env's wall geoms, start and goal cells."""
    env = A.SUITE.make_env("antmaze-ultra-diverse")
    model, maze = env.unwrapped.ant_env.model, env.unwrapped.maze
    d4rl = A.ultra_d4rl_map()
    rows, cols, s = len(d4rl), len(d4rl[0]), 4.0
    (ri, rj), (gi, gj) = (1, 1), (10, 14)
    assert d4rl[ri][rj] == "R" and d4rl[gi][gj] == "G"
    walls = [(i, j) for i in range(rows) for j in range(cols) if d4rl[i][j] == 1]
    for i, j in walls:
        d4rl_xy = np.array([s * j - s * rj, s * i - s * ri])
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"block_{rows - 1 - i}_{j}")
        assert gid >= 0, (i, j)
        np.testing.assert_allclose(model.geom_pos[gid][:2], A.d4rl_to_env_xy(d4rl_xy, d4rl))
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)]
    assert sum(n.startswith("block_") for n in names) == len(walls)
    # The ant starts at D4RL's origin; HIQL's ultra goal cell centre is (52, 36) (its render code uses x/52, y/36).
    np.testing.assert_allclose(maze.unique_reset_locations[0], A.d4rl_to_env_xy([0.0, 0.0], d4rl))
    np.testing.assert_allclose(maze.unique_goal_locations[0], A.d4rl_to_env_xy([52.0, 36.0], d4rl))
    np.testing.assert_allclose(A.d4rl_to_env_offset(d4rl), [-26.0, -18.0])
    xy = np.array([[13.7, -1.2], [52.3, 36.9]])
    np.testing.assert_allclose(A.env_to_d4rl_xy(A.d4rl_to_env_xy(xy, d4rl), d4rl), xy)


def _write_ultra_hdf5(path: Path, rng: np.random.Generator, steps: int = 20) -> dict[str, np.ndarray]:
    """A D4RL-layout file (the TAP/HIQL ultra layout): 4 episodes wandering inside free cells, xy in D4RL's
    frame, terminals/timeouts that do not mark the episodes (as in the real files)."""
    d4rl = A.ultra_d4rl_map()
    cells = [(1, 1), (5, 9), (10, 14), (3, 12)]
    assert all(d4rl[i][j] != 1 for i, j in cells)
    xy, qpos, episode = [], [], []
    for e, (i, j) in enumerate(cells):
        centre = np.array([4.0 * j - 4.0, 4.0 * i - 4.0])  # D4RL: (s*j - tx, s*i - ty), torso at R = (1, 1)
        walk = np.clip(np.cumsum(rng.uniform(-0.1, 0.1, (steps, 2)), axis=0), -1.5, 1.5)
        xy.append(centre + walk)
        episode.append(np.full(steps, e))
    xy = np.concatenate(xy)
    n = len(xy)
    proprio = rng.normal(0.0, 0.1, (n, 27)).astype(np.float32)
    observations = np.concatenate([xy, proprio], axis=1).astype(np.float32)
    qpos = np.concatenate([xy, proprio[:, :13]], axis=1)
    with h5py.File(path, "w") as f:
        f["observations"] = observations
        f["actions"] = rng.uniform(-1, 1, (n, 8)).astype(np.float32)
        f["rewards"] = np.zeros(n, np.float32)
        f["terminals"] = np.arange(n) % 7 == 3  # goal-reached flags, not episode ends
        f["timeouts"] = np.zeros(n, bool)
        f["infos/goal"] = np.tile([52.3, 36.4], (n, 1)).astype(np.float32)
        f["infos/qpos"] = qpos.astype(np.float32)
        f["infos/qvel"] = proprio[:, 13:].astype(np.float32)
    return {"observations": observations, "episode": np.concatenate(episode)}


def test_ultra_hdf5_loads_into_the_env_frame_and_lands_in_free_cells(homes: Path) -> None:
    path = A.ultra_path("diverse")
    path.parent.mkdir(parents=True)
    written = _write_ultra_hdf5(path, np.random.default_rng(0))

    data = A.SUITE.dataset("antmaze-ultra-diverse", "smoke")

    assert data.obs_dim == 29 and data.num_episodes == 4 and data.size == 4 * 19  # ends from xy jumps
    keep = np.concatenate([np.arange(e * 20, e * 20 + 19) for e in range(4)])
    offset = np.array([-26.0, -18.0], np.float32)
    np.testing.assert_allclose(data.observations[:, :2], written["observations"][keep, :2] + offset, rtol=1e-6)
    np.testing.assert_array_equal(data.observations[:, 2:], written["observations"][keep, 2:])
    np.testing.assert_allclose(data.next_observations[:, :2], written["observations"][keep + 1, :2] + offset, rtol=1e-6)
    np.testing.assert_allclose(data.extras["infos/qpos"][:, :2], data.observations[:, :2])
    env = A.SUITE.make_env("antmaze-ultra-diverse")
    env_map = env.unwrapped.maze.maze_map
    for x, y in np.concatenate([data.observations[:, :2], data.next_observations[:, :2]]):
        i, j = env.unwrapped.maze.cell_xy_to_rowcol(np.array([x, y]))
        assert env_map[i][j] != 1, (x, y, i, j)
    goal_cell = env.unwrapped.maze.cell_xy_to_rowcol(data.extras["infos/goal"][0])
    assert env_map[goal_cell[0]][goal_cell[1]] == "g"


def test_antmaze_goal_and_success_radius_on_known_states() -> None:
    env = A.SUITE.make_env("antmaze-medium-diverse")
    assert env.max_episode_steps == 1000
    obs, goal = env.reset(EvalTask("d4rl-goal"), seed=0)
    assert obs.shape == goal.shape == (29,)
    np.testing.assert_array_equal(goal[2:], obs[2:])  # an observation with the goal xy written in
    # D4RL's fixed goal cell (6, 6) of the medium maze is at (10, -10) in gymnasium-robotics' frame (+-1 noise).
    assert np.abs(goal[:2] - [10.0, -10.0]).max() <= 1.0 and np.abs(obs[:2] - [-10.0, 10.0]).max() <= 1.0
    _place_ant(env, goal[:2] + [0.3, 0.0])
    _, progress, done = env.step(np.zeros(8))
    assert progress == 1.0 and done
    env.reset(EvalTask("d4rl-goal"), seed=0)
    _place_ant(env, goal[:2] + [0.6, 0.0])
    ob, progress, done = env.step(np.zeros(8))
    assert progress == 0.0 and not done and np.linalg.norm(ob[:2] - goal[:2]) > 0.5
    assert env.is_success(goal[:2] + [0.48, 0.0])  # D4RL's 0.5, not gymnasium-robotics' own 0.45
    assert not env.is_success(goal[:2] + [0.0, 0.52])

    env = A.SUITE.make_env("antmaze-large-play")
    _, goal = env.reset(EvalTask("d4rl-goal"), seed=1)
    assert np.abs(goal[:2] - [14.0, -12.0]).max() <= 1.0  # cell (7, 9)


def test_ultra_eval_env_uses_d4rl_goal_start_and_ant() -> None:
    env = A.SUITE.make_env("antmaze-ultra-play")
    assert env.max_episode_steps == 2000
    model = env.unwrapped.ant_env.model
    assert model.opt.timestep == 0.02 and env.unwrapped.ant_env.dt == pytest.approx(0.1)
    np.testing.assert_array_equal(model.actuator_gear[:, 0], 30.0)
    np.testing.assert_allclose(model.geom_solimp[:, :3], np.tile([0.8, 0.8, 0.01], (model.ngeom, 1)))
    goals = []
    for seed in range(5):
        obs, goal = env.reset(EvalTask("d4rl-goal"), seed=seed)
        d4rl_goal = A.env_to_d4rl_xy(goal[:2], A.ultra_d4rl_map())
        assert ((d4rl_goal >= [51.0, 35.0]) & (d4rl_goal <= [52.5, 36.5])).all()  # HIQL's d4rl_ext (TAP's shift)
        assert np.abs(A.env_to_d4rl_xy(obs[:2], A.ultra_d4rl_map())).max() <= 0.1  # D4RL start: origin +- 0.1
        goals.append(goal[:2])
    assert len({tuple(np.round(g, 4)) for g in goals}) == 5
    _, goal = env.reset(EvalTask("d4rl-goal"), seed=3)
    np.testing.assert_array_equal(goal[:2], goals[3])  # the goal is drawn from the episode seed
    _place_ant(env, goal[:2] + [0.0, 0.4])
    assert env.step(np.zeros(8))[1] == 1.0


def test_antmaze_minari_data_collector_smoke_cell(homes: Path) -> None:
    env = _gym_make("AntMaze_Medium_Diverse_GR-v4", continuing_task=True, reset_target=False, max_episode_steps=15)
    source = _collect_minari(env, "D4RL/antmaze/medium-diverse-v1", episodes=3)
    assert source.spec.env_spec.id == A.ENV_IDS["antmaze-medium-diverse"]

    data = A.SUITE.dataset("antmaze-medium-diverse", "smoke")

    assert A.SUITE.fetch("antmaze-medium-diverse") == homes / "minari" / "D4RL/antmaze/medium-diverse-v1"  # no download
    episodes = list(source.iterate_episodes())
    assert data.obs_dim == 29 and data.action_dim == 8 and data.num_episodes == 3 and data.size == 45
    first = episodes[0].observations
    np.testing.assert_allclose(data.observations[:15, :2], first["achieved_goal"][:-1], rtol=1e-6)
    np.testing.assert_allclose(data.observations[:15, 2:], first["observation"][:-1], rtol=1e-6)
    np.testing.assert_allclose(data.next_observations[14, :2], first["achieved_goal"][-1], rtol=1e-6)

    policy = _train_smoke(data)
    _run_eval(policy, A.SUITE, "antmaze-medium-diverse", [A.SUITE.make_env("antmaze-medium-diverse") for _ in range(2)])
    # Same 29-dim observations and 8-dim actions: the policy also runs on the ultra env.
    _run_eval(policy, A.SUITE, "antmaze-ultra-diverse", [A.SUITE.make_env("antmaze-ultra-diverse")])


# ================================================================ kitchen


@pytest.fixture(scope="module")
def kitchen_env() -> K.KitchenEvalEnv:
    return K.SUITE.make_env("kitchen-mixed")


def test_kitchen_goal_is_hiqls_and_progress_counts_subtasks(kitchen_env: K.KitchenEvalEnv) -> None:
    from gymnasium_robotics.envs.franka_kitchen.kitchen_env import OBS_ELEMENT_GOALS

    env = kitchen_env
    assert K.SUBTASKS["kitchen-mixed"] == ("microwave", "kettle", "bottom burner", "light switch")
    assert env.max_episode_steps == 280
    obs, goal = env.reset(EvalTask("all-subtasks"), seed=0)
    assert obs.shape == goal.shape == (30,)
    np.testing.assert_allclose(obs, env.unwrapped.data.qpos, atol=0.05)  # the 30 dims are the MuJoCo qpos
    np.testing.assert_array_equal(goal[:9], obs[:9])  # robot joints of the reset state
    expected = np.zeros(30, np.float32)
    expected[:9] = obs[:9]
    expected[22], expected[23:30] = OBS_ELEMENT_GOALS["microwave"][0], OBS_ELEMENT_GOALS["kettle"]
    expected[11:13], expected[17:19] = OBS_ELEMENT_GOALS["bottom burner"], OBS_ELEMENT_GOALS["light switch"]
    np.testing.assert_allclose(goal, expected)  # D4RL's goal vector: targets at the 4 subtasks' dims, zeros elsewhere

    _, progress, done = env.step(np.zeros(9))
    assert progress == 0.0 and not done
    data, model = env.unwrapped.data, env.unwrapped.model
    data.qpos[22] = OBS_ELEMENT_GOALS["microwave"][0]
    data.qpos[17:19] = OBS_ELEMENT_GOALS["light switch"]
    mujoco.mj_forward(model, data)
    _, progress, done = env.step(np.zeros(9))
    assert progress == 0.5 and not done
    assert K.SUITE.score(np.array([0.5, 1.0, 0.25])) == pytest.approx(58.333333)


def test_kitchen_minari_data_collector_smoke_cell(homes: Path, kitchen_env: K.KitchenEvalEnv) -> None:
    env = _gym_make("FrankaKitchen-v1", tasks_to_complete=list(K.SUBTASKS["kitchen-mixed"]), max_episode_steps=12)
    source = _collect_minari(env, "D4RL/kitchen/mixed-v2", episodes=2)

    data = K.SUITE.dataset("kitchen-mixed", "smoke")

    assert data.obs_dim == 30 and data.action_dim == 9 and data.num_episodes == 2 and data.size == 24
    first = next(source.iterate_episodes()).observations["observation"]
    np.testing.assert_allclose(data.observations[:12], first[:-1][:, K.QPOS_INDEX], rtol=1e-6)
    np.testing.assert_allclose(data.next_observations[11], first[-1][K.QPOS_INDEX], rtol=1e-6)

    policy = _train_smoke(data)
    _run_eval(policy, K.SUITE, "kitchen-mixed", [kitchen_env])


# ================================================================ calvin


def _calvin_episodes(rng: np.random.Generator) -> list[dict[str, np.ndarray]]:
    """HIQL's calvin.gz layout: a list of episodes {'obs' (T, 39), 'actions' (T, 7), 'dones' (T,)}; the
    last one is incomplete (fewer obs than dones) and is skipped, as HIQL's loader does."""

    def episode(t: int, dones: int | None = None) -> dict[str, np.ndarray]:
        n = dones or t
        return {
            "obs": rng.normal(size=(t, 39)).astype(np.float32),
            "actions": rng.uniform(-1, 1, (t, 7)),
            "dones": np.arange(n) == n - 1,
        }

    return [episode(12), episode(9), episode(5, dones=6)]


def _write_calvin_gz(path: Path, payload: object) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with gzip.open(path, "wb") as f:
        pickle.dump(payload, f)
    return path


def test_calvin_pickle_is_converted_only_with_opt_in_then_loaded(homes: Path) -> None:
    episodes = _calvin_episodes(np.random.default_rng(0))
    gz = _write_calvin_gz(C.pickle_path(), episodes)
    with pytest.raises(DatasetError, match="convert") as err:
        C.SUITE.dataset("calvin", "smoke")
    assert "\n" not in str(err.value) and "--allow-pickle" in str(err.value)
    with pytest.raises(DatasetError, match="arbitrary code") as err:
        C.convert_calvin_pickle(gz, allow_pickle=False)
    assert "\n" not in str(err.value) and not C.npz_path().exists()

    out = C.convert_calvin_pickle(gz, allow_pickle=True)

    assert out == C.npz_path() and sorted(p.name for p in out.parent.iterdir()) == ["calvin.gz", "calvin.npz"]
    data = C.SUITE.dataset("calvin", "smoke")
    assert data.obs_dim == 21 and data.action_dim == 7 and data.num_episodes == 2 and data.size == 11 + 8
    # HIQL: observations = obs[:-1, :21], next_observations = obs[1:, :21], actions = actions[:-1]
    for rows, ep in ((slice(0, 11), episodes[0]), (slice(11, 19), episodes[1])):
        np.testing.assert_array_equal(data.observations[rows], ep["obs"][:-1, :21])
        np.testing.assert_array_equal(data.next_observations[rows], ep["obs"][1:, :21])
        np.testing.assert_allclose(data.actions[rows], ep["actions"][:-1], rtol=1e-6)

    policy = _train_smoke(data)
    envs = [C.CalvinEvalEnv(_FakeCalvin(), base_observation=data.observations[0]) for _ in range(2)]
    _run_eval(policy, C.SUITE, "calvin", envs)


class _Exploit:
    def __reduce__(self):  # noqa: ANN204
        return (os.system, ("touch pwned",))


def test_calvin_conversion_refuses_code_even_with_opt_in(homes: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(homes)
    gz = _write_calvin_gz(homes / "evil.gz", [{"obs": _Exploit()}])
    with pytest.raises(DatasetError, match="refusing to load") as err:
        C.convert_calvin_pickle(gz, homes / "out.npz", allow_pickle=True)
    assert "\n" not in str(err.value) and "system" in str(err.value)
    assert not (homes / "pwned").exists() and not (homes / "out.npz").exists()
    (homes / "broken.gz").write_bytes(b"\x1f\x8b not really gzip")
    with pytest.raises(DatasetError, match="corrupt"):
        C.convert_calvin_pickle(homes / "broken.gz", homes / "out.npz", allow_pickle=True)
    with pytest.raises(DatasetError, match="lacks the keys"):
        C.convert_calvin_pickle(
            _write_calvin_gz(homes / "keys.gz", [{"observations": np.zeros((3, 21))}]),
            homes / "out.npz",
            allow_pickle=True,
        )


class _FakeCalvin:
    """A stand-in simulator: 21-dim states; completes one subtask every 2 steps."""

    def __init__(self) -> None:
        self.t = 0

    def reset(self, seed: int) -> np.ndarray:
        self.t = 0
        return np.random.default_rng(seed).normal(size=21).astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, set[str]]:
        assert action.shape == (7,)
        self.t += 1
        return np.full(21, self.t, np.float32), set(C.SUBTASKS[: self.t // 2])


def test_calvin_goal_progress_and_missing_simulator() -> None:
    base = np.arange(21, dtype=np.float32)
    env = C.CalvinEvalEnv(_FakeCalvin(), base_observation=base)
    obs, goal = env.reset(EvalTask("4-subtasks"), seed=0)
    assert env.max_episode_steps == 360 and obs.shape == goal.shape == (21,)
    np.testing.assert_array_equal(goal[:15], base[:15])
    np.testing.assert_allclose(goal[15:21], [0.25, 0.15, 0.0, 0.088, 1.0, 1.0])  # HIQL's CALVIN goal
    progress = [env.step(np.zeros(7))[1:] for _ in range(8)]
    assert [p for p, _ in progress] == [0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0]
    assert [d for _, d in progress] == [False] * 7 + [True]
    assert C.SUITE.score(np.array([1.0, 0.5])) == 75.0  # subtasks x 25: (4 + 2) / 2 x 25
    _, goal = C.CalvinEvalEnv(_FakeCalvin()).reset(EvalTask("4-subtasks"), seed=1)
    np.testing.assert_allclose(goal[:15], _FakeCalvin().reset(1)[:15])  # no dataset: the reset state

    if C.calvin_env_available():
        pytest.skip("calvin_env is installed here")
    with pytest.raises(HarnessError, match="calvin_env") as err:
        C.SUITE.make_env("calvin")
    assert "\n" not in str(err.value) and "not on PyPI" in str(err.value)


# ================================================================ ogbench


def test_ogbench_task_names_are_ogbench_envs() -> None:
    import gymnasium as gym
    import ogbench  # noqa: F401  (registers the envs)

    assert len(O.SUITE.tasks) == 47 and len(set(O.SUITE.tasks)) == 47
    for name in (
        "pointmaze-medium-navigate-v0",
        "antmaze-large-navigate-v0",
        "scene-play-v0",
        "antmaze-teleport-explore-v0",
        "puzzle-4x6-noisy-v0",
        "humanoidmaze-giant-stitch-v0",
    ):
        assert name in O.SUITE.tasks
    for task in O.SUITE.tasks:
        gym.spec(O.env_name(task))  # raises if OGBench registers no such env
    assert O.env_name("cube-double-play-v0") == "cube-double-v0"
    assert [t.options for t in O.SUITE.eval_tasks("scene-play-v0")] == [{"task_id": i} for i in range(1, 6)]


def test_ogbench_npz_smoke_cell_goal_and_success(homes: Path) -> None:
    task = "pointmaze-medium-navigate-v0"
    env = O.SUITE.make_env(task)
    assert env.max_episode_steps == 1000
    rng = np.random.default_rng(0)
    rows: dict[str, list[np.ndarray]] = {"observations": [], "actions": [], "terminals": [], "qpos": [], "qvel": []}
    for e in range(2):  # OGBench's published layout: visited states, terminals on each episode's last one
        ob, _ = env.env.reset(seed=e)
        for t in range(15):
            action = rng.uniform(-1, 1, 2)
            next_ob, _, _, _, info = env.env.step(action)
            for key, value in zip(rows, (ob, action, t == 14, info["prev_qpos"], info["prev_qvel"])):
                rows[key].append(np.asarray(value))
            ob = next_ob
    O.dataset_dir().mkdir(parents=True)
    np.savez_compressed(O.dataset_path(task), **{k: np.stack(v) for k, v in rows.items()})

    data = O.SUITE.dataset(task, "smoke")

    assert data.obs_dim == 2 and data.num_episodes == 2 and data.size == 28
    policy = _train_smoke(data)
    _run_eval(policy, O.SUITE, task, [O.SUITE.make_env(task) for _ in range(5)])

    obs, goal = env.reset(O.SUITE.eval_tasks(task)[2], seed=0)
    np.testing.assert_allclose(goal, env.unwrapped.cur_goal_xy, atol=1e-6)  # task 3's goal observation
    env.unwrapped.set_xy(goal + [0.2, 0.0])
    assert env.step(np.zeros(2))[1:] == (1.0, True)
    env.reset(O.SUITE.eval_tasks(task)[2], seed=0)
    env.unwrapped.set_xy(goal + [2.0, 0.0])
    assert env.step(np.zeros(2))[1] == 0.0


# ================================================================ offline CLI


def _cli(args: list[str], homes: Path) -> tuple[int, str, float]:
    env = {
        **os.environ,
        "HARNESS_HOME": str(homes / "home"),
        "MINARI_DATASETS_PATH": str(homes / "minari"),
        "OGBENCH_DATA_DIR": str(homes / "ogbench"),
        "HF_HOME": str(homes / "hf"),
        # whatever this machine's network, the fetch must behave as offline: an unreachable HTTPS proxy
        "HTTPS_PROXY": "http://127.0.0.1:9",
        "https_proxy": "http://127.0.0.1:9",
    }
    started = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "harness.cli", *args], capture_output=True, text=True, env=env, cwd=REPO, timeout=60
    )
    return done.returncode, done.stderr, time.monotonic() - started


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (
            ["data", "fetch", "antmaze-medium-diverse"],
            ["cannot reach", "minari download D4RL/antmaze/medium-diverse-v1"],
        ),
        (["data", "fetch", "antmaze-ultra-play"], ["cannot reach", "multigoal_False_sparse.hdf5", "antmaze-ultra"]),
        (["data", "fetch", "kitchen-partial"], ["cannot reach", "D4RL/kitchen/partial-v2"]),
        (["data", "fetch", "antmaze-large-navigate-v0"], ["cannot reach", "antmaze-large-navigate-v0-val.npz"]),
        (["data", "info", "antmaze-medium-diverse", "--profile", "smoke"], ["not found", "MINARI_DATASETS_PATH"]),
        (
            ["data", "info", "antmaze-ultra-diverse", "--profile", "smoke"],
            ["not found", "harness data fetch", "github.com/ZhengyaoJiang/d4rl/releases"],
        ),
        (["data", "info", "calvin", "--profile", "smoke"], ["not found", "calvin.gz", "--allow-pickle"]),
    ],
)
def test_offline_fetch_and_missing_data_fail_fast_in_one_line(homes: Path, args: list[str], needles: list[str]) -> None:
    rc, stderr, elapsed = _cli(args, homes)
    assert rc != 0
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("harness: error: "), stderr
    for needle in needles:
        assert needle in lines[0]
    assert elapsed < 5.0


def test_calvin_convert_command_needs_opt_in(homes: Path) -> None:
    gz = _write_calvin_gz(homes / "calvin.gz", _calvin_episodes(np.random.default_rng(1)))
    base = [sys.executable, "-m", "suites.calvin", "convert", str(gz), "--out", str(homes / "c.npz")]
    refused = subprocess.run(base, capture_output=True, text=True, cwd=REPO, timeout=60)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1 and not (homes / "c.npz").exists()
    done = subprocess.run([*base, "--allow-pickle"], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "2 episodes" in done.stdout and (homes / "c.npz").is_file()


def test_family_settings_reach_the_whole_family() -> None:
    """A row for the hierarchical family reaches HIQL, HGCBC, every RD-HRL variant and RD-HGCBC."""
    from harness.registry import algorithms
    from suites.pointmaze import SUITE as POINT
    from suites.settings import in_family

    family = [n for n in algorithms() if in_family(n, "hierarchical")]
    assert {"hiql", "hgcbc", "rdhrl", "rdhrl-paper", "rdhrl-tre", "rdhrl-ti", "rdhgcbc"} <= set(family)
    assert not in_family("gcbc", "hierarchical") and not in_family("gciql", "hierarchical")
    for name in family:
        assert A.SUITE.algo_overrides("antmaze-ultra-play", name)["waysteps"] == 50, name
        stitch = POINT.algo_overrides("pointmaze-large-stitch", name)
        assert (
            stitch["high_p_randomgoal"] == 0.5
            and POINT.algo_overrides("pointmaze-large-navigate", name)["high_p_randomgoal"] == 0.0
        )
        awr = in_family(name, "hierarchical-awr")
        assert (stitch.get("high_alpha") == 3.0) == awr == (name not in ("hgcbc", "rdhgcbc")), name
    assert POINT.algo_overrides("pointmaze-giant-stitch", "rdhrl-cu")["discount"] == 0.995
    assert POINT.algo_overrides("pointmaze-medium-stitch", "gcbc") == {}


def test_every_settings_table_names_declared_families() -> None:
    """Each suite's rows name a family some algorithm declares, or an algorithm: a typo reaches nobody."""
    import importlib

    from harness.registry import suites
    from suites.locomaze import MAZES, PROTOCOL_SETTINGS
    from suites.settings import unknown_families

    modules = {name: importlib.import_module(type(s).__module__) for name, s in suites().items()}
    tables = {name: m.ALGO_SETTINGS for name, m in modules.items() if hasattr(m, "ALGO_SETTINGS")}
    tables["declared mazes"] = [(p, f, v) for maze in MAZES for p, f, v in (*PROTOCOL_SETTINGS, *maze.settings)]
    assert {"pointmaze", "antmaze", "manipspace"} <= set(tables)
    assert {name: unknown_families(t) for name, t in tables.items() if unknown_families(t)} == {}
    assert unknown_families([("*", "hierarchcal", {"waysteps": 1})]) == ["hierarchcal"]


def test_a_plugin_joins_a_family_by_declaring_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """Families are declared, not read off config classes: HIQL's config without the declaration gets no
    family row; with it, it gets them."""
    import dataclasses

    from harness import registry
    from suites import settings
    from suites.pointmaze import SUITE as POINT

    hiql = registry.get_algorithm("hiql")
    plugins = dict(registry.algorithms())
    monkeypatch.setattr(settings, "get_algorithm", lambda name: plugins[name])
    plugins["my-hiql"] = dataclasses.replace(hiql, name="my-hiql", display_name="", families=())
    assert POINT.algo_overrides("pointmaze-large-stitch", "my-hiql") == {}
    plugins["my-hiql"] = dataclasses.replace(hiql, name="my-hiql", display_name="")
    assert POINT.algo_overrides("pointmaze-large-stitch", "my-hiql") == POINT.algo_overrides(
        "pointmaze-large-stitch", "hiql"
    )


@pytest.mark.parametrize("task", ["antmaze-medium-diverse", "antmaze-large-play", "antmaze-ultra-diverse"])
def test_antmaze_maze_meta_matches_the_env_frame(task: str) -> None:
    """`harness data plot` / `rollouts` draw the D4RL tasks' walls where the evaluation env has them."""
    from harness.data.maze import maze_of
    from harness.data.views import in_wall

    maze, _ = A.parse_task(task)
    layout = maze_of(A.env_maze_meta(maze))
    env_map = A.eval_env_map(maze)
    grid = A.SUITE.make_env(task).unwrapped.maze
    for i, row in enumerate(env_map):
        for j, cell in enumerate(row):
            centre = grid.cell_rowcol_to_xy(np.array([i, j]))
            assert bool(in_wall(centre, layout)) == (cell == 1)
