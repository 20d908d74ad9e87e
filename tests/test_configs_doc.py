"""`harness list configs` and its committed output, reports/configs.md: current, and what a cell resolves to."""

from __future__ import annotations

import inspect

import pytest

from harness.cli import main
from harness.config_listing import changed_fields, changes_table
from tests.test_grid import ROOT


def listing(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert main(["list", "configs", *args]) == 0
    return capsys.readouterr().out


def test_the_committed_listing_is_current(capsys: pytest.CaptureFixture[str]) -> None:
    """reports/configs.md is what `harness list configs` prints now (make-configs.sh writes it): a change to a
    plugin's defaults, a profile or a suite's settings rows without regenerating it fails here."""
    committed = (ROOT / "reports" / "configs.md").read_text()
    assert listing(capsys) == committed, "reports/configs.md is out of date: run reports/make-configs.sh"


def cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def table(listing_text: str, title: str) -> dict[tuple[str, str], dict[str, str]]:
    """(task, profile) -> field -> shown value, from the listing's table under `### title`."""
    header, _, *lines = listing_text.split(f"### {title}\n\n")[1].split("\n\n")[0].splitlines()
    fields = cells(header)[2:]
    rows = [cells(line) for line in lines]
    return {(task, row[1]): dict(zip(fields, row[2:])) for row in rows for task in row[0].split(", ")}


def test_a_row_shows_what_the_cell_resolves_to(capsys: pytest.CaptureFixture[str]) -> None:
    """The antmaze rows the suite sets (HIQL's waysteps 50 and discount 0.995 on ultra-stitch, RD-HRL's x-y
    clusters) and the cpu profile's smaller batch appear in the task's rows; --suite keeps only that suite."""
    out = listing(capsys, "--suite", "antmaze")
    assert "## pointmaze" not in out and "## antmaze" in out
    hiql = table(out, "antmaze: hiql")
    cpu, paper = hiql[("antmaze-ultra-stitch", "cpu")], hiql[("antmaze-ultra-stitch", "paper")]
    assert (cpu["batch_size"], cpu["waysteps"], cpu["discount"]) == ("128", "50", "0.995")
    assert (paper["batch_size"], paper["waysteps"], paper["discount"]) == ("·", "50", "0.995")
    assert table(out, "antmaze: rdhrl")[("antmaze-large-navigate", "paper")]["cluster_features"] == "xy"


def test_tasks_with_one_config_share_a_row_in_field_order() -> None:
    changes = {("a", "cpu"): {"lr": 1.0}, ("b", "cpu"): {"lr": 1.0}, ("c", "cpu"): {"tau": 0.5, "lr": 2.0}}
    lines = changes_table(changes, ["a", "b", "c"], ["lr", "tau"])
    assert lines[0] == "| tasks | profile | lr | tau |"
    assert lines[2:] == ["| a, b | cpu | 1.0 | · |", "| c | cpu | 2.0 | 0.5 |"]
    assert changes_table({("a", "cpu"): {}}, ["a"], ["lr"])[2] == "| every task | cpu |"


def test_changed_fields_are_those_off_the_defaults() -> None:
    from algorithms.hiql import HGCBC, HIQL

    assert changed_fields(HGCBC.config("paper"), HIQL.config("paper")) == {
        "low_alpha": 0.0,
        "high_alpha": 0.0,
        "rep_dim": None,
        "train_value": False,
        "high_p_randomgoal": 0.0,
    }


def uncommented_fields(cls: type) -> list[str]:
    """The fields `cls` itself declares without a comment on their line or on a comment line right above it."""
    lines = inspect.getsource(cls).splitlines()
    missing = []
    for name in cls.__dict__.get("__annotations__", {}):
        at = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{name}:"))
        if "#" not in lines[at] and not lines[at - 1].strip().startswith("#"):
            missing.append(name)
    return missing


def test_every_config_field_of_the_built_in_algorithms_has_its_comment() -> None:
    """Each field of algorithms/'s config classes says what it is (OGBench's get_config style), so a new field
    without its comment fails here."""
    from harness.registry import algorithms

    classes = {type(algo.config("paper")) for algo in algorithms().values()}
    built_in = [cls for cls in classes if cls.__module__.startswith("algorithms.")]
    assert len(built_in) == 4  # GCBC's, GC-IQL's, the hierarchical family's, RD-HRL's
    for cls in built_in:
        assert uncommented_fields(cls) == [], f"{cls.__name__}: fields without a comment"


def test_a_tuple_field_takes_its_elements_joined_by_x() -> None:
    """`--set` and settings rows spell a tuple as harness.plugin._coerce documents it (benchmarks/gpu_check.py's
    paper-size nets: actor_hidden_dims=512x512x512), as "," separates a sweep's values."""
    from algorithms.hiql import HIQL
    from harness.plugin import apply_overrides

    for text in ("512x512x512", "512:512:512", "512 512 512"):
        config = apply_overrides(HIQL.config("smoke"), {"value_hidden_dims": text}, "hiql")
        assert config.value_hidden_dims == (512, 512, 512), text
