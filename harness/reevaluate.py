"""`harness reevaluate`: trained cells evaluated again with acting-only config fields changed.

A field that only acting reads (`Algorithm.acting_reads`) leaves training as it was: a cell trained with
it has the same parameters, checkpoints and training metrics as the cell trained without it. So the rows
of such a variant come from the trained cell's step checkpoints, evaluated at every evaluation step with
the env seeds that step's evaluation uses, at the cost of the evaluations alone. The new cell is the one
`harness run ... --set ALGO.FIELD=V` would make (its overrides, its cell id); its rows go to a run dir of
their own, whose manifest names the source cell of each."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from harness.cell import Budget, node_name, resolve_config
from harness.errors import HarnessError
from harness.evaluate import Evaluator
from harness.grid import manifest, split_set
from harness.registry import get_algorithm, get_suite
from harness.results import Cell, ResultsStore, Row, cell_of, read_row, recorded_cells
from harness.train import load_checkpoint, make_policy


def parse_acting_sets(sets: Sequence[str]) -> dict[str, dict[str, str]]:
    """`ALGO.FIELD=V` items -> {algo: {field: value}}, one value each (`Algorithm.acting_config` checks the
    fields are acting-only)."""
    found: dict[str, dict[str, str]] = {}
    for item in sets:
        expected = "ALGO.FIELD=V (one value), e.g. rdhrl.ti_reached_distance=1.0"
        algo, field, value = split_set(item, expected, one_value=True)
        get_algorithm(algo)  # an unknown algorithm is a one-line error here
        found.setdefault(algo, {})[field] = value
    if not found:
        raise HarnessError("nothing to change: give at least one --set ALGO.FIELD=V")
    return found


def matches(entry: dict[str, Any], where: Sequence[str]) -> bool:
    """Whether a manifest entry's resolved config has every `FIELD=V` of `where` (compared as text)."""
    for item in where:
        field, sep, value = item.partition("=")
        if not sep or field not in entry["config"]:
            raise HarnessError(f"--where {item!r}: expected FIELD=V with FIELD a config field of the cell's algorithm")
        if str(entry["config"][field]) != value:
            return False
    return True


def variant_cell(cell: Cell, fields: dict[str, str]) -> Cell:
    """The cell `harness run` would make with these `--set` fields after the cell's own overrides
    (a field the cell already sets takes the new value in its place)."""
    overrides = dict(cell.overrides)
    overrides.update(fields)
    return dataclasses.replace(cell, overrides=tuple(overrides.items()))


def source_rows(store: ResultsStore, cell: Cell) -> dict[int, dict[str, Any]]:
    """The source cell's rows by step."""
    return {s: read_row(store.row_path(cell, s)) for s in sorted(store.written_steps(cell))}


def checkpoint_of(store: ResultsStore, cell: Cell, step: int) -> Any:
    """The trained state the source cell saved at an evaluation step (one clear error where it is missing)."""
    found = load_checkpoint(store.step_checkpoint_path(cell.cell_id, step))
    if found is None:
        raise HarnessError(
            f"{cell.cell_id} has no step-{step} checkpoint in {store.root}: reevaluate needs the checkpoint of every "
            "evaluation step (checkpoints are not committed; re-run the cell with `harness run` where they are gone)"
        )
    return found[0]


def reevaluated_row(new: Cell, row: dict[str, Any], score: float, per_task: dict[str, float], eval_s: float) -> Row:
    """The new cell's row at a step: the new evaluation's scores, the source row's training metrics and its
    costs with the evaluation's seconds replaced by the reevaluation's."""
    timing = {k.removeprefix("time/").removesuffix("_s"): v for k, v in row.items() if k.startswith("time/")}
    wall = row.get("wall_time_s", 0.0) - timing.get("eval", 0.0) + eval_s
    return Row(
        new,
        row["step"],
        score,
        final=row["final"],
        per_task=per_task,
        metrics={k.removeprefix("metric/"): v for k, v in row.items() if k.startswith("metric/")},
        wall_time_s=wall,
        timing={**timing, "eval": eval_s},
        node=node_name(),
    )


def reevaluate_cell(
    source: ResultsStore, out: ResultsStore, cell: Cell, new: Cell, config: Any, budget: Budget
) -> float:
    """Evaluate `new` (acting with `config`) at each of the source cell's evaluation steps from its
    checkpoints; the final score."""
    algo = get_algorithm(new.algo)
    rows = source_rows(source, cell)
    missing = sorted(set(budget.eval_steps()) - set(rows))
    if missing:
        raise HarnessError(f"{cell.cell_id} in {source.root} has no row at step {missing[0]}; it has not finished")
    evaluator = Evaluator(get_suite(new.suite), new.task, budget.eval_episodes, new.seed)
    eval_s, score = 0.0, 0.0
    for index, step in enumerate(budget.eval_steps()):
        state = checkpoint_of(source, cell, step).replace(config=config)
        clock = time.time()
        result = evaluator(make_policy(algo, state), index)  # the env seeds of that step's evaluation
        eval_s += time.time() - clock
        out.write_row(reevaluated_row(new, rows[step], result.score, result.per_task, eval_s))
        score = result.score
    out.mark_done(new, {"step": budget.train_steps, "score": score, "reevaluated_from": cell.cell_id})
    return score


def reevaluate(
    run_dir: Path,
    sets: Sequence[str],
    out: Path,
    argv: Sequence[str],
    tasks: Sequence[str] = (),
    where: Sequence[str] = (),
) -> Iterator[str]:
    """Every finished cell of `run_dir` whose algorithm a `--set` names (with its task in `tasks` and its
    config matching `where`, where given), evaluated again with those acting-only fields into run dir
    `out`; yields one line per cell."""
    if out.resolve() == run_dir.resolve():
        raise HarnessError(f"--out {out} is the source run dir; give the variant's rows a run dir of their own")
    fields, source, store = parse_acting_sets(sets), ResultsStore(run_dir), ResultsStore(out)
    pairs = []
    for entry in recorded_cells(run_dir).values():
        cell = cell_of(entry)
        chosen = cell.algo in fields and (not tasks or cell.task in tasks) and source.is_done(cell)
        if chosen and matches(entry, where):
            pairs.append((cell, variant_cell(cell, fields[cell.algo]), Budget(**entry["budget"]), entry.get("data")))
    # each variant's config: the source cell's with the acting fields changed (the cell `harness run` would make)
    configs = {
        new.cell_id: get_algorithm(c.algo).acting_config(resolve_config(c), fields[c.algo]) for c, new, _, _ in pairs
    }
    if not pairs:
        scope = "".join([f" on {', '.join(tasks)}" if tasks else "", f" with {', '.join(where)}" if where else ""])
        raise HarnessError(f"no finished {', '.join(fields)} cell in {run_dir}{scope}; nothing to reevaluate")
    record = manifest([new for _, new, _, _ in pairs], configs, {new.cell_id: b for _, new, b, _ in pairs}, argv)
    for cell, new, _, data in pairs:
        origin = {"reevaluated_from": {"run_dir": str(run_dir), "cell": cell.cell_id}}
        record["cells"][new.cell_id].update({**origin, **({"data": data} if data else {})})
    store.write_manifest(record)
    for cell, new, budget, _ in pairs:
        if store.is_done(new):
            yield f"{new.cell_id}: already done"
            continue
        score = reevaluate_cell(source, store, cell, new, configs[new.cell_id], budget)
        yield f"{new.cell_id}: final score {score:.1f} (from {cell.cell_id})"
