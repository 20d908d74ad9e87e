"""`harness`: list / data / run / report. User errors end in one line and a non-zero exit code."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.errors import HarnessError
from harness.paths import check_dir, check_home

if TYPE_CHECKING:
    from harness.report import ReportOptions
    from harness.report.pair import PairOptions
    from harness.results import Cell
    from harness.suite import Suite


# The commands that never read or write $HARNESS_HOME (the others check it can be written before any work).
HOMELESS = ("list", "report")


def _csv(text: str) -> list[str]:
    return [t for t in text.split(",") if t]


def cmd_list(args: argparse.Namespace) -> int:
    from harness import registry
    from harness.suite import NamesDataSources

    if args.what == "algorithms":
        for name, algo in registry.algorithms().items():
            print(f"{name:14s} {algo.description}")
        return 0
    if args.what == "suites":
        for name, suite in registry.suites().items():
            print(f"{name:14s} {suite.description} ({len(suite.tasks)} tasks)")
        return 0
    suites = [registry.get_suite(args.suite)] if args.suite else list(registry.suites().values())
    if args.what == "configs":
        from harness.config_listing import configs_markdown

        print(configs_markdown(suites, registry.algorithms()), end="")
        return 0
    for suite in suites:
        for task in suite.tasks:
            source = suite.data_source(task) if isinstance(suite, NamesDataSources) else ""
            print(f"{suite.name:12s} {task:32s} {source}".rstrip())
    return 0


def _suite_of(task: str, profile: str) -> Suite:
    """The suite of `task`, once `profile` is known to be one of its profiles."""
    from harness.registry import suite_of_task

    suite = suite_of_task(task)
    if profile not in suite.profiles:
        raise HarnessError(f"unknown profile {profile!r}; valid: {', '.join(suite.profiles)}")
    return suite


def cmd_fetch(args: argparse.Namespace) -> int:
    from harness.registry import suite_of_task
    from harness.suite import FetchesData

    suite = suite_of_task(args.task)
    if not isinstance(suite, FetchesData):
        raise HarnessError(f"suite {suite.name} makes its data itself; run `harness data generate {args.task}`")
    print(f"fetched {args.task} to {suite.fetch(args.task)}")
    return 0


def cmd_expert(args: argparse.Namespace) -> int:
    """Retrain a suite's data-collection controller (e.g. the ant that walks generated antmaze data)."""
    from harness.registry import suites
    from harness.suite import TrainsExperts

    trainers = [s for s in suites().values() if isinstance(s, TrainsExperts)]
    owners = [s for s in trainers if args.name in s.experts]
    if not owners:
        known = sorted(n for s in trainers for n in s.experts)
        raise HarnessError(f"no suite trains an expert called {args.name!r}; known: {', '.join(known) or 'none'}")
    print(owners[0].train_expert(args.name, Path(args.out) if args.out else None, args.seed, args.steps))
    return 0


def cmd_data(args: argparse.Namespace) -> int:
    from harness.data import views

    started = time.time()
    suite = _suite_of(args.task, args.profile)
    if args.action == "view":
        print(data_view(args, suite))
        return 0
    dataset = suite.dataset(args.task, args.profile)
    if args.action == "generate":
        elapsed = time.time() - started
        print(
            f"{args.task} [{args.profile}]: {dataset.size} transitions, {dataset.num_episodes} episodes "
            f"ready in {elapsed:.1f}s"
        )
    elif args.action == "info":
        print(views.describe(dataset))
    elif args.action == "plot":
        out = views.plot_dataset(dataset, Path(args.out))
        print(f"wrote {out}")
    return 0


def data_view(args: argparse.Namespace, suite: Suite) -> str:
    """`harness data view`: the algorithm's `report_prepared` (its figure, then its summary) of what its `prepare`
    makes of the task's data, with the config training would use: the suite's per-task settings, then the
    `--set FIELD=VALUE` overrides, read as `harness run --set ALGO.FIELD=VALUE` reads them. The algorithm and its
    config are checked before the dataset is made."""
    from harness.cell import prepare
    from harness.grid import expand_cells, resolve_configs
    from harness.registry import algorithms, get_algorithm

    algo = get_algorithm(args.algo)
    if algo.report_prepared is None:
        having = [name for name, a in algorithms().items() if a.report_prepared is not None]
        raise HarnessError(
            f"algorithm {args.algo!r} has no data view (no report_prepared hook); "
            f"algorithms with one: {', '.join(having) or 'none'}"
        )
    sets = [f"{args.algo}.{item}" for item in args.set or []]
    cells = expand_cells(suite.name, [args.task], [args.algo], [0], args.profile, sets)
    configs = resolve_configs(cells)
    if len(cells) > 1:
        raise HarnessError("`harness data view` draws one config: give each --set FIELD one value")
    config = configs[cells[0].cell_id]
    dataset = suite.dataset(args.task, args.profile)
    return algo.report_prepared(dataset, prepare(algo, dataset, config), config, Path(args.out))


def cmd_rollouts(args: argparse.Namespace) -> int:
    from harness.rollouts import STALL_CELLS, rollouts_report, rollouts_summary

    bad = [a for a in args.acting if "=" not in a]
    if bad:
        raise HarnessError(f"--acting takes FIELD=V, got {', '.join(bad)}")
    acting = dict(a.split("=", 1) for a in args.acting)  # typed by the config (Algorithm.acting_config)
    if args.summary:
        if args.out or args.pick:
            raise HarnessError("--summary draws nothing: drop --out and --pick")
        stall = STALL_CELLS if args.stall_cells is None else args.stall_cells
        print(rollouts_summary(Path(args.run_dir), args.cell, args.step, args.episodes, stall, acting))
        return 0
    if args.stall_cells is not None or len(args.cell) != 1 or not args.out:
        raise HarnessError("a figure is of one --cell, to --out PNG; --summary takes several and --stall-cells")
    pick = [k for k in (args.pick or "").split(",") if k]
    episodes = 5 if args.episodes is None and not pick else args.episodes  # --pick: among all of them
    print(rollouts_report(Path(args.run_dir), args.cell[0], args.step, episodes, Path(args.out), acting, pick))
    return 0


def cmd_reevaluate(args: argparse.Namespace) -> int:
    from harness.reevaluate import reevaluate

    tasks = _csv(args.tasks) if args.tasks else []
    for line in reevaluate(Path(args.run_dir), args.set, Path(args.out), sys.argv[1:], tasks, args.where or []):
        print(line, flush=True)
    return 0


def dry_run_lines(cells: Sequence[Cell], configs: Mapping[str, Any], args: argparse.Namespace) -> str:
    """The grid's price first (`harness.cost`), then one line per cell: its id, predicted minutes, budget
    and every field of its resolved config (what would run)."""
    import dataclasses
    import json

    from harness.cell import budget_for
    from harness.grid import GridOptions, plan_for

    budgets = {c.cell_id: budget_for(c, args.steps, args.eval_every, args.eval_episodes) for c in cells}
    opts = GridOptions(out=Path("."), address=args.address, cpus=args.cpus, gpus=args.gpus, memory_gb=args.memory)
    plan = plan_for(cells, configs, budgets, opts, {})
    costs = plan.costs()
    lines = plan.lines(args.gpus)
    for cell in cells:
        budget = json.dumps(dataclasses.asdict(budgets[cell.cell_id]))
        config = json.dumps(dataclasses.asdict(configs[cell.cell_id]), default=str)
        lines.append(
            f"{cell.cell_id}  about {costs[cell.cell_id].total_s / 60:.0f} min  budget {budget}  config {config}"
        )
    return "\n".join(lines)


def parse_seed_list(text: str) -> list[int]:
    """--seed-list's seeds: non-negative integers, each named once (a seed twice would run one cell twice)."""
    words = _csv(text)
    if not all(w.isdigit() for w in words):
        raise HarnessError(f"--seed-list {text!r}: seeds are non-negative integers separated by commas, e.g. 0,3,4")
    seeds = [int(w) for w in words]
    twice = sorted({s for s in seeds if seeds.count(s) > 1})
    if twice:
        raise HarnessError(f"--seed-list names seed {', '.join(map(str, twice))} more than once; name each seed once")
    return seeds


def cmd_run(args: argparse.Namespace) -> int:
    from harness.cell import budget_problem
    from harness.grid import GridOptions, expand_cells, resolve_configs, run_grid, validate

    if args.seed_list:
        seeds = parse_seed_list(args.seed_list)
    else:
        seeds = list(range(args.seeds))
    if not seeds:
        raise HarnessError("no seeds to run: --seeds must be at least 1 (or give --seed-list)")
    if args.memory < 0:
        raise HarnessError(f"--memory {args.memory:g}: the memory a cell reserves is 0 GiB or more")
    problem = budget_problem(args.steps, args.eval_every, args.eval_episodes)
    if problem:
        raise HarnessError(problem)
    algos = _csv(args.algos)
    tasks = validate(args.suite, _csv(args.tasks) if args.tasks else None, algos, args.profile)
    if not args.tasks:
        from harness.registry import get_suite
        from harness.suite import default_tasks

        note = default_tasks(get_suite(args.suite))[1]
        if note:
            print(note, flush=True)
    cells = expand_cells(args.suite, tasks, algos, seeds, args.profile, args.set or [])
    configs = resolve_configs(cells)  # once, for the whole run: a bad --set value fails here in one line
    if args.dry_run:
        print(dry_run_lines(cells, configs, args))
        return 0
    out = Path(args.out or f"runs/{args.suite}-{time.strftime('%Y%m%d-%H%M%S')}")
    check_dir(out, "--out", "give --out a directory: a new one, or a run dir to resume")
    opts = GridOptions(
        out=out,
        address=args.address,
        cpus=args.cpus,
        gpus=args.gpus,
        retries=args.retries,
        train_steps=args.steps,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        quiet=args.quiet,
        seed_group=args.seed_group,
        take_over=args.take_over,
        memory_gb=args.memory,
    )
    return run_grid(cells, configs, opts, sys.argv[1:])


def report_options(args: argparse.Namespace) -> ReportOptions:
    """The `harness report` flags as the one `ReportOptions` that `render_report` takes."""
    from harness.report import ReportOptions

    return ReportOptions(
        fmt=args.format,
        preset=args.preset,
        algos=tuple(_csv(args.algos)) if args.algos else None,
        mode=args.mode,
        rows_axis=args.rows,
        reference=args.reference,
        plots_dir=Path(args.plots) if args.plots else None,
        metrics=tuple(_csv(",".join(args.metrics or []))),
        curves=args.curves,
        goals=args.goals,
        costs=args.costs,
        tasks=tuple(_csv(args.tasks)) if args.tasks else None,
        allow_mixed_data=args.allow_mixed_data,
    )


# `harness report` flags that `--pair` does not read (its document is Markdown of both modes, goals and curves), and
# their defaults; and those only `--pair` reads
NOT_PAIRED = {
    "format": "markdown",
    "preset": "main",
    "mode": "final",
    "rows": "task",
    "algos": None,
    "reference": None,
    "plots": None,
    "curves": False,
    "goals": False,
    "costs": False,
    "allow_mixed_data": False,
}
PAIRED_ONLY = {"arm": None, "title": None, "note": None, "seeds_needed": True}


def _flags_given(args: argparse.Namespace, defaults: Mapping[str, Any]) -> list[str]:
    return [f"--{k.replace('_', '-')}" for k, v in defaults.items() if getattr(args, k) != v]


def pair_options(args: argparse.Namespace) -> PairOptions:
    """The `harness report --pair` flags as the `PairOptions` that `pair_report` takes; a flag it does not read is
    a HarnessError."""
    from harness.report.pair import PairOptions

    given = _flags_given(args, NOT_PAIRED)
    if given:
        dropped = ", ".join(given)
        raise HarnessError(f"--pair draws its own tables (Markdown, both modes, goals, curves); drop {dropped}")
    arms = [a.rpartition("=") for a in args.arm or []]
    bad = [p for p in args.pair if len(p.split(",")) != 2] + [k + e + v for k, e, v in arms if not (k and v)]
    if bad:
        raise HarnessError(f"--pair takes A,B and --arm KEY=LABEL; got {', '.join(bad)}")
    return PairOptions(
        pairs=tuple(tuple(p.split(",")) for p in args.pair),
        arms=tuple((key, label) for key, _, label in arms),
        title=args.title or PairOptions.title,
        note=args.note or "",
        tasks=tuple(_csv(args.tasks)) if args.tasks else None,
        metrics=tuple(_csv(",".join(args.metrics or []))),
        seeds_needed=args.seeds_needed,
    )


def _report_text(args: argparse.Namespace) -> str:
    if args.pair:
        from harness.report.pair import pair_report

        return pair_report(args.dirs, pair_options(args))
    from harness.report import render_report

    given = _flags_given(args, PAIRED_ONLY)
    if given:
        raise HarnessError(f"{', '.join(given)} go with --pair A,B")
    if args.plots:
        check_dir(Path(args.plots), "--plots", "give --plots a directory you can write")
    return render_report(args.dirs, report_options(args))


def cmd_report(args: argparse.Namespace) -> int:
    text = _report_text(args)
    if args.output:
        Path(args.output).write_text(text)
        print(f"wrote {args.output}")
    else:
        print(text)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="harness", description="Offline goal-conditioned hierarchical RL benchmark")
    sub = p.add_subparsers(dest="command", required=True)

    ls = sub.add_parser("list", help="list algorithms, suites, tasks or the configs each task's cells get")
    ls.add_argument(
        "what",
        choices=["algorithms", "suites", "tasks", "configs"],
        help="configs: Markdown tables of every task x algorithm's resolved cpu and paper configs, the fields that "
        "differ from the plugin's defaults (reports/configs.md)",
    )
    ls.add_argument("--suite", help="only this suite's tasks (tasks, configs)")
    ls.set_defaults(func=cmd_list)

    data = sub.add_parser("data", help="generate / inspect / plot datasets")
    dsub = data.add_subparsers(dest="action", required=True)
    for action, text in [
        ("generate", "make (or reuse) a task's dataset"),
        ("info", "print a dataset's statistics"),
        ("plot", "draw the maze and the dataset's trajectories"),
        ("view", "an algorithm's view of what its prepare makes of the data (its report_prepared hook)"),
    ]:
        d = dsub.add_parser(action, help=text)
        d.add_argument("task")
        d.add_argument("--profile", default="cpu")
        if action in ("plot", "view"):
            d.add_argument("--out", required=True, help="output PNG")
        if action == "view":
            d.add_argument("--algo", required=True, help="whose prepare to run and draw")
            d.add_argument(
                "--set", action="append", help="FIELD=VALUE config override (as `run --set ALGO.FIELD=VALUE`)"
            )
        d.set_defaults(func=cmd_data)
    expert = dsub.add_parser("expert", help="retrain a suite's data-collection expert (e.g. `ant`), gate it, ship it")
    expert.add_argument("name")
    expert.add_argument("--seed", type=int, default=0)
    expert.add_argument("--steps", type=int, default=None, help="environment steps (default: the published 400k)")
    expert.add_argument("--out", default=None, help="where to write it (default: into the installed package)")
    expert.set_defaults(func=cmd_expert)
    fetch = dsub.add_parser("fetch", help="download a task's dataset where there is network")
    fetch.add_argument("task")
    fetch.set_defaults(func=cmd_fetch)

    run = sub.add_parser("run", help="train and evaluate a task x algorithm x seed grid")
    run.add_argument("--suite", required=True)
    run.add_argument("--tasks", help="comma-separated (default: all of the suite's tasks)")
    run.add_argument("--algos", required=True, help="comma-separated algorithm names")
    run.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1")
    run.add_argument("--seed-list", help="explicit comma-separated seeds")
    run.add_argument(
        "--seed-group",
        type=int,
        metavar="K",
        help="seeds of a cell trained and evaluated together in one vmapped program "
        "(default: every seed on a GPU, the CPU's measured default otherwise; printed)",
    )
    run.add_argument("--profile", default="cpu", choices=["paper", "cpu", "smoke"])
    run.add_argument("--out", help="run directory (default runs/<suite>-<timestamp>); re-use it to resume")
    run.add_argument(
        "--set",
        action="append",
        help="ALGO.FIELD=V1[,V2...] config override / sweep axis; a tuple field's elements joined by x "
        "(hiql.value_hidden_dims=256x256)",
    )
    run.add_argument("--address", help="Ray cluster address (ray://host:port or auto); default: local Ray")
    run.add_argument("--cpus", type=float, default=1.0, help="CPUs per cell")
    run.add_argument("--gpus", type=float, default=0.0, help="GPUs per cell")
    run.add_argument(
        "--memory",
        type=float,
        default=0.0,
        metavar="GIB",
        help="memory each cell reserves from Ray, so no node runs more cells than fit in it "
        "(what cells hold: reports/benchmarks.md, 'Memory per cell'); default 0: none reserved",
    )
    run.add_argument("--retries", type=int, default=0, help="retry a failed cell this many times")
    run.add_argument("--steps", type=int, help="override the profile's training steps")
    run.add_argument("--eval-every", type=int, help="override the profile's evaluation interval")
    run.add_argument("--eval-episodes", type=int, help="override the profile's episodes per evaluation task")
    run.add_argument("--quiet", action="store_true")
    run.add_argument(
        "--take-over",
        action="store_true",
        help="take over a run dir held by a driver on another host that has died (this host cannot check it)",
    )
    run.add_argument("--dry-run", action="store_true", help="print each cell's resolved budget and config; run nothing")
    run.set_defaults(func=cmd_run)

    ro = sub.add_parser("rollouts", help="replay a checkpoint's evaluation episodes and draw its targets")
    ro.add_argument("run_dir")
    ro.add_argument(
        "--cell", action="append", required=True, help="cell id (under RUN_DIR/rows); --summary: may repeat"
    )
    ro.add_argument("--step", type=int, help="evaluation step of the checkpoint (default: the latest)")
    ro.add_argument(
        "--episodes",
        type=int,
        help="episodes, round-robin over the evaluation tasks (default 5; --summary, --pick: all of its evaluation's)",
    )
    ro.add_argument("--out", help="output PNG (required, but with --summary)")
    ro.add_argument(
        "--summary",
        action="store_true",
        help="draw nothing: one Markdown line per cell of its episodes aggregated (succeeded, failed-episode steps, "
        "the share of those steps with each target in a wall, stalled failures, each target's share of steps at g)",
    )
    ro.add_argument(
        "--pick",
        metavar="KINDS",
        help="draw only the first solved and/or failed episode (solved,failed) among those replayed "
        "(default with it: all of the evaluation's episodes)",
    )
    ro.add_argument(
        "--stall-cells",
        type=float,
        help="with --summary: a failure stalled if its position std over its last 200 steps is below this many "
        "maze cells (default 0.5)",
    )
    ro.add_argument(
        "--acting",
        action="append",
        default=[],
        help="FIELD=V (may repeat): an acting-only config field for the replay (Algorithm.acting_reads)",
    )
    ro.set_defaults(func=cmd_rollouts)

    re_ = sub.add_parser(
        "reevaluate",
        help="evaluate a run's finished cells again with acting-only fields changed, from their step checkpoints",
    )
    re_.add_argument("run_dir")
    re_.add_argument(
        "--set", action="append", required=True, help="ALGO.FIELD=V, an acting-only field (Algorithm.acting_reads)"
    )
    re_.add_argument("--tasks", help="comma-separated (default: every task of the run)")
    re_.add_argument("--where", action="append", help="FIELD=V: only cells whose resolved config has it")
    re_.add_argument("--out", required=True, help="run directory for the variant's rows (not RUN_DIR)")
    re_.set_defaults(func=cmd_reevaluate)

    rep = sub.add_parser("report", help="tables (Markdown/LaTeX/CSV), statistics and plots from run dirs")
    rep.add_argument(
        "dirs",
        nargs="+",
        help="run dirs; DIR:ALGO,ALGO takes only those algorithms' cells from DIR (a cell may come from one dir)",
    )
    rep.add_argument("--format", default="markdown", choices=["markdown", "latex", "csv"])
    rep.add_argument(
        "--preset", default="main", help="a preset of a registered paper (harness.papers); NAME:ALGO for a sweep preset"
    )
    rep.add_argument(
        "--algos",
        help="comma-separated: the table's algorithms, in column order (default: the preset's, then every other "
        "algorithm in the run dirs, by name)",
    )
    rep.add_argument(
        "--metrics",
        "--metric",
        action="append",
        help="comma-separated training metrics to tabulate (e.g. ti_error,ti_beats_stay); may repeat",
    )
    rep.add_argument("--curves", action="store_true", help="add a table per task of the score at every evaluation")
    rep.add_argument(
        "--goals", action="store_true", help="add a table per task of each evaluation goal's success at the end"
    )
    rep.add_argument("--costs", action="store_true", help="add a table of what each cell cost (setup/train/eval time)")
    rep.add_argument("--tasks", help="comma-separated: report only these tasks (default: every task in the run dirs)")
    rep.add_argument(
        "--mode",
        default="final",
        choices=["final", "best", "mean"],
        help="a run's score: its final evaluation, its best one, or the mean over its evaluations (curve area)",
    )
    rep.add_argument(
        "--allow-mixed-data",
        action="store_true",
        help="pool cells of one task and column trained on different data (different dataset fingerprints)",
    )
    rep.add_argument(
        "--rows", default="task", choices=["task", "algo"], help="one row per task (the default) or per algorithm"
    )
    rep.add_argument(
        "--reference", help="published columns: 'paper' (the preset's paper) or a registered paper (e.g. ogbench)"
    )
    rep.add_argument("--plots", help="directory for PNG/PDF figures")
    rep.add_argument("--output", help="write the table to this file")
    rep.add_argument(
        "--pair",
        action="append",
        default=[],
        help="A,B (may repeat): instead of the table, the paired difference A − B of two columns (keys or --arm "
        "labels), seeds paired by seed id: per-seed scores, 95%% CI and p, final and over the curve, per task and "
        "pooled, and the seed pairs 80%% power needs; DIR may end in @TASK,TASK (those tasks' cells only)",
    )
    rep.add_argument("--arm", action="append", help="with --pair, KEY=LABEL (may repeat): the columns shown, in order")
    rep.add_argument("--title", help="with --pair: the document's title")
    rep.add_argument("--note", help="with --pair: a paragraph under the title")
    rep.add_argument(
        "--seeds-needed",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="with --pair: beside each difference, the seed pairs that resolve it at p < 0.05 with 80%% power and "
        "their cell time at the cost model's rates (default: shown)",
    )
    rep.set_defaults(func=cmd_report)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command not in HOMELESS:
            check_home()
        return args.func(args)
    except HarnessError as exc:
        print(f"harness: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("harness: interrupted; re-run the same command to resume", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (`harness run --dry-run | head`): nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so the exit's flush cannot fail again
        return 0


if __name__ == "__main__":
    sys.exit(main())
