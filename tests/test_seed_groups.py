"""Seed groups: K seeds of one (task, algorithm, config) in one vmapped program and one lockstep
evaluator give each seed the rows, checkpoints and markers it would get alone."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import jax
import numpy as np
import pytest

from harness.cell import Budget, common_step, prepare, resolve_config, run_group
from harness.data.samplers import device_tables
from harness.errors import HarnessError
from harness.evaluate import Evaluator
from harness.grid import CPU_SEED_GROUP, seed_group_size, seed_groups
from harness.plugin import Spec
from harness.registry import algorithms, get_algorithm, get_suite
from harness.results import Cell, ResultsStore
from harness.train import Trainer, init_state, load_checkpoint, make_policy

TASK = "pointmaze-medium-navigate"
BUDGET = Budget(train_steps=200, eval_every=100, eval_episodes=1, chunk=100)
# vmap batches each matmul over the seeds, and XLA's CPU kernels for a batched and a plain matmul
# round differently; Adam then moves near-zero-gradient weights by up to ~lr on such rounding. So a
# seed in a group matches the seed alone to float tolerance, not bit for bit: after 200 smoke
# updates the row's floats agree within 1e-4 relative, single weights within ~1e-4 absolute.
RTOL, PARAMS_ATOL = 1e-4, 3e-4


def cell(seed: int, algo: str = "gcbc") -> Cell:
    return Cell("pointmaze", TASK, algo, seed, "smoke")


def run(out: Path, seeds: list[int], dataset) -> ResultsStore:  # noqa: ANN001
    store = ResultsStore(out)
    cells = [cell(s) for s in seeds]
    run_group(cells, store, dataset, prepare(get_algorithm("gcbc"), dataset, resolve_config(cells[0])), BUDGET)
    return store


def rows(store: ResultsStore, seed: int) -> list[dict]:
    paths = sorted((store.root / "rows" / cell(seed).cell_id).glob("*.json"))
    timed = lambda k: k == "wall_time_s" or k.startswith("time/")  # noqa: E731
    return [{k: v for k, v in json.loads(p.read_text()).items() if not timed(k)} for p in paths]


def assert_rows_close(a: list[dict], b: list[dict]) -> None:
    assert [r.keys() for r in a] == [r.keys() for r in b] and len(a) == 2
    for x, y in zip(a, b):
        for k in x:
            if isinstance(x[k], float):
                assert x[k] == pytest.approx(y[k], rel=RTOL, abs=1e-6), k
            else:
                assert x[k] == y[k], k


@pytest.fixture(scope="module")
def alone_and_grouped(tmp_path_factory: pytest.TempPathFactory, medium_navigate) -> tuple[Path, Path]:  # noqa: ANN001
    root = tmp_path_factory.mktemp("groups")
    return run(root / "alone", [1], medium_navigate).root, run(root / "group", [0, 1, 2], medium_navigate).root


def test_a_seeds_rows_do_not_depend_on_its_group(alone_and_grouped: tuple[Path, Path]) -> None:
    alone, group = map(ResultsStore, alone_and_grouped)
    assert_rows_close(rows(alone, 1), rows(group, 1))
    assert [r["seed"] for s in (0, 1, 2) for r in rows(group, s)] == [0, 0, 1, 1, 2, 2]
    assert rows(group, 0) != rows(group, 2)  # seeds stay apart


def test_a_group_writes_what_single_cells_write(alone_and_grouped: tuple[Path, Path]) -> None:
    alone, group = map(ResultsStore, alone_and_grouped)
    for seed in (0, 1, 2):
        assert group.is_done(cell(seed)) and group.checkpoint_steps(cell(seed).cell_id) == [100, 200]
    a = json.loads((alone.root / "done" / f"{cell(1).cell_id}.json").read_text())
    b = json.loads((group.root / "done" / f"{cell(1).cell_id}.json").read_text())
    assert a.keys() == b.keys() and a["step"] == b["step"] == 200
    (saved_alone, key_alone, _), (saved_group, key_group, _) = (
        load_checkpoint(s.checkpoint_path(cell(1))) for s in (alone, group)
    )
    np.testing.assert_array_equal(key_alone, key_group)
    for x, y in zip(jax.tree.leaves(saved_alone), jax.tree.leaves(saved_group)):
        assert np.shape(x) == np.shape(y)  # a group's checkpoint is one seed's, not the stack
        np.testing.assert_allclose(x, y, rtol=RTOL, atol=PARAMS_ATOL)


def test_an_interrupted_group_resumes_and_never_rewrites_rows(
    alone_and_grouped: tuple[Path, Path], tmp_path: Path, medium_navigate
) -> None:  # noqa: ANN001
    out = tmp_path / "resumed"
    shutil.copytree(alone_and_grouped[1], out)
    store = ResultsStore(out)
    first = {s: rows(store, s) for s in (0, 1, 2)}
    # seed 0 stopped before its done marker; seed 2 before its step-200 row and checkpoint
    (out / "done" / f"{cell(0).cell_id}.json").unlink()
    (out / "done" / f"{cell(2).cell_id}.json").unlink()
    store.row_path(cell(2), 200).unlink()
    store.step_checkpoint_path(cell(2).cell_id, 200).unlink()
    at_100 = json.loads(store.row_path(cell(2), 100).read_text())  # as if the first process ran for an hour
    store.row_path(cell(2), 100).write_text(json.dumps({**at_100, "wall_time_s": 3600.0, "time/train_s": 3000.0}))
    kept = {p: p.read_bytes() for p in (out / "rows").glob("*/*.json")}
    run(out, [0, 2], medium_navigate)  # the grid groups the unfinished seeds
    assert all(store.is_done(cell(s)) for s in (0, 1, 2))
    assert all(p.read_bytes() == v for p, v in kept.items())  # rows written before are untouched
    assert_rows_close(rows(store, 2), first[2])  # seed 2 retrained from its step-100 checkpoint
    at_200 = json.loads(store.row_path(cell(2), 200).read_text())
    assert at_200["wall_time_s"] > 3600.0 and at_200["time/train_s"] > 3000.0  # times carry on over the resume


def test_common_step_is_the_latest_every_seed_reached() -> None:
    assert common_step([{100, 200}, {100}, {100, 200, 300}]) == 100
    assert common_step([{100, 200}, set()]) == 0
    assert common_step([{100, 200}]) == 200


class Recording:
    """A policy that keeps what it saw and did: every step's observations, actions and g^TI (rows in order)."""

    def __init__(self, policy) -> None:  # noqa: ANN001
        self.policy, self.seeds = policy, policy.seeds
        self.obs: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.g_ti: list[np.ndarray] = []

    @property
    def targets(self) -> dict[str, np.ndarray]:
        return self.policy.targets

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None:
        self.policy.reset(obs, goals)

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key: jax.Array) -> np.ndarray:
        actions = self.policy(obs, goals, key)
        self.obs.append(np.array(obs))
        self.actions.append(np.array(actions))
        self.g_ti.append(np.array(self.policy.targets["g^TI"]))
        return actions

    def steps(self, rows: slice = slice(None)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(np.stack(x)[:, rows] for x in (self.obs, self.actions, self.g_ti))


class ShortEpisodes:
    """The suite's evaluation tasks and envs, episodes cut to `max_steps` (what is compared is every step)."""

    def __init__(self, suite, max_steps: int) -> None:  # noqa: ANN001
        self.suite, self.max_steps = suite, max_steps

    def eval_tasks(self, task: str) -> tuple:
        return self.suite.eval_tasks(task)

    def make_env(self, task: str):  # noqa: ANN201
        env = self.suite.make_env(task)
        env.max_episode_steps = self.max_steps
        return env

    def score(self, progress: np.ndarray) -> float:
        return self.suite.score(progress)


def test_group_policy_acts_as_each_seed_alone(medium_navigate) -> None:  # noqa: ANN001
    """Seed by seed, a group's policy in the lockstep evaluator sees the observations, chooses the g^TI and
    takes the actions that seed's policy does alone (same episodes, same keys), and the seeds act apart."""
    algo = get_algorithm("rdhrl")  # act_init / act_step: per-episode memory and intermediate targets
    config = algo.config("smoke")
    prep = prepare(algo, medium_navigate, config)
    spec = Spec(medium_navigate.obs_dim, medium_navigate.action_dim, prep.info)
    trainer = Trainer(algo, config, device_tables(medium_navigate, dict(prep.tables)), chunk=20, vmap_seeds=True)
    state, _, _ = trainer.run(*init_state(algo, spec, config, [3, 4]), 0, 20)
    suite = ShortEpisodes(get_suite("pointmaze"), 100)
    group = Recording(make_policy(algo, state, 2))
    both = Evaluator(suite, TASK, 1, [3, 4]).evaluate(group, [3, 4], 0)
    episodes = len(group.obs[0]) // 2  # rows: seed 3's episodes, then seed 4's
    actions = {}
    for i, seed in enumerate((3, 4)):
        one = jax.tree.map(lambda x, i=i: x[i], state)
        alone = Recording(make_policy(algo, one))
        result = Evaluator(suite, TASK, 1, seed)(alone)
        assert result.per_task == both[i].per_task and result.env_steps == both[i].env_steps
        mine = group.steps(slice(i * episodes, (i + 1) * episodes))
        for name, g, a in zip(("observations", "actions", "g^TI"), mine, alone.steps()):
            assert g.shape == a.shape == (100, episodes, *g.shape[2:]), name
            np.testing.assert_allclose(g, a, rtol=1e-4, atol=1e-4, err_msg=f"{name}, seed {seed}")
        actions[seed] = mine[1]
    assert np.abs(actions[3] - actions[4]).max() > 0.1  # the seeds' policies differ, so a swap would show


def test_seed_group_size_per_device() -> None:
    assert seed_group_size(None, gpus=1.0, seeds=50) == (50, "GPU default: every seed of a cell")
    assert seed_group_size(None, gpus=0.0, seeds=50)[0] == CPU_SEED_GROUP
    assert seed_group_size(4, gpus=0.0, seeds=50) == (4, "--seed-group")
    with pytest.raises(HarnessError, match="at least 1"):
        seed_group_size(0, gpus=0.0, seeds=50)


def test_seed_groups_split_by_config_and_fall_back_for_non_jax_plugins() -> None:
    cells = [
        Cell("pointmaze", TASK, a, s, "smoke", o)
        for a in ("gcbc", "hiql")
        for o in ((), (("lr", "1"),))
        for s in range(5)
    ]
    groups = seed_groups(cells, 2)
    assert [len(g) for g in groups] == [2, 2, 1] * 4
    assert all(len({(c.algo, c.overrides) for c in g}) == 1 for g in groups)
    if "torch-gcbc" in algorithms():
        assert [len(g) for g in seed_groups([cell(s, "torch-gcbc") for s in range(3)], 3)] == [1, 1, 1]


def test_gpu_check_prints_one_table_beside_table_9() -> None:
    from benchmarks.gpu_check import GPU, table

    rates = {"hiql": {1: 300.0, 10: 200.0, 50: 100.0}, "rdhrl": {1: 90.0, 10: 60.0, 50: 30.0}}
    lines = table(rates, GPU.groups).splitlines()
    assert lines[0] == (
        "| algorithm | Table 9 (A40, 1 seed) | 1 seed | K=10 per seed | K=10 all seeds | K=50 per seed "
        "| K=50 all seeds |"
    )
    assert lines[2:] == [
        "| HIQL | 257 | 300.0 | 200.0 | 2000 | 100.0 | 5000 |",
        "| RD-HRL | 82 | 90.0 | 60.0 | 600 | 30.0 | 1500 |",
    ]
    script = Path(__file__).resolve().parent.parent / "benchmarks" / "gpu_check.sh"
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0  # the CPU path is run by hand (reports/)
