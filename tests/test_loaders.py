"""The loaders read tiny files written in the real published formats and agree with each other."""

from __future__ import annotations

from pathlib import Path

import h5py
import minari
import numpy as np
import pytest
from gymnasium import spaces
from minari.data_collector.episode_buffer import EpisodeBuffer

from harness.data.dataset import GoalDataset
from harness.data.loaders import load_d4rl_hdf5, load_minari, load_ogbench_npz, write_ogbench_npz
from harness.errors import DatasetError

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning:minari.*")

EPISODE_STATES = (4, 3, 5)  # stored states per episode -> 3 + 2 + 4 = 9 transitions


def _episode(e: int, length: int) -> np.ndarray:
    """States of episode e: xy far from every other episode's, so xy jumps mark the boundaries."""
    t = np.arange(length, dtype=np.float32)
    return np.stack([10.0 * e + 0.1 * t, 0.2 * t, 100.0 * e + t], axis=1)


@pytest.fixture
def trajectories() -> dict[str, np.ndarray]:
    """Visited states of three episodes, in OGBench's layout (terminals on each episode's last state)."""
    observations = np.concatenate([_episode(e, n) for e, n in enumerate(EPISODE_STATES)])
    terminals = np.concatenate([np.arange(n) == n - 1 for n in EPISODE_STATES])
    actions = np.stack([observations[:, 2], -observations[:, 2]], axis=1)
    return {
        "observations": observations,
        "actions": actions,
        "terminals": terminals,
        "qpos": 2.0 * observations[:, :2],
        "qvel": 3.0 * observations[:, :2],
    }


def _expected_transitions() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(observations, next_observations, episode_ends) of the fixture's 9 transitions, built by hand."""
    obs, nxt, ends = [], [], []
    for e, n in enumerate(EPISODE_STATES):
        states = _episode(e, n)
        obs.append(states[:-1])
        nxt.append(states[1:])
        ends.append(np.arange(n - 1) == n - 2)
    return np.concatenate(obs), np.concatenate(nxt), np.concatenate(ends)


def _assert_same(a: GoalDataset, b: GoalDataset) -> None:
    for name in ("observations", "actions", "next_observations", "episode_ends"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def _write_d4rl(path: Path, trajectories: dict[str, np.ndarray], timeouts: bool = True, **extra: np.ndarray) -> Path:
    n = len(trajectories["observations"])
    with h5py.File(path, "w") as f:
        f["observations"] = trajectories["observations"]
        f["actions"] = trajectories["actions"]
        f["rewards"] = np.arange(n, dtype=np.float32)
        f["terminals"] = np.zeros(n, dtype=bool)
        f["timeouts"] = trajectories["terminals"] if timeouts else np.zeros(n, dtype=bool)
        f["infos/qpos"] = trajectories["qpos"]
        f["infos/goal"] = np.zeros((n, 2), dtype=np.float32)
        f["metadata/algorithm"] = "test"
        for key, value in extra.items():
            f[key] = value
    return path


# ---------------------------------------------------------------- OGBench npz


def test_ogbench_npz_builds_true_transitions(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    path = tmp_path / "pointmaze-medium-navigate-v0.npz"
    np.savez_compressed(path, **trajectories)

    data = load_ogbench_npz(path, goal_dims=(0, 1))

    obs, nxt, ends = _expected_transitions()
    assert data.size == 9 and data.num_episodes == 3 and data.goal_dims == (0, 1)
    np.testing.assert_array_equal(data.observations, obs)
    np.testing.assert_array_equal(data.next_observations, nxt)
    np.testing.assert_array_equal(data.episode_ends, ends)
    np.testing.assert_array_equal(data.actions[:, 0], obs[:, 2])  # a_t belongs to s_t
    np.testing.assert_array_equal(data.extras["qpos"], 2.0 * obs[:, :2])
    np.testing.assert_array_equal(data.extras["qvel"], 3.0 * obs[:, :2])


def test_ogbench_npz_agrees_with_ogbench_load_dataset(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    from ogbench.utils import load_dataset

    path = tmp_path / "data.npz"
    np.savez_compressed(path, **trajectories)
    theirs = load_dataset(str(path), add_info=True)

    ours = load_ogbench_npz(path)

    np.testing.assert_array_equal(ours.observations, theirs["observations"])
    np.testing.assert_array_equal(ours.next_observations, theirs["next_observations"])
    np.testing.assert_array_equal(ours.actions, theirs["actions"])
    np.testing.assert_array_equal(ours.episode_ends, theirs["terminals"].astype(bool))
    np.testing.assert_array_equal(ours.extras["qpos"], theirs["qpos"])


def test_ogbench_compact_and_processed_files_give_the_same_dataset(
    tmp_path: Path, trajectories: dict[str, np.ndarray]
) -> None:
    from ogbench.utils import load_dataset

    raw = tmp_path / "raw.npz"
    np.savez_compressed(raw, **trajectories)
    compact = tmp_path / "compact.npz"
    np.savez_compressed(compact, **load_dataset(str(raw), compact_dataset=True, add_info=True))
    processed = tmp_path / "processed.npz"
    np.savez_compressed(processed, **load_dataset(str(raw), add_info=True))

    expected = load_ogbench_npz(raw)
    for path in (compact, processed):
        data = load_ogbench_npz(path)
        _assert_same(data, expected)
        np.testing.assert_array_equal(data.extras["qpos"], expected.extras["qpos"])


def test_write_ogbench_npz_round_trips_and_leaves_no_temp_file(
    tmp_path: Path, trajectories: dict[str, np.ndarray]
) -> None:
    from ogbench.utils import load_dataset

    path = write_ogbench_npz(tmp_path / "out" / "gen.npz", **trajectories)

    assert sorted(p.name for p in path.parent.iterdir()) == ["gen.npz"]
    with np.load(path) as z:
        assert sorted(z.files) == sorted(trajectories)
        assert z["terminals"].dtype == bool
    np.testing.assert_array_equal(load_dataset(str(path))["next_observations"], _expected_transitions()[1])
    np.testing.assert_array_equal(load_ogbench_npz(path).observations, _expected_transitions()[0])


def test_write_ogbench_npz_rejects_inconsistent_arrays(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    with pytest.raises(ValueError, match="one row per state"):
        write_ogbench_npz(tmp_path / "x.npz", **{**trajectories, "qpos": trajectories["qpos"][:-1]})
    with pytest.raises(ValueError, match="terminal"):
        write_ogbench_npz(tmp_path / "x.npz", **{**trajectories, "terminals": np.zeros(12, dtype=bool)})
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------- D4RL HDF5


def test_d4rl_hdf5_matches_the_ogbench_npz(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    npz = tmp_path / "data.npz"
    np.savez_compressed(npz, **trajectories)
    hdf5 = _write_d4rl(tmp_path / "data.hdf5", trajectories)

    data = load_d4rl_hdf5(hdf5, goal_dims=[0, 1])

    expected = load_ogbench_npz(npz)
    _assert_same(data, expected)
    assert data.goal_dims == (0, 1)
    np.testing.assert_array_equal(data.extras["infos/qpos"], expected.extras["qpos"])
    assert data.extras["infos/goal"].shape == (9, 2)
    np.testing.assert_array_equal(data.extras["rewards"], [0, 1, 2, 4, 5, 7, 8, 9, 10])  # last rows dropped


def _write_d4rl_antmaze(path: Path, trajectories: dict[str, np.ndarray], terminals: np.ndarray) -> Path:
    """A file in the layout D4RL's antmaze generator writes (scripts/generation/generate_ant_maze_datasets.py):
    `timeouts` on each episode's last row, `terminals` as relabel_antmaze_rewards.py makes them."""
    n = len(trajectories["observations"])
    with h5py.File(path, "w") as f:
        for key in ("observations", "actions"):
            f[key] = trajectories[key]
        f["rewards"] = terminals.astype(np.float32)
        f["terminals"] = terminals
        f["timeouts"] = trajectories["terminals"]
        f["infos/goal"] = np.ones((n, 2), dtype=np.float32)
        f["infos/qpos"] = trajectories["qpos"]
        f["infos/qvel"] = trajectories["qvel"]
    return path


def test_d4rl_antmaze_terminals_do_not_end_episodes(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    """On D4RL's antmaze files `terminals` mark "near the evaluation goal", mid-episode: ends come from `timeouts`."""
    npz = tmp_path / "data.npz"
    np.savez_compressed(npz, **trajectories)
    near_goal = np.zeros(len(trajectories["observations"]), dtype=bool)
    near_goal[[1, 8]] = True  # mid-episode rows of episodes 0 and 2
    hdf5 = _write_d4rl_antmaze(tmp_path / "antmaze.hdf5", trajectories, near_goal)

    data = load_d4rl_hdf5(hdf5)

    _assert_same(data, load_ogbench_npz(npz))
    assert data.num_episodes == 3
    assert load_d4rl_hdf5(hdf5, terminals_end_episodes=True).num_episodes == 5  # the opt-in for true terminals


def test_d4rl_terminals_end_episodes_when_the_file_has_no_timeouts(
    tmp_path: Path, trajectories: dict[str, np.ndarray]
) -> None:
    hdf5 = tmp_path / "data.hdf5"
    with h5py.File(hdf5, "w") as f:
        for key in ("observations", "actions", "terminals"):
            f[key] = trajectories[key]
    npz = tmp_path / "data.npz"
    np.savez_compressed(npz, **trajectories)

    _assert_same(load_d4rl_hdf5(hdf5), load_ogbench_npz(npz))


def test_d4rl_xy_jumps_recover_episode_boundaries(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    npz = tmp_path / "data.npz"
    np.savez_compressed(npz, **trajectories)
    hdf5 = _write_d4rl(tmp_path / "antmaze-ultra.hdf5", trajectories, timeouts=False)

    assert load_d4rl_hdf5(hdf5).num_episodes == 1  # the flags alone see one long episode
    data = load_d4rl_hdf5(hdf5, recompute_ends_from_xy=0.5)

    _assert_same(data, load_ogbench_npz(npz))
    assert data.num_episodes == 3


def test_d4rl_next_observations_keep_every_row(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    obs = trajectories["observations"]
    hdf5 = _write_d4rl(tmp_path / "data.hdf5", trajectories, next_observations=obs + 0.5)

    data = load_d4rl_hdf5(hdf5)

    assert data.size == len(obs) and data.num_episodes == 3
    np.testing.assert_array_equal(data.next_observations, obs + 0.5)
    np.testing.assert_array_equal(data.episode_ends, trajectories["terminals"])


# ---------------------------------------------------------------- Minari


def _create_minari(dataset_id: str) -> None:
    """Two episodes (3 and 5 steps) with nested dict observations, stored the way Minari stores them."""
    box = spaces.Box(-1e3, 1e3, (2,), dtype=np.float32)
    observation_space = spaces.Dict(
        {"observation": box, "achieved_goal": box, "extra": spaces.Dict({"b": spaces.Box(-1e3, 1e3, (1,))})}
    )
    buffers = []
    for e, steps in enumerate((3, 5)):
        t = np.arange(steps + 1, dtype=np.float32)[:, None]
        observations = {
            "observation": np.hstack([t, t + 100 * e]),
            "achieved_goal": np.hstack([-t, -t]),
            "extra": {"b": t * 0 + e},
        }
        buffers.append(
            EpisodeBuffer(
                id=e,
                observations=observations,
                actions=np.full((steps, 2), e, dtype=np.float32),
                rewards=np.arange(steps, dtype=np.float64),
                terminations=np.zeros(steps, dtype=bool),
                truncations=np.arange(steps) == steps - 1,
                infos={},
            )
        )
    minari.create_dataset_from_buffers(
        dataset_id,
        buffers,
        observation_space=observation_space,
        action_space=box,
        author="test",
        author_email="test@example.com",
        code_permalink="none",
        algorithm_name="none",
        description="test",
    )


def test_minari_flattens_dict_observations_in_the_given_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    _create_minari("test/toy/simple-v0")

    data = load_minari("test/toy/simple-v0", observation_keys=["extra/b", "observation", "achieved_goal"])

    assert data.size == 8 and data.num_episodes == 2 and data.obs_dim == 5
    t = np.concatenate([np.arange(3), np.arange(5)]).astype(np.float32)
    e = np.repeat([0.0, 1.0], [3, 5]).astype(np.float32)
    np.testing.assert_array_equal(data.observations, np.stack([e, t, t + 100 * e, -t, -t], axis=1))
    np.testing.assert_array_equal(data.next_observations, np.stack([e, t + 1, t + 1 + 100 * e, -t - 1, -t - 1], 1))
    np.testing.assert_array_equal(np.flatnonzero(data.episode_ends), [2, 7])
    np.testing.assert_array_equal(data.actions[:, 0], e)
    np.testing.assert_array_equal(data.extras["rewards"], [0, 1, 2, 0, 1, 2, 3, 4])
    assert data.extras["truncations"].sum() == 2 and not data.extras["terminations"].any()


def test_minari_dict_observations_need_valid_keys(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    _create_minari("test/toy/simple-v0")

    with pytest.raises(DatasetError, match="pass observation_keys") as err:
        load_minari("test/toy/simple-v0")
    assert "extra/b" in str(err.value)
    with pytest.raises(DatasetError, match="'extra/c'"):
        load_minari("test/toy/simple-v0", observation_keys=["observation", "extra/c"])


def test_minari_data_collector_on_pointmaze(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    gymnasium_robotics = pytest.importorskip("gymnasium_robotics")
    import gymnasium as gym

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    gym.register_envs(gymnasium_robotics)
    env = minari.DataCollector(gym.make("PointMaze_UMaze-v3", max_episode_steps=15))
    for seed in range(2):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            done = terminated or truncated
    env.create_dataset(
        "pointmaze/umaze/random-v0",
        author="test",
        author_email="t@example.com",
        code_permalink="none",
        algorithm_name="random",
        description="test",
    )
    env.close()

    data = load_minari("pointmaze/umaze/random-v0", observation_keys=["observation", "desired_goal"], goal_dims=(0, 1))

    source = minari.load_dataset("pointmaze/umaze/random-v0")
    episodes = list(source.iterate_episodes())
    assert data.size == sum(len(ep) for ep in episodes) and data.num_episodes == 2
    assert data.obs_dim == 6 and data.goal_dims == (0, 1)
    first = episodes[0].observations
    np.testing.assert_allclose(
        data.observations[0], np.concatenate([first["observation"][0], first["desired_goal"][0]])
    )
    np.testing.assert_allclose(data.next_observations[len(episodes[0]) - 1, :4], first["observation"][-1])


# ---------------------------------------------------------------- bad input


def _one_line_error(excinfo: pytest.ExceptionInfo[DatasetError], *needles: str) -> str:
    message = str(excinfo.value)
    assert "\n" not in message
    for needle in needles:
        assert needle in message
    return message


@pytest.mark.parametrize("loader", [load_ogbench_npz, load_d4rl_hdf5])
def test_missing_file_names_the_path_and_the_hint(tmp_path: Path, loader) -> None:
    path = tmp_path / "absent" / "data.file"
    with pytest.raises(DatasetError) as err:
        loader(path, hint="run `harness data fetch antmaze-ultra`")
    _one_line_error(err, str(path), "not found", "harness data fetch antmaze-ultra")


def test_truncated_hdf5(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    path = _write_d4rl(tmp_path / "data.hdf5", trajectories)
    content = path.read_bytes()
    path.write_bytes(content[: len(content) // 2])
    with pytest.raises(DatasetError) as err:
        load_d4rl_hdf5(path)
    _one_line_error(err, str(path), "corrupt")


@pytest.mark.parametrize("content", [b"", b"not an npz at all", b"PK\x03\x04 broken zip", "truncated"])
def test_corrupt_npz(tmp_path: Path, trajectories: dict[str, np.ndarray], content: bytes | str) -> None:
    path = tmp_path / "data.npz"
    np.savez_compressed(path, **trajectories)
    if content == "truncated":
        content = path.read_bytes()[:-200]
    path.write_bytes(content)
    with pytest.raises(DatasetError) as err:
        load_ogbench_npz(path, hint="regenerate it")
    _one_line_error(err, str(path), "regenerate it")


def test_plain_npy_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "data.npz"
    with open(path, "wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(DatasetError) as err:
        load_ogbench_npz(path)
    _one_line_error(err, str(path), "not an npz archive")


def test_missing_keys_are_named(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    npz = tmp_path / "data.npz"
    np.savez_compressed(npz, observations=trajectories["observations"], actions=trajectories["actions"])
    with pytest.raises(DatasetError) as err:
        load_ogbench_npz(npz)
    _one_line_error(err, str(npz), "'terminals'")

    hdf5 = tmp_path / "data.hdf5"
    with h5py.File(hdf5, "w") as f:
        f["observations"] = trajectories["observations"]
        f["timeouts"] = trajectories["terminals"]
    with pytest.raises(DatasetError) as err:
        load_d4rl_hdf5(hdf5)
    _one_line_error(err, str(hdf5), "'actions'")


def test_mismatched_row_counts(tmp_path: Path, trajectories: dict[str, np.ndarray]) -> None:
    path = tmp_path / "data.npz"
    np.savez_compressed(path, **{**trajectories, "actions": trajectories["actions"][:-1]})
    with pytest.raises(DatasetError) as err:
        load_ogbench_npz(path)
    _one_line_error(err, str(path), "actions")


def test_unknown_minari_id_names_the_datasets_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    with pytest.raises(DatasetError) as err:
        load_minari("D4RL/antmaze/large-diverse-v1", hint="run `harness data fetch antmaze`")
    _one_line_error(err, "D4RL/antmaze/large-diverse-v1", f"MINARI_DATASETS_PATH={root}", "harness data fetch")


def test_corrupt_minari_dataset(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    _create_minari("test/toy/simple-v0")
    data_file = tmp_path / "minari" / "test" / "toy" / "simple-v0" / "data" / "main_data.hdf5"
    data_file.write_bytes(data_file.read_bytes()[:100])
    with pytest.raises(DatasetError) as err:
        load_minari("test/toy/simple-v0", observation_keys=["observation"])
    _one_line_error(err, "test/toy/simple-v0", "corrupt")
