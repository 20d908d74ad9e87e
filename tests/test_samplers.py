"""HIQL goal relabelling: goals lie where they should, with the right frequencies and offsets."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from harness.data.dataset import from_trajectory_arrays
from harness.data.samplers import GoalSampling, device_tables, hierarchical_batch, mixed_goals, value_batch


def _dataset(num_episodes: int, length: int):  # noqa: ANN202
    """Observations encode (episode, time) so a goal's origin can be read off its value."""
    ep = np.repeat(np.arange(num_episodes), length)
    t = np.tile(np.arange(length), num_episodes)
    obs = np.stack([ep, t], -1).astype(np.float32)
    ends = t == length - 1
    return from_trajectory_arrays(obs, np.zeros((len(obs), 2)), ends)


@pytest.fixture(scope="module")
def tables():  # noqa: ANN201
    return device_tables(_dataset(200, 400))


def _origin(batch_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return batch_obs[:, 0], batch_obs[:, 1]


def test_value_goal_mixture_fractions_and_rewards(tables) -> None:  # noqa: ANN001
    cfg = GoalSampling()
    batch = jax.jit(lambda k: hierarchical_batch(k, tables, 20000, cfg))(jax.random.PRNGKey(0))
    s_ep, s_t = _origin(np.asarray(batch["observations"]))
    g_ep, g_t = _origin(np.asarray(batch["value_goals"]))
    same = g_ep == s_ep
    cur = same & (g_t == s_t)
    assert abs(cur.mean() - 0.2) < 0.02  # p_curgoal (+ rare coincidences)
    assert abs((~same).mean() - 0.3 * (1 - 1 / 200)) < 0.02  # p_randomgoal, minus same-episode hits
    assert (g_t[same & ~cur] > s_t[same & ~cur]).mean() > 0.99  # trajectory goals are in the future
    np.testing.assert_array_equal(np.asarray(batch["rewards"]), np.where(cur, 0.0, -1.0))
    np.testing.assert_array_equal(np.asarray(batch["masks"]), np.where(cur, 0.0, 1.0))


def test_geometric_offsets_have_mean_one_over_one_minus_gamma(tables) -> None:  # noqa: ANN001
    gamma = 0.95
    idx = jax.numpy.zeros(50000, jax.numpy.int32)  # episode 0, t = 0: 399 steps of room, clipping is rare
    goals = np.asarray(mixed_goals(jax.random.PRNGKey(1), idx, tables, 0.0, 1.0, 0.0, True, gamma))
    assert goals.min() >= 1 and goals.max() <= 399
    assert abs(goals.mean() - 1 / (1 - gamma)) < 0.5


def test_uniform_actor_goals_and_hiql_targets(tables) -> None:  # noqa: ANN001
    cfg = GoalSampling(waysteps=25)
    batch = jax.jit(lambda k: hierarchical_batch(k, tables, 20000, cfg))(jax.random.PRNGKey(2))
    s_ep, s_t = _origin(np.asarray(batch["observations"]))
    a_ep, a_t = _origin(np.asarray(batch["actor_goals"]))
    assert (a_ep == s_ep).all() and (a_t >= np.minimum(s_t + 1, 398)).all()  # same trajectory, future
    low_ep, low_t = _origin(np.asarray(batch["low_actor_goals"]))
    assert (low_ep == s_ep).all()
    np.testing.assert_array_equal(low_t, np.minimum(s_t + 25, 398))  # s_{min(t+H, end)}
    h_ep, h_t = _origin(np.asarray(batch["high_actor_goals"]))
    tgt_ep, tgt_t = _origin(np.asarray(batch["high_actor_targets"]))
    traj = h_ep == s_ep
    assert abs((~traj).mean() - 0.3) < 0.02  # high-level random-goal probability
    # (a random goal lands in the state's own episode w.p. 1/200: those rows follow the other rule)
    assert (tgt_t[traj] == np.minimum(s_t[traj] + 25, h_t[traj])).mean() > 0.995
    np.testing.assert_array_equal(tgt_t[~traj], np.minimum(s_t[~traj] + 25, 398))
    assert (tgt_ep == s_ep).all()


def test_trajectory_goals_never_cross_episodes() -> None:
    tables = device_tables(_dataset(50, 7))  # short episodes: clipping at the end is frequent
    cfg = GoalSampling(value_p_curgoal=0.0, value_p_trajgoal=1.0, value_p_randomgoal=0.0)
    idx = jax.random.randint(jax.random.PRNGKey(3), (5000,), 0, 300)
    batch = value_batch(jax.random.PRNGKey(4), idx, tables, cfg)
    s_ep, s_t = _origin(np.asarray(batch["observations"]))
    g_ep, g_t = _origin(np.asarray(batch["value_goals"]))
    assert (g_ep == s_ep).all() and (g_t <= 5).all()
    assert ((g_t > s_t) | (s_t == 5)).all()  # strictly future, except at the end (clipped to it)
