"""RD-HRL's config (algorithms/rdhrl/config.py, variants.py): one-line errors for bad values and combinations,
each variant one field away from RD-HRL, the literal variant's suite rows, and one TI head object per ti_head."""

from __future__ import annotations

import dataclasses
import typing

import jax
import pytest

from algorithms import rdhrl
from harness.errors import HarnessError
from tests.rdhrl_toys import SPEC, config


@pytest.mark.parametrize(
    "overrides, expected",
    [
        ({"cluster_features": "suite:"}, "cluster_features must be 'goal', 'full', 'xy' or 'suite:NAME' "),
        ({"ti_head": "categorical", "ti_target": "2H"}, "ti_head='categorical' chooses among regions"),
        ({"ti_advantage": "value", "train_value": False}, "ti_advantage='value' needs train_value=True"),
        ({"ti_head": "categorical", "ti_project": "nearest-entry"}, "ti_project moves a Gaussian head's g^TI"),
        ({"ti_goal_class_weight": "eq10"}, "ti_goal_class_weight weighs the categorical head's class g"),
        ({"ti_baseline": "value", "te_reward": "paper"}, "ti_baseline='value' needs train_value=True and te_reward"),
        ({"te_starts": "all"}, "rdhrl: te_starts must be 'entries' or 'every-state'; got 'all'"),
        ({"te_reward": "papr"}, "rdhrl: te_reward must be 'negative' or 'paper'; got 'papr'"),  # the engine's
    ],
)
def test_bad_configs_are_one_line(overrides: dict, expected: str) -> None:
    """RD-HRL's own checks (config.validate: the "suite:NAME" form, combinations that cannot work) and the
    engine's check of its Literal switches, each one line where the config is made."""
    assert config("rdhrl", cluster_features="suite:task").cluster_features == "suite:task"
    with pytest.raises(HarnessError) as exc:
        config("rdhrl", **overrides)
    assert expected in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("suite", "task"), [("antmaze", "antmaze-large-navigate"), ("pointmaze", "pointmaze-large-stitch")]
)
def test_literal_rdhrl_ignores_the_familys_suite_rows(suite: str, task: str) -> None:
    """rdhrl-paper resolves to the paper's TRE on every task (goal dims, N by App. C, Z = {FDI > 0}) while
    rdhrl takes the suite's TRE rows; both take HIQL's rows (the hierarchical families)."""
    from harness.cell import Cell, resolve_config

    literal = resolve_config(Cell(suite, task, "rdhrl-paper", 0, "cpu", ()))
    default = resolve_config(Cell(suite, task, "rdhrl", 0, "cpu", ()))
    hiql_cfg = resolve_config(Cell(suite, task, "hiql", 0, "cpu", ()))
    assert (literal.cluster_features, literal.n_clusters, literal.min_future_clusters) == ("goal", None, 3)
    assert (default.n_clusters, default.min_future_clusters) != (None, 3)
    assert (literal.high_alpha, literal.waysteps, literal.high_p_randomgoal) == (
        hiql_cfg.high_alpha,
        hiql_cfg.waysteps,
        hiql_cfg.high_p_randomgoal,
    )


def test_each_ti_head_value_is_one_head_object() -> None:
    """The ti_head switch's Literal values and the head objects it selects are the same set of names."""
    from algorithms.rdhrl.ti import TI_HEADS

    assert set(TI_HEADS) == set(typing.get_args(typing.get_type_hints(rdhrl.RDHRLConfig)["ti_head"]))


def test_variant_configs() -> None:
    base = config("rdhrl")
    expected = {
        "rdhrl-tre": {"ti_target": "2H"},
        "rdhrl-hp": {"use_high_policy": False},
        "rdhrl-te": {"ti_advantage": "value"},
        "rdhrl-cu": {"cross_trajectory": False},
        "rdhrl-ti": {"use_ti": False},
        "rdhgcbc": {
            "low_alpha": 0.0,
            "high_alpha": 0.0,
            "rep_dim": None,
            "train_value": False,
            "high_p_randomgoal": 0.0,
        },
    }
    for name, diff in expected.items():
        assert config(name) == dataclasses.replace(base, **diff), name
    for name in ("rdhrl-tre", "rdhrl-hp", "rdhrl-te", "rdhrl-cu", "rdhrl-ti"):  # each ablation: one field away
        cfg = config(name)
        assert sum(getattr(cfg, f.name) != getattr(base, f.name) for f in dataclasses.fields(base)) == 1, name
    cpu = config("rdhrl", "cpu")
    assert cpu.batch_size == 128 and cpu.value_hidden_dims == (256, 256) and cpu.te_hidden_dims == (256, 256)
    with pytest.raises(HarnessError):
        rdhrl.init(jax.random.PRNGKey(0), SPEC, config("rdhgcbc", ti_advantage="value"))
