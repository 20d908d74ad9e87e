"""`harness report`'s columns: every algorithm in the run dirs (a plugin's beside the preset's), `--algos` to
choose and order them, shown names, a sweep's overrides in numeric order; and the `cpu` / `smoke` profiles a
plugin is refused without."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from algorithms.gcbc import GCBC
from harness import report
from harness.errors import HarnessError
from harness.plugin import REQUIRED_PROFILES
from harness.registry import algorithms
from harness.report import ReportOptions
from harness.results import Cell, ResultsStore, Row
from tests.helpers import ROOT, harness
from tests.test_report import MEDIUM, build_store

# The example plugin, unpackaged: its source folder on PYTHONPATH, registered through HARNESS_PLUGINS (it needs
# no `pip install`; where ./setup.sh installed it too, this entry, read after the installed ones, wins).
TORCH_PLUGIN = {
    "HARNESS_PLUGINS": "harness.algorithms:torch-gcbc=torch_gcbc:TORCH_GCBC",
    "PYTHONPATH": f"{ROOT / 'examples' / 'torch_gcbc'}:{ROOT}",
}


def header(text: str) -> str:
    """The results table's header line of a Markdown report."""
    return next(line for line in text.splitlines() if line.startswith("| task |"))


@pytest.fixture
def plugin_run(tmp_path: Path) -> Path:
    """A run dir holding two of the hgcbc preset's algorithms, two of main's and a plugin's (in no preset)."""
    scores = {(MEDIUM, a): [10.0 * i, 10.0 * i + 5] for i, a in enumerate(("torch-gcbc", "rdhgcbc", "hiql", "hgcbc"))}
    return build_store(tmp_path / "run", {**scores, (MEDIUM, "gcbc"): [1.0, 2.0]})


def test_every_algorithm_in_the_run_dirs_gets_a_column(plugin_run: Path) -> None:
    """The preset's columns in its order, then every other algorithm the run dirs hold, by name."""
    text = report.render_report([plugin_run], ReportOptions(preset="hgcbc", stats=False, curves=True))
    assert header(text) == "| task | HGCBC | RD-HGCBC | GCBC | HIQL | torch-gcbc |"
    assert "| pointmaze-medium-navigate | **32.5 ± 3.5** | 12.5 ± 3.5 | 1.5 ± 0.7 | 22.5 ± 3.5 | 2.5 ± 3.5 |" in text
    curves = [line.split(" | ")[0] for line in text.splitlines() if line.startswith("| ") and " | 2 | " in line]
    assert curves == ["| HGCBC", "| RD-HGCBC", "| GCBC", "| HIQL", "| torch-gcbc"]  # the extra tables alike
    main = report.render_report([plugin_run], ReportOptions(stats=False))
    assert header(main) == "| task | GCBC | HGCBC | HIQL | RD-HGCBC | torch-gcbc |"


def test_algos_chooses_and_orders_the_columns(plugin_run: Path) -> None:
    text = report.render_report([plugin_run], ReportOptions(algos=("torch-gcbc", "hiql"), reps=100))
    assert header(text) == "| task | torch-gcbc | HIQL |"
    assert "GCBC" not in text.replace("torch-gcbc", "")  # not in the statistics either
    with pytest.raises(HarnessError) as exc:
        report.render_report([plugin_run], ReportOptions(algos=("hiql", "torch_gcbc", "sac")))
    assert str(exc.value) == (
        "--algos names torch_gcbc, sac, which the run dirs do not hold; they hold gcbc, hgcbc, hiql, rdhgcbc, "
        "torch-gcbc"
    )


def test_columns_and_names_are_configurable(tmp_path: Path) -> None:
    run = build_store(tmp_path / "run")
    names = {**report.DISPLAY_NAMES, "rdhrl": "Ours"}
    text = report.render_report([run], ReportOptions(algos=("rdhrl", "gcbc"), names=names, stats=False))
    assert "| task | Ours | GCBC |" in text and "HIQL" not in text
    assert "| task | gcbc | hiql | rdhrl |" in report.render_report([run], ReportOptions(names={}, stats=False))


def test_sweep_columns_sort_numerically_and_take_table_8(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "run")
    store.write_manifest({})
    for n_clusters, score in ((100, 50.0), (20, 60.0), (60, 70.0)):
        for seed in range(2):
            cell = Cell("antmaze", "antmaze-ultra-play-v0", "rdhrl", seed, "cpu", (("n_clusters", n_clusters),))
            store.write_row(Row(cell, 1000, score + seed, True))
    text = report.render_report([tmp_path / "run"], ReportOptions(preset="sweep", reference="paper", stats=False))
    assert header(text) == (
        "| task | RD-HRL[n_clusters=20] | RD-HRL[n_clusters=60] | RD-HRL[n_clusters=100] | "
        "RD-HRL[n_clusters=20] (published) | RD-HRL[n_clusters=60] (published) | "
        "RD-HRL[n_clusters=100] (published) |"
    )
    assert "| 52.8 ± 2.2 | 72.9 ± 5.1 | 55.7 ± 2.8 |" in text and "(Table 8)" in text
    curves = report.render_report([tmp_path / "run"], ReportOptions(preset="sweep", stats=False, curves=True))
    lines = [line.split(" | ")[0] for line in curves.splitlines() if line.startswith("| RD-HRL[")]
    assert lines[-3:] == ["| RD-HRL[n_clusters=20]", "| RD-HRL[n_clusters=60]", "| RD-HRL[n_clusters=100]"]


def test_a_plugin_without_a_cpu_or_smoke_profile_is_refused_at_registration(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(ROOT / "examples" / "torch_gcbc"))  # installed or not
    from torch_gcbc import TORCH_GCBC

    assert all(set(REQUIRED_PROFILES) <= set(a.configs) for a in [*algorithms().values(), TORCH_GCBC])
    without = {"paper": GCBC.configs["paper"], "smoke": GCBC.configs["smoke"]}
    with pytest.raises(HarnessError) as exc:
        dataclasses.replace(GCBC, name="no-cpu", configs=without)
    assert str(exc.value) == (
        "algorithm 'no-cpu' breaks the plugin contract: configs has no cpu profile (it has paper, smoke; "
        "every plugin needs cpu, smoke)"
    )
    (tmp_path / "no_cpu_plugin.py").write_text(
        "import dataclasses\n\nfrom algorithms.gcbc import GCBC\n\n"
        "NO_CPU = dataclasses.replace(GCBC, name='no-cpu', configs={'paper': GCBC.configs['paper']})\n"
    )
    env = {"HARNESS_PLUGINS": "harness.algorithms:no-cpu=no_cpu_plugin:NO_CPU", "PYTHONPATH": f"{tmp_path}:{ROOT}"}
    listed = harness("list", "algorithms", env=env)
    lines = [line for line in listed.stderr.splitlines() if line.strip()]
    assert listed.returncode == 2 and lines == [
        "harness: error: plugin 'no-cpu' (no_cpu_plugin:NO_CPU) in harness.algorithms failed to load: algorithm "
        "'no-cpu' breaks the plugin contract: configs has no cpu or smoke profile (it has paper; every plugin "
        "needs cpu, smoke)"
    ], listed.stderr


def test_the_example_torch_plugin_trained_beside_hiql_gets_a_column(plugin_beside_hiql_and_rdhrl: Path) -> None:
    """A smoke cell of the example PyTorch plugin (registered through HARNESS_PLUGINS) beside HIQL's and
    RD-HRL's, then `harness report` on it: its column, `--algos` on the command line, an unknown --algos name."""
    out = plugin_beside_hiql_and_rdhrl
    assert len(list((out / "rows" / f"{MEDIUM}__torch-gcbc__seed0").glob("*.json"))) == 2  # it trained and scored
    shown = harness("report", str(out), env=TORCH_PLUGIN)
    assert shown.returncode == 0, shown.stderr[-2000:]
    rdhrl = "RD-HRL[ti_head=categorical,ti_hold_steps=0] | RD-HRL[ti_head=categorical,ti_hold_steps=5]"
    assert header(shown.stdout) == f"| task | HIQL | {rdhrl} | torch-gcbc |"
    assert any(line.startswith(f"| {MEDIUM} | ") for line in shown.stdout.splitlines())
    chosen = harness("report", str(out), "--algos", "torch-gcbc", env=TORCH_PLUGIN)
    assert chosen.returncode == 0 and header(chosen.stdout) == "| task | torch-gcbc |", chosen.stderr[-2000:]
    wrong = harness("report", str(out), "--algos", "hiql,torch-gcbcc", env=TORCH_PLUGIN)
    lines = [line for line in wrong.stderr.splitlines() if line.strip()]
    assert wrong.returncode == 2 and lines == [
        "harness: error: --algos names torch-gcbcc, which the run dirs do not hold; they hold hiql, rdhrl, torch-gcbc"
    ], wrong.stderr
