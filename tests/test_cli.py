"""The `harness` command line: listing, data commands, the example plugin, one-line errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.helpers import harness


def test_list_shows_every_builtin_with_a_description() -> None:
    out = harness("list", "algorithms").stdout
    for name in ("gcbc", "gciql", "hiql", "hgcbc"):
        line = next(line for line in out.splitlines() if line.split()[0] == name)
        assert len(line.split(maxsplit=1)[1]) > 10
    assert "pointmaze" in harness("list", "suites").stdout
    tasks = harness("list", "tasks", "--suite", "pointmaze").stdout
    assert "pointmaze-ultra-stitch" in tasks and len(tasks.splitlines()) == 8


def test_the_installed_example_plugin_is_listed() -> None:
    """./setup.sh installs examples/torch_gcbc, whose entry point registers it; its smoke cell trains beside
    HIQL's in test_report_columns.py (there registered through HARNESS_PLUGINS, the same Algorithm object)."""
    from harness.registry import algorithms

    if "torch-gcbc" not in algorithms():
        pytest.skip("examples/torch_gcbc is not installed (./setup.sh installs it)")
    assert "torch-gcbc" in harness("list", "algorithms").stdout


def test_data_commands(tmp_path: Path, session_home: Path) -> None:
    gen = harness("data", "generate", "pointmaze-large-stitch", "--profile", "smoke")
    assert gen.returncode == 0 and "transitions" in gen.stdout
    info = harness("data", "info", "pointmaze-large-stitch", "--profile", "smoke").stdout
    assert "episodes      200" in info and "goal dims     [0, 1]" in info
    plot = tmp_path / "plot.png"
    assert harness("data", "plot", "pointmaze-large-stitch", "--profile", "smoke", "--out", str(plot)).returncode == 0
    assert plot.stat().st_size > 10_000
    view = harness(
        "data",
        "view",
        "pointmaze-large-stitch",
        "--profile",
        "smoke",
        "--algo",
        "rdhrl",
        "--set",
        "n_clusters=30",
        "--out",
        str(tmp_path / "regions.png"),
    )
    assert view.returncode == 0 and "N = 30 clusters" in view.stdout and (tmp_path / "regions.png").exists()


def test_data_view_shows_what_training_prepares(tmp_path: Path, session_home: Path) -> None:
    """`data view` runs the algorithm's prepare with the per-task settings `harness run` uses, then `--set`."""
    from harness.cell import prepare, resolve_config
    from harness.registry import get_algorithm, get_suite
    from harness.results import Cell

    task = "pointmaze-medium-stitch"
    out = tmp_path / "r.png"
    proc = harness("data", "view", task, "--profile", "smoke", "--algo", "rdhrl", "--out", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    config = resolve_config(Cell("pointmaze", task, "rdhrl", 0, "smoke"))
    info = prepare(get_algorithm("rdhrl"), get_suite("pointmaze").dataset(task, "smoke"), config).info
    assert config.n_clusters == 20 and config.min_future_clusters == 4  # the suite's, not the paper's 60 / 3
    assert f"N = 20 clusters, |Z| = {info['n_regions']} transition regions (FDI*N+2 >= 4)" in proc.stdout
    assert out.stat().st_size > 10_000
    two = harness(
        "data",
        "view",
        task,
        "--profile",
        "smoke",
        "--algo",
        "rdhrl",
        "--set",
        "n_clusters=12",
        "--set",
        "min_future_clusters=3",
        "--out",
        str(out),
    )
    assert two.returncode == 0 and "N = 12 clusters" in two.stdout and "(FDI*N+2 >= 3)" in two.stdout, two.stderr


TASK = "pointmaze-medium-stitch"


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--algo", "nosuch"], "unknown algorithm 'nosuch'; valid choices: gcbc, gciql"),
        (["--algo", "gcbc"], "algorithm 'gcbc' has no data view (no report_prepared hook); algorithms with one: "),
        (["--algo", "rdhrl", "--set", "n_clusterz=3"], "rdhrl has no config field 'n_clusterz'; valid: "),
        (["--algo", "rdhrl", "--set", "n_clusters=many"], "bad value 'many' for config field 'n_clusters'"),
        (["--algo", "rdhrl", "--set", "n_clusters=10,20"], "draws one config: give each --set FIELD one value"),
        (["--algo", "rdhrl", "--profile", "huge"], "unknown profile 'huge'; valid: paper, cpu, smoke"),
    ],
)
def test_data_view_bad_input_is_one_line_before_any_data(
    args: list[str], expected: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from harness import cli

    monkeypatch.setenv("HARNESS_HOME", str(tmp_path))
    assert cli.main(["data", "view", TASK, "--profile", "smoke", *args, "--out", str(tmp_path / "v.png")]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0], lines
    assert not (tmp_path / "data").exists()  # refused before the dataset was made


def test_rollouts_draws_a_smoke_checkpoint(plugin_beside_hiql_and_rdhrl: Path, tmp_path: Path) -> None:
    """`harness rollouts` replays a saved cell's evaluation episodes with its g^TI drawn over time."""
    out = plugin_beside_hiql_and_rdhrl
    cell = "pointmaze-medium-navigate__rdhrl__ti_head-categorical,ti_hold_steps-5__seed0"
    assert sorted(p.name for p in (out / "checkpoints" / cell).iterdir()) == ["step-100.pkl", "step-200.pkl"]
    fig = tmp_path / "rollouts.png"
    ro = harness("rollouts", str(out), "--cell", cell, "--step", "100", "--episodes", "2", "--out", str(fig))
    assert ro.returncode == 0, ro.stderr[-2000:]
    lines = ro.stdout.splitlines()
    assert (
        lines[0].startswith("episode 0: task1: ") and lines[1].startswith("episode 1: task2: ") and "g^TI:" in lines[0]
    )
    assert lines[-1].endswith(f"succeeded; wrote {fig}") and fig.stat().st_size > 20_000
    missing = harness("rollouts", str(out), "--cell", cell, "--step", "150", "--out", str(fig))
    assert missing.returncode == 2 and "saved steps: 100, 200" in missing.stderr
    unknown = harness("rollouts", str(out), "--cell", "nope", "--out", str(fig))
    assert unknown.returncode == 2 and len(unknown.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "args, expected",
    [
        (["data", "info", "pointmaze-tiny-navigate"], "unknown task 'pointmaze-tiny-navigate'; valid choices:"),
        (["list", "tasks", "--suite", "nosuch"], "unknown suite 'nosuch'; valid choices:"),
        (["report", "/nonexistent/run"], "is not a run directory"),
        (["run", "--suite", "pointmaze", "--algos", "hiql", "--seeds", "0"], "--seeds must be at least 1"),
        (
            ["run", "--suite", "pointmaze", "--algos", "hiql", "--seed-list", "0,2,0", "--dry-run"],
            "names seed 0 more than once",
        ),
        (
            ["run", "--suite", "pointmaze", "--algos", "hiql", "--seed-list", "0,-1", "--dry-run"],
            "seeds are non-negative integers",
        ),
        (
            [
                "run",
                "--suite",
                "pointmaze",
                "--tasks",
                "pointmaze-medium-navigate",
                "--algos",
                "rdhrl",
                "--profile",
                "smoke",
                "--set",
                "rdhrl.te_reward=papr",
                "--out",
                "/tmp/harness-never-made",
            ],
            "te_reward must be 'negative' or 'paper'",
        ),
        (
            ["reevaluate", "/nonexistent/run", "--set", "rdhrl.ti_hold_steps=1,2", "--out", "/tmp/harness-never-made"],
            "malformed --set 'rdhrl.ti_hold_steps=1,2'; expected ALGO.FIELD=V (one value)",
        ),
    ],
)
def test_bad_input_is_one_line(args: list[str], expected: str) -> None:
    proc = harness(*args)
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0], proc.stderr


def test_truncated_hdf5_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A corrupt antmaze-ultra file placed by the user: exit != 0, one line naming the file."""
    import h5py
    import numpy as np

    from suites.antmaze import ultra_path

    monkeypatch.setenv("HARNESS_HOME", str(tmp_path / "home"))
    path = ultra_path("diverse")
    path.parent.mkdir(parents=True)
    with h5py.File(path, "w") as f:
        for key, shape in [
            ("observations", (5000, 29)),
            ("actions", (5000, 8)),
            ("rewards", (5000,)),
            ("terminals", (5000,)),
            ("timeouts", (5000,)),
        ]:
            f[key] = np.zeros(shape, np.float32)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    proc = harness("data", "info", "antmaze-ultra-diverse")
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode != 0 and len(lines) == 1 and str(path) in lines[0], proc.stderr


def test_dry_run_prints_each_cells_resolved_config_and_runs_nothing(tmp_path: Path) -> None:
    proc = harness(
        "run",
        "--suite",
        "pointmaze",
        "--tasks",
        "pointmaze-giant-stitch",
        "--algos",
        "hiql,rdhrl",
        "--seeds",
        "2",
        "--set",
        "rdhrl.lr=1e-4",
        "--profile",
        "cpu",
        "--out",
        str(tmp_path / "run"),
        "--dry-run",
    )
    assert proc.returncode == 0, proc.stderr
    price, *lines = proc.stdout.strip().splitlines()
    assert price.startswith("estimate: 4 cells to run") and len(lines) == 4 and not (tmp_path / "run").exists()
    rdhrl = next(line for line in lines if line.startswith("pointmaze-giant-stitch__rdhrl__lr-1e-4__seed1"))
    for field in ('"lr": 0.0001', '"discount": 0.995', '"n_clusters": 66', '"high_p_randomgoal": 0.5'):
        assert field in rdhrl, field


class _Fetcher:
    """A duck-typed suite that fetches (it subclasses nothing)."""

    name = "fetcher"

    def fetch(self, task: str) -> Path:
        return Path("/data") / task


class _Trainer:
    name, experts = "trainer", ("horse",)

    def train_expert(self, name: str, out: Path | None, seed: int, train_steps: int | None) -> str:
        return f"trained {name} with seed {seed}"


def test_the_cli_asks_the_suite_protocol_for_optional_capabilities(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from harness import cli, registry
    from harness.suite import ChoosesDefaultTasks, FetchesData, TrainsExperts, default_tasks

    point, ant = registry.get_suite("pointmaze"), registry.get_suite("antmaze")
    assert all(isinstance(ant, p) for p in (ChoosesDefaultTasks, FetchesData, TrainsExperts))
    assert not any(isinstance(point, p) for p in (ChoosesDefaultTasks, FetchesData, TrainsExperts))
    assert default_tasks(point) == (point.tasks, None) and default_tasks(ant) == ant.default_tasks()
    assert cli.main(["data", "fetch", TASK]) == 2
    assert cli.main(["data", "expert", "horse"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"harness: error: suite pointmaze makes its data itself; run `harness data generate {TASK}`",
        "harness: error: no suite trains an expert called 'horse'; known: ant",
    ]
    monkeypatch.setattr(registry, "suite_of_task", lambda task: _Fetcher())
    monkeypatch.setattr(registry, "suites", lambda: {"pointmaze": point, "trainer": _Trainer()})
    assert cli.main(["data", "fetch", "t"]) == 0 and cli.main(["data", "expert", "horse", "--seed", "3"]) == 0
    assert capsys.readouterr().out.splitlines() == ["fetched t to /data/t", "trained horse with seed 3"]


class _ScriptedEnv:
    """An EvalEnv whose episode ends after `ends_at` steps, with the success signal (progress 1.0) or without."""

    max_episode_steps = 10

    def __init__(self) -> None:
        self.ends_at, self.succeeds, self.t = 0, False, 0

    def reset(self, task, seed: int):  # noqa: ANN001, ANN201
        self.ends_at, self.succeeds = task.options["ends_at"], task.options["succeeds"]
        self.t = 0
        return np.zeros(2, np.float32), np.ones(2, np.float32)

    def step(self, action: np.ndarray):  # noqa: ANN201
        self.t += 1
        over = self.t >= min(self.ends_at, self.max_episode_steps)
        return np.full(2, self.t, np.float32), float(over and self.succeeds), over


class _ScriptedSuite:
    def __init__(self, tasks: list[tuple[int, bool]]) -> None:
        self.tasks = tasks

    def eval_tasks(self, task: str):  # noqa: ANN201
        from harness.suite import EvalTask

        return tuple(EvalTask(f"task{i + 1}", {"ends_at": n, "succeeds": s}) for i, (n, s) in enumerate(self.tasks))

    def make_env(self, task: str) -> _ScriptedEnv:
        return _ScriptedEnv()


class _StillPolicy:
    targets: dict[str, np.ndarray] = {}
    seeds = None

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None:
        pass

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key) -> np.ndarray:  # noqa: ANN001
        return np.zeros_like(obs)


@pytest.mark.parametrize(
    "tasks, expected",
    [
        ([(3, True), (5, True)], [3, 5]),  # all succeed: the last to finish succeeded too
        ([(4, False), (5, True)], [None, 5]),  # an episode that ends early without the success signal failed
        ([(3, True), (99, False)], [3, None]),  # one that runs out of steps failed
    ],
)
def test_rollouts_verdict_is_the_envs_success_signal(
    tasks: list[tuple[int, bool]], expected: list[int | None], monkeypatch: pytest.MonkeyPatch
) -> None:
    """An episode succeeded where the env said so (final progress 1.0, what the evaluator scores), at
    the step it did; never inferred from which episode ended last."""
    from types import SimpleNamespace

    from harness import rollouts
    from harness.cell import Budget
    from harness.results import Cell

    monkeypatch.setattr(rollouts, "get_suite", lambda name: _ScriptedSuite(tasks))
    monkeypatch.setattr(rollouts, "get_algorithm", lambda name: None)
    monkeypatch.setattr(rollouts, "make_policy", lambda algo, state: _StillPolicy())
    dataset = SimpleNamespace(meta={}, goal_index=np.array([0, 1]))
    cell = Cell("scripted", "scripted-task", "still", 0, "smoke")
    episodes = rollouts.record_episodes(cell, Budget(200, 100, 1), None, 100, len(tasks), dataset)
    assert [ep.success_step for ep in episodes] == expected
    assert [len(ep.xy) for ep in episodes] == [min(n, _ScriptedEnv.max_episode_steps) for n, _ in tasks]


class _SubTaskSuite(_ScriptedSuite):
    """A scripted suite whose goal has three conditions: `kept` holds throughout, `made` only once the episode
    has stepped, `undone` only before it has (what `harness rollouts` should credit to the agent)."""

    def sub_tasks(self, env: _ScriptedEnv) -> dict[str, bool]:
        return {"kept": True, "made": env.t > 0, "undone": env.t == 0}


def test_rollouts_say_which_sub_tasks_the_agent_made_and_undid(monkeypatch: pytest.MonkeyPatch) -> None:
    """A replayed episode's goal conditions at its start (after the evaluation's reset) and at its end: one
    the task starts with met is not counted as the agent's."""
    from types import SimpleNamespace

    from harness import rollouts
    from harness.cell import Budget
    from harness.results import Cell

    monkeypatch.setattr(rollouts, "get_suite", lambda name: _SubTaskSuite([(3, False)]))
    monkeypatch.setattr(rollouts, "get_algorithm", lambda name: None)
    monkeypatch.setattr(rollouts, "make_policy", lambda algo, state: _StillPolicy())
    dataset = SimpleNamespace(meta={}, goal_index=np.array([0, 1]))
    cell = Cell("scripted", "scripted-task", "still", 0, "smoke")
    (episode,) = rollouts.record_episodes(cell, Budget(200, 100, 1), None, 100, 1, dataset)
    assert episode.sub_tasks_start == {"kept": True, "made": False, "undone": True}
    assert episode.sub_tasks == {"kept": True, "made": True, "undone": False}
    assert episode.summary(None).endswith(
        "sub-tasks met at the start 2/3 (kept, undone), at the end 2/3 (kept, made); "
        "made by the agent: made; undone: undone"
    )
    (kept,) = rollouts.record_episodes(cell, Budget(200, 100, 1), None, 100, 1, dataset, dims=[1])
    assert kept.xy.shape == (3, 1) and kept.goal_xy.shape == (1,)  # the dims asked for, not the plane's two
