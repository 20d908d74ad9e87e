"""`harness reevaluate`: an acting-only field applied to trained checkpoints gives the rows of a cell trained
with that field; a field that training reads, and a missing checkpoint, are refused in one line. The
premise, on one field: a cell trained with it has the same checkpoints and acts as the base's checkpoint
does with the field changed. The field is ti_hold_steps (0: g^TI re-planned every step), which changes
what a smoke-trained agent does; ti_reached_distance does not at smoke scale (no entry is reached)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import jax
import numpy as np
import pytest

from harness.results import ResultsStore
from harness.rollouts import replay
from harness.train import load_checkpoint, make_policy
from tests.helpers import harness

BASE = "pointmaze-medium-navigate__rdhrl__ti_head-categorical,ti_hold_steps-5__seed0"
VARIANT = "pointmaze-medium-navigate__rdhrl__ti_head-categorical,ti_hold_steps-0__seed0"
ACTING = ["--set", "rdhrl.ti_hold_steps=0", "--where", "ti_hold_steps=5"]


def comparable(path: Path) -> dict:
    """A row without what depends on when and where it ran."""
    row = json.loads(path.read_text())
    return {k: v for k, v in row.items() if not k.startswith("time/") and k not in ("wall_time_s", "node")}


@pytest.fixture(scope="module")
def trained(plugin_beside_hiql_and_rdhrl: Path) -> Path:
    """The session's smoke grid: the categorical head holding g^TI for 5 steps (BASE), and re-planning it
    every step (VARIANT)."""
    return plugin_beside_hiql_and_rdhrl


def test_reevaluate_refuses_a_training_field_and_a_missing_checkpoint(trained: Path, tmp_path: Path) -> None:
    proc = harness("reevaluate", str(trained), "--set", "rdhrl.waysteps=10", "--out", str(tmp_path / "a"))
    assert proc.returncode != 0
    assert "'waysteps' is not an acting-only field of rdhrl" in proc.stderr
    assert "Traceback" not in proc.stderr
    copy = tmp_path / "copy"
    shutil.copytree(trained, copy)
    (copy / "checkpoints" / BASE / "step-100.pkl").unlink()
    proc = harness("reevaluate", str(copy), *ACTING, "--out", str(tmp_path / "b"))
    assert proc.returncode != 0
    assert f"{BASE} has no step-100 checkpoint" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_reevaluated_rows_are_the_rows_of_the_trained_variant(
    trained: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import harness.reevaluate as reevaluate

    seen = []

    def recording(algo, state, seeds=None):  # noqa: ANN001, ANN202
        seen.append(state.config.ti_hold_steps)
        return make_policy(algo, state, seeds)

    monkeypatch.setattr(reevaluate, "make_policy", recording)
    out = tmp_path / "variant"
    lines = list(reevaluate.reevaluate(trained, ACTING[1:2], out, ["reevaluate"], where=ACTING[3:]))
    assert lines == [f"{VARIANT}: final score 0.0 (from {BASE})"]
    assert seen == [0, 0]  # each evaluation acts with the variant's config
    again = sorted((out / "rows" / VARIANT).glob("*.json"))
    assert [p.name for p in again] == ["0000000100.json", "0000000200.json"]
    for path in again:
        assert comparable(path) == comparable(trained / "rows" / VARIANT / path.name), path.name
    record = json.loads((out / "manifest.json").read_text())["cells"][VARIANT]
    assert record["reevaluated_from"]["cell"] == BASE
    assert record["data"] == json.loads((trained / "manifest.json").read_text())["cells"][BASE]["data"]
    assert (out / "done" / f"{VARIANT}.json").exists()


def test_an_acting_field_trains_the_same_cell_and_acts_as_its_replay(trained: Path) -> None:
    store = ResultsStore(trained)
    for step in (100, 200):
        base, variant = (load_checkpoint(store.step_checkpoint_path(c, step))[0] for c in (BASE, VARIANT))
        same = jax.tree.map(
            lambda a, b: bool(np.array_equal(a, b)), base.replace(config=None), variant.replace(config=None)
        )
        assert all(jax.tree.leaves(same)), step
    changed, _, _ = replay(trained, BASE, 200, acting={"ti_hold_steps": 0})
    trained_so, _, _ = replay(trained, VARIANT, 200)
    unchanged, _, _ = replay(trained, BASE, 200)
    for a, b in zip(changed, trained_so):
        assert np.array_equal(a.xy, b.xy) and np.array_equal(a.targets["g^TI"], b.targets["g^TI"])
    assert any(not np.array_equal(a.targets["g^TI"], c.targets["g^TI"]) for a, c in zip(changed, unchanged))
