"""reports/claims.py: the committed claims table and its summaries are what the committed rows make, and a
claim's reading says "ahead" or "below" only where the paired test's p < 0.05."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent


def _claims() -> ModuleType:
    spec = importlib.util.spec_from_file_location("claims", ROOT / "reports" / "claims.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["claims"] = module
    spec.loader.exec_module(module)
    return module


claims = _claims()


@pytest.fixture(scope="module")
def expected() -> dict[str, str]:
    return claims.expected()


@pytest.mark.parametrize("name", claims.OUTPUTS)
def test_committed_claims_are_current(name: str, expected: dict[str, str]) -> None:
    """claims.md, and the summary between the markers of reproduction.md and README.md, regenerate byte for byte
    (run reports/make-claims.sh after committing rows)."""
    assert (ROOT / name).read_text() == expected[name], f"{name} is stale: run reports/make-claims.sh"


def _scores(a: list[float], b: list[float]) -> pd.DataFrame:
    """Hand-made finished final scores of columns "x" and "y" on one task, seeds 0..n-1."""
    rows = [
        {"task": "t", "algo": algo, "overrides": "", "seed": seed, "score": score, "step": 1000, "finished": True,
         "suite": "s", "profile": "cpu", "run_dir": "runs/r"}
        for algo, scores in (("x", a), ("y", b))
        for seed, score in enumerate(scores)
    ]  # fmt: skip
    return pd.DataFrame(rows)


CLAIM = claims.Claim("table1", "X > Y", "x", "y", ("t",), ("runs/r",), ("RD-HRL", "HIQL", ()))


@pytest.mark.parametrize(
    ("a", "b", "reading"),
    [
        ([50.0, 60.0, 70.0], [45.0, 54.9, 65.1], "ahead"),  # +5 on every seed, small spread: p < 0.05
        ([45.0, 54.9, 65.1], [50.0, 60.0, 70.0], "below"),
        ([80.0, 20.0, 70.0], [20.0, 40.0, 40.0], "level within noise"),  # +23.3 on average, p = 0.36
        ([30.0, 40.0, 50.0], [20.0, 30.0, 40.0], "level within noise"),  # +10 on every seed: no test (p NaN)
        ([30.0], [20.0], "level within noise"),  # one pair: no test
    ],
)
def test_reading_is_ahead_or_below_only_where_p_is_below_005(a: list[float], b: list[float], reading: str) -> None:
    (line,) = claims.claim_lines(CLAIM, claims.with_keys(_scores(a, b)))
    assert line["word"] == reading, line
    assert line["p"] == "–" or (float(line["p"].replace("−", "-")) < 0.05) == (reading != "level within noise")


def test_summary_between_markers_only() -> None:
    """The block replaces what lies between the markers and nothing else; a text without them is unchanged."""
    text = f"head\n{claims.START}\nold\n{claims.END}\ntail\n"
    assert claims.with_block(text, "new") == f"head\n{claims.START}\nnew\n{claims.END}\ntail\n"
    assert claims.with_block("no markers\n", "new") == "no markers\n"
