"""Fit the grid cost model (`harness/cost.py`) to committed run dirs, and check it against them.

  python benchmarks/cost_model.py fit   [--runs reports/runs] [--out harness/cost_rates.json]
  python benchmarks/cost_model.py check [--runs reports/runs] [--cells]

`fit` writes the medians of every committed cell's rates. `check` predicts each committed cell's cost
from the rates of the *other* run dirs (leave one run dir out, so no cell is predicted from itself) and
compares it with the cell's recorded wall time: a Markdown table per run dir and overall, the share of
cells within ±30 %, and with --cells every cell. A cell whose algorithm (or its family) has no rate in any
other run dir is priced at its suite's median, as a new plugin would be; the totals give both counts.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from harness.cost import RATES_PATH, family, fit_rates, run_measurements  # noqa: E402
from harness.grid import git_revision  # noqa: E402


def run_dirs(root: Path) -> list[Path]:
    return sorted(d for d in root.iterdir() if (d / "manifest.json").exists())


def cmd_fit(runs: Path, out: Path) -> None:
    dirs = run_dirs(runs)
    rates = fit_rates((m for d in dirs for m in run_measurements(d)), source=out.name)
    meta = {"fitted_from": [str(d) for d in dirs], "git_revision": git_revision(), "by": "benchmarks/cost_model.py fit"}
    out.write_text(json.dumps({**rates.to_json(), "meta": meta}, indent=1, sort_keys=True) + "\n")
    print(
        f"wrote {out}: {len(rates.update_s)} update rates, {len(rates.round_s)} evaluation rates "
        f"from {len(dirs)} run dirs"
    )


def cmd_check(runs: Path, show_cells: bool) -> None:
    dirs = run_dirs(runs)
    measured = {d: run_measurements(d) for d in dirs}
    print("| run dir | suite | cells | median error | within ±30 % |\n|---|---|---:|---:|---:|")
    errors: list[tuple[float, bool]] = []  # (relative error, algorithm priced from another run dir)
    lines = []
    for d in dirs:
        others = fit_rates(m for o in dirs if o != d for m in measured[o])
        errs = []
        for m in measured[d]:
            cost = others.cell_cost(m.suite, m.task, m.algo, m.size, m.step, m.evals, m.episodes)
            seen = any(f"{m.suite}/{a}" in others.update_s for a in (m.algo, family(m.algo)))
            errs.append((cost.total_s / m.wall_s - 1, seen))
            lines.append(
                f"| {d.name} | {m.cell_id} | {m.wall_s / 60:.1f} | {cost.total_s / 60:.1f} | {errs[-1][0]:+.0%} |"
                + ("" if seen else " no rate elsewhere |")
            )
        if errs:
            suite = ",".join(sorted({m.suite for m in measured[d]}))
            print(f"| {d.name} | {suite} | {len(errs)} | {_median_abs(errs)} | {_within(errs)} |")
            errors += errs
    seen = [e for e in errors if e[1]]
    print(f"| all | | {len(errors)} | {_median_abs(errors)} | {_within(errors)} |")
    print(f"| all whose algorithm has rates elsewhere | | {len(seen)} | {_median_abs(seen)} | {_within(seen)} |")
    if show_cells:
        print("\n| run dir | cell | recorded min | predicted min | error |\n|---|---|---:|---:|---:|")
        print("\n".join(lines))


def _median_abs(errors: list[tuple[float, bool]]) -> str:
    return f"{statistics.median(abs(e) for e, _ in errors):.0%}"


def _within(errors: list[tuple[float, bool]]) -> str:
    n = sum(abs(e) <= 0.3 for e, _ in errors)
    return f"{n} ({n / len(errors):.0%})"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=["fit", "check"])
    p.add_argument("--runs", type=Path, default=Path("reports/runs"))
    p.add_argument("--out", type=Path, default=RATES_PATH)
    p.add_argument("--cells", action="store_true", help="check: list every cell")
    args = p.parse_args()
    cmd_fit(args.runs, args.out) if args.command == "fit" else cmd_check(args.runs, args.cells)


if __name__ == "__main__":
    main()
