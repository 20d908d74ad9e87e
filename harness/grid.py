"""The seed x task x algorithm grid, scheduled with Ray (a local Ray by default, a cluster by address).

One driver holds a run dir at a time (`harness.hold`). No plugin does JAX work at import, so no
JAX thread runs while Ray forks its processes (JAX warns of such forks). Each task's dataset (and
its fingerprint, recorded per cell in the manifest) and each distinct `prepare` result are made once
on the driver and shared with every cell through Ray's object store. Seeds of one (task, algorithm,
config) run as seed groups of up to K cells, one Ray task each (one vmapped program, one lockstep evaluator; see
`harness.cell.run_group`). Cells write their rows into the run directory themselves (for a
cluster, `--out` must be on a filesystem every node sees). Finished cells are skipped on a re-run,
interrupted ones resume from their checkpoints; groups are formed from the unfinished cells only.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import platform
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import MISSING, asdict, dataclass, replace
from dataclasses import fields as dataclass_fields
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from harness.cell import Budget, budget_for, prepare, resolve_config, run_group
from harness.cost import Plan, load_rates, size_factor, slots_for
from harness.data.dataset import GoalDataset, fingerprint
from harness.environment import lock_status, made_with_text, numerics
from harness.errors import HarnessError
from harness.hold import hold_run_dir
from harness.plugin import Algorithm
from harness.registry import get_algorithm, get_suite
from harness.results import Cell, ResultsStore, data_entries, manifest_records
from harness.suite import default_tasks

# Each cell gets `cpus` cores: XLA/BLAS thread pools are sized to match so cells do not oversubscribe.
THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS")
# Seeds per program when --seed-group is not given and cells run on the CPU: on this project's 2-core
# CPU a group trains no faster per seed than one seed alone (reports/benchmarks.md, "Seed groups").
CPU_SEED_GROUP = 1
# A group whose Ray node died (preempted, crashed, removed) is resubmitted, to resume from its checkpoints on
# another node, up to this many times beyond --retries: the loss is the cluster's, not the cell's.
NODE_LOSS_RETRIES = 3
VERSIONED = (
    "rdhrl-harness",
    "jax",
    "jaxlib",
    "flax",
    "optax",
    "numpy",
    "mujoco",
    "ogbench",
    "gymnasium",
    "gymnasium-robotics",
    "minari",
    "ray",
    "scikit-learn",
    "pandas",
    "torch",
)


def split_set(item: str, expected: str, one_value: bool = False) -> tuple[str, str, str]:
    """A `--set` item `ALGO.FIELD=VALUES` as (ALGO, FIELD, VALUES); a malformed one (or, with `one_value`, one
    with several comma-separated values) is a one-line error that shows `expected`."""
    head, sep, values = item.partition("=")
    owner, dot, key = head.partition(".")
    if not sep or not dot or not key or not values or (one_value and "," in values):
        raise HarnessError(f"malformed --set {item!r}; expected {expected}")
    return owner, key, values


def parse_sets(sets: Sequence[str], algos: Sequence[str]) -> dict[str, list[tuple[str, list[str]]]]:
    """`--set algo.key=v1,v2` -> {algo: [(key, [v1, v2])]}; `all.key=...` applies to every algo."""
    axes: dict[str, list[tuple[str, list[str]]]] = {a: [] for a in algos}
    for item in sets:
        owner, key, values = split_set(item, "ALGO.FIELD=V1[,V2,...], e.g. hiql.waysteps=10,25")
        if owner != "all" and owner not in axes:
            valid = ", ".join(["all", *algos])
            raise HarnessError(f"--set {item!r} names algorithm {owner!r}, not in --algos; valid: {valid}")
        for algo in algos if owner == "all" else [owner]:
            axes[algo].append((key, values.split(",")))
    return axes


def expand_cells(
    suite: str,
    tasks: Sequence[str],
    algos: Sequence[str],
    seeds: Sequence[int],
    profile: str,
    sets: Sequence[str] = (),
) -> list[Cell]:
    """All cells of the grid, in grid order (a malformed --set fails here; `resolve_configs` checks the rest)."""
    axes = parse_sets(sets, algos)
    cells = []
    for task, algo in itertools.product(tasks, algos):
        keys = [k for k, _ in axes[algo]]
        for combo in itertools.product(*[v for _, v in axes[algo]]):
            overrides = tuple(zip(keys, combo))
            cells.extend(Cell(suite, task, algo, seed, profile, overrides) for seed in seeds)
    return cells


def resolve_configs(cells: Sequence[Cell]) -> dict[str, Any]:
    """Each cell's resolved config (`harness.cell.resolve_config`) by cell id, made once for the driver's every
    use (a cell's Ray task resolves its own where it runs): an unknown field or bad value fails here, in one
    line, before anything runs."""
    return {c.cell_id: resolve_config(c) for c in cells}


def validate(suite_name: str, tasks: Sequence[str] | None, algos: Sequence[str], profile: str) -> list[str]:
    """The tasks to run; HarnessError for an unknown suite, algorithm, profile or task."""
    suite = get_suite(suite_name)
    for name in algos:
        get_algorithm(name)  # an unknown name: one line with the valid choices
    if profile not in suite.profiles:
        raise HarnessError(f"unknown profile {profile!r} for suite {suite_name}; valid: {', '.join(suite.profiles)}")
    chosen = list(tasks) if tasks else list(default_tasks(suite)[0])
    for task in chosen:
        if task not in suite.tasks:
            raise HarnessError(f"unknown task {task!r} in suite {suite_name}; valid choices: {', '.join(suite.tasks)}")
    return chosen


def _versions() -> dict[str, str]:
    out = {}
    for name in VERSIONED:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            continue
    return out


def git_revision(root: Path = Path(__file__).resolve().parent.parent) -> str:
    """HEAD of the checkout at `root`, "-dirty" if a tracked file outside reports/ differs from it."""
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(
            # reports/ holds documents and committed run dirs (a grid writing into one would mark itself dirty)
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)reports"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=5,
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "") if rev.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def manifest(
    cells: Sequence[Cell], configs: Mapping[str, Any], budgets: Mapping[str, Budget], argv: Sequence[str]
) -> dict[str, Any]:
    """The run's record: command, revision, versions (and whether they are the locked set), machine, and
    each cell's resolved config and budget (`with_data` adds the data each cell trains on)."""
    return {
        "command": " ".join(["harness", *argv]),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "git_revision": git_revision(),
        "versions": _versions(),
        "lock": lock_status(),
        "machine": machine(),
        "cells": {
            c.cell_id: {"cell": asdict(c), "config": asdict(configs[c.cell_id]), "budget": asdict(budgets[c.cell_id])}
            for c in cells
        },
    }


def machine() -> dict[str, Any]:
    """The machine the driver ran on: platform, Python, CPUs, and its numerical code paths, which the cells on this
    machine inherit (`harness.environment.numerics`, with XLA_FLAGS where set)."""
    flags = {"xla_flags": os.environ["XLA_FLAGS"]} if os.environ.get("XLA_FLAGS") else {}
    cpu = {"platform": platform.platform(), "python": sys.version.split()[0], "cpus": os.cpu_count()}
    return {**cpu, "numerics": numerics(), **flags}


def with_data(record: dict[str, Any], cells: Sequence[Cell], prints: Mapping[str, dict[str, Any]]) -> dict[str, Any]:
    """The record with each cell's dataset fingerprint (`harness.data.dataset.fingerprint`, by task) as its
    entry's `data`; cells whose task has none here (finished before this driver: no data loaded) get none."""
    entries = dict(record["cells"])
    for c in cells:
        if c.task in prints:
            entries[c.cell_id] = {**entries[c.cell_id], "data": prints[c.task]}
    return {**record, "cells": entries}


def added_at_default(config: Any, recorded: Mapping[str, Any]) -> set[str]:
    """The fields of `config` that its recorded form lacks and that hold their declared default: fields added to
    the plugin's config class since the cell started. A new field's default keeps what the code did before it
    (the plugin contract, harness.plugin), so they leave the cell as it started."""
    return {
        f.name
        for f in dataclass_fields(config)
        if f.name not in recorded and f.default is not MISSING and getattr(config, f.name) == f.default
    }


def check_resumable(store: ResultsStore, record: dict[str, Any], configs: Mapping[str, Any]) -> None:
    """A cell already in DIR must be resumed with the config and budget it started with (fields added to its
    config class since, at their defaults, aside)."""
    earlier: dict[str, Any] = {}
    for r in manifest_records(store.root):
        earlier.update(r.get("cells", {}))
    for cell_id, entry in record["cells"].items():
        before = earlier.get(cell_id)
        if before is None:
            continue
        same = {k: v for k, v in json.loads(json.dumps(entry, default=str)).items() if k != "data"}
        added = added_at_default(configs[cell_id], before.get("config", {}))
        same["config"] = {k: v for k, v in same["config"].items() if k not in added}
        if same != {k: v for k, v in before.items() if k != "data"}:
            raise HarnessError(
                f"cell {cell_id} in {store.root} was started with another config or budget "
                f"(see its manifest.json); use a new --out to run the changed config"
            )


def check_same_data(store: ResultsStore, record: dict[str, Any]) -> None:
    """A cell already in DIR must be resumed on the data it started on (where both are recorded)."""
    before = data_entries(manifest_records(store.root))
    for cell_id, entry in record["cells"].items():
        now = entry.get("data", {}).get("arrays")
        other = sorted({d["arrays"] for d in before.get(cell_id, [])} - {now})
        if now and other:
            hint = numerics_hint(before[cell_id], other[0], entry["data"])
            raise HarnessError(
                f"cell {cell_id} in {store.root} was started on other data (dataset {other[0]}, now {now}): "
                f"its task's dataset changed since{hint}; use a new --out"
            )


def numerics_hint(entries: Sequence[Mapping[str, Any]], before: str, now: Mapping[str, Any]) -> str:
    """Where the harness generated the data here: the numerical code paths they were made under here and, where
    recorded (a cell's `data_entries`), there (`harness.environment.numerics`), as generated data differ in their
    bits between them."""
    if "made_with" not in now:
        return ""
    then = next((d["made_with"] for d in entries if d["arrays"] == before and "made_with" in d), None)
    here = made_with_text(now["made_with"])
    if then is None:
        return f" (generated data depend on OpenBLAS's kernel and numpy's SIMD dispatch; here: {here})"
    fix = "set OPENBLAS_CORETYPE / NPY_DISABLE_CPU_FEATURES to match"
    return f" (made under {made_with_text(then)}; here under {here}: {fix})"


def prepare_key(task: str, algo: Algorithm, config: Any) -> str:
    """Identifies a `prepare` result: the task, the prepare function and the config fields it reads
    (`Algorithm.prepare_reads`; all fields when None), so algorithms sharing a prepare share results."""
    reads = algo.prepare_reads
    fields = asdict(config) if reads is None else {name: getattr(config, name) for name in reads}
    owner = algo.name if reads is None or algo.prepare is None else f"{algo.prepare.__module__}.{algo.prepare.__name__}"
    text = json.dumps({"task": task, "prepare": owner, "fields": fields}, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def seed_groups(cells: Sequence[Cell], size: int) -> list[list[Cell]]:
    """Cells that differ only in their seed, in groups of up to `size` in grid order; groups of one
    for plugins that are not JAX (nothing to vmap)."""
    same: dict[Cell, list[Cell]] = {}
    for c in cells:
        same.setdefault(replace(c, seed=0), []).append(c)
    groups = []
    for members in same.values():
        k = size if get_algorithm(members[0].algo).jax else 1
        groups.extend(members[i : i + k] for i in range(0, len(members), k))
    return groups


def seed_group_size(requested: int | None, gpus: float, seeds: int) -> tuple[int, str]:
    """K and why: `--seed-group`, else every seed of a cell on a GPU (cells get one iff `--gpus` > 0:
    Ray hides GPUs from tasks that ask for none), else the CPU's measured default."""
    if requested is not None:
        if requested < 1:
            raise HarnessError(f"--seed-group must be at least 1, not {requested}")
        return requested, "--seed-group"
    if gpus > 0:
        return seeds, "GPU default: every seed of a cell"
    return CPU_SEED_GROUP, "CPU default, measured: reports/benchmarks.md"


def _group_task(cells: list[Cell], out: str, dataset: Any, prepared: Any, budget: Budget) -> list[Cell]:
    """Body of one Ray task (never raises; failures are recorded in the store): the cells left unfinished."""
    store = ResultsStore(Path(out))
    run_group(cells, store, dataset, prepared, budget)
    return [c for c in cells if not store.is_done(c)]


@dataclass
class GridOptions:
    out: Path
    address: str | None = None
    cpus: float = 1.0
    gpus: float = 0.0
    retries: int = 0
    train_steps: int | None = None
    eval_every: int | None = None
    eval_episodes: int | None = None
    quiet: bool = False
    seed_group: int | None = None
    take_over: bool = False  # take over a run dir held by a driver on another host (cannot be checked)
    memory_gb: float = 0.0  # Ray memory reserved per cell (GiB); 0 reserves none


GIB = 2**30


def task_options(opts: GridOptions) -> dict[str, Any]:
    """The Ray options of a cell's task. max_calls=1: each task in a fresh worker process, so what a finished
    cell leaves behind (JAX's compiled functions, its arrays, allocator pages) goes with its process instead of
    into the next cell's (benchmarks.md, "Memory per cell"); the worker's start is seconds against a cell's
    minutes. max_retries=0: the driver retries (--retries) and records each failure."""
    memory = int(opts.memory_gb * GIB) or None
    return {"num_cpus": opts.cpus, "num_gpus": opts.gpus, "memory": memory, "max_retries": 0, "max_calls": 1}


def cell_resources(opts: GridOptions) -> dict[str, float]:
    """What one cell asks Ray for, in Ray's names: its GPUs where it runs on GPUs, else its CPUs, and the
    memory it reserves (bytes)."""
    device = {"GPU": opts.gpus} if opts.gpus > 0 else {"CPU": opts.cpus}
    return {**device, "memory": opts.memory_gb * GIB}


def check_memory_fits(memory_gb: float, nodes: Sequence[Mapping[str, Any]]) -> None:
    """A cell's reservation must fit one live node of the cluster (`ray.nodes()`): Ray would hold the cell
    back for ever otherwise."""
    largest = max((n["Resources"].get("memory", 0.0) for n in nodes if n.get("Alive")), default=0.0)
    if memory_gb * GIB > largest:
        raise HarnessError(
            f"--memory {memory_gb:g}: no node of the Ray cluster has {memory_gb:g} GiB for a task (the largest "
            f"has {largest / GIB:.1f} GiB); lower --memory (0 reserves none) or add a node with more memory"
        )


def _thread_env(cpus: float) -> dict[str, str]:
    """The cell workers' thread counts for `cpus` CPUs; XLA_FLAGS already set (e.g. `--xla_cpu_max_isa=AVX2`, to
    run the code paths of a machine without AVX-512) are kept, first."""
    n = str(max(1, int(cpus)))
    env = dict.fromkeys(THREAD_VARS, n)
    threads = f"--xla_cpu_multi_thread_eigen={'true' if int(cpus) > 1 else 'false'} intra_op_parallelism_threads={n}"
    env["XLA_FLAGS"] = " ".join(filter(None, [os.environ.get("XLA_FLAGS", ""), threads]))
    return env


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While the block runs, SIGTERM (`kill`, a scheduler's preemption) stops the driver as Ctrl-C does: the
    block's cleanup runs and the CLI says how to resume. `ray.init` puts in a SIGTERM handler of its own
    (exit 1, no word of resuming), so this goes in after it; the previous handler comes back at the end."""
    if threading.current_thread() is not threading.main_thread():  # only the main thread may set handlers
        yield
        return
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def local_ray(opts: GridOptions, needed: bool) -> Iterator[None]:
    """Ray for the grid's cells while the block runs (none where nothing is left to run); SIGTERM
    interrupts the block (`sigterm_as_interrupt`), and Ray shuts down either way."""
    if not needed:
        yield
        return
    import ray

    ray.init(
        address=opts.address or "local",  # no --address: a Ray of its own, never another run's that happens to be here
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
        runtime_env={"env_vars": _thread_env(opts.cpus)},
    )
    try:
        with sigterm_as_interrupt():
            yield
    finally:
        ray.shutdown()


def plan_for(
    cells: Sequence[Cell],
    configs: Mapping[str, Any],
    budgets: Mapping[str, Budget],
    opts: GridOptions,
    resources: Mapping[str, float],
) -> Plan:
    """The cost model's plan of `cells`: this machine's rates, and as many cells at a time as the Ray
    cluster's `resources` (this machine's CPUs where none are given) hold at what a cell asks for
    (`cell_resources`)."""
    total = dict(resources) if resources else {"CPU": float(os.cpu_count() or 1)}
    where = f"on the Ray cluster at {opts.address}" if opts.address else "on this machine"
    sizes = {c.cell_id: size_factor(configs[c.cell_id]) for c in cells}
    return Plan(cells, budgets, sizes, load_rates(), slots_for(cell_resources(opts), total), where)


def run_grid(cells: Sequence[Cell], configs: Mapping[str, Any], opts: GridOptions, argv: Sequence[str]) -> int:
    """Run every unfinished cell with its config (`resolve_configs`); return 0 if all finished, 1 if any failed.
    Holds `opts.out` meanwhile.

    The hold comes first: a second driver is refused before it starts anything."""
    store = ResultsStore(opts.out)
    with hold_run_dir(store.root, " ".join(["harness", *argv]), opts.take_over):
        store.check_files(cells)  # a damaged file it builds on: one line, before anything runs
        todo = [c for c in cells if not store.is_done(c)]
        with local_ray(opts, needed=bool(todo)):
            return _drive(cells, configs, todo, store, opts, argv)


@dataclass(frozen=True)
class RunPlan:
    """What a driver runs, settled before anything is submitted: each cell's budget, the seed groups the
    unfinished cells run in (up to `group_size` seeds each, and why that many) and the run's record."""

    budgets: dict[str, Budget]
    group_size: int
    why: str
    groups: list[list[Cell]]
    record: dict[str, Any]


def cell_budgets(cells: Sequence[Cell], opts: GridOptions) -> dict[str, Budget]:
    """Each cell's budget by cell id: its profile's, with `--steps`, `--eval-every` and `--eval-episodes` over it."""
    return {c.cell_id: budget_for(c, opts.train_steps, opts.eval_every, opts.eval_episodes) for c in cells}


def run_plan(
    cells: Sequence[Cell], configs: Mapping[str, Any], todo: Sequence[Cell], opts: GridOptions, argv: Sequence[str]
) -> RunPlan:
    """The plan of a grid whose unfinished cells are `todo`; its record is the manifest (`manifest`) with K, the
    seed group size (numbers match across K to rounding)."""
    size, why = seed_group_size(opts.seed_group, opts.gpus, len({c.seed for c in cells}))
    budgets = cell_budgets(cells, opts)
    record = {**manifest(cells, configs, budgets, argv), "seed_group": size}
    return RunPlan(budgets, size, why, seed_groups(todo, size), record)


def grid_line(plan: RunPlan, cells: Sequence[Cell], todo: Sequence[Cell]) -> str:
    """The driver's line on what it runs, after the price."""
    runs = f"{len(cells)} cells, {len(todo)} to run in {len(plan.groups)} Ray tasks"
    return f"grid: {runs}; seed groups of up to {plan.group_size} ({plan.why})"


def retry_limit(retries: int, node_lost: bool) -> int:
    """How many times a group is resubmitted: `--retries`, and `NODE_LOSS_RETRIES` more where its node died."""
    return retries + (NODE_LOSS_RETRIES if node_lost else 0)


def share_inputs(
    todo: Sequence[Cell], configs: Mapping[str, Any], local: Mapping[str, GoalDataset], put: Callable[[Any], Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """What the unfinished cells train on, through `put` (Ray's object store): each task's dataset by task, and
    each cell's `prepare` result by cell id, made once per distinct `prepare_key`."""
    datasets = {task: put(data) for task, data in local.items()}
    made: dict[str, Any] = {}
    prepared = {}
    for c in todo:
        key = prepare_key(c.task, get_algorithm(c.algo), configs[c.cell_id])
        if key not in made:
            made[key] = put(prepare(get_algorithm(c.algo), local[c.task], configs[c.cell_id]))
        prepared[c.cell_id] = made[key]
    return datasets, prepared


def collect(ref: Any, group: list[Cell], store: ResultsStore) -> tuple[list[Cell], bool]:
    """A finished group task's unfinished cells, and whether it was lost with its node. A task whose worker
    crashed (e.g. killed for memory) or whose node died marks its unfinished cells failed."""
    import ray

    try:
        return ray.get(ref), False
    except Exception as exc:
        failed = [c for c in group if not store.is_done(c)]
        for c in failed:
            store.mark_failed(c, f"worker died: {type(exc).__name__}", {"error_type": type(exc).__name__})
        return failed, isinstance(exc, ray.exceptions.NodeDiedError)


def submit_and_retry(
    groups: Sequence[list[Cell]],
    submit: Callable[[list[Cell]], Any],
    store: ResultsStore,
    retries: int,
    refresh: Callable[[list[Cell]], None],
) -> None:
    """Submit every group, then, as each task ends, resubmit its unfinished cells up to `retry_limit` times;
    `refresh` is shown the cells still running about once a second."""
    import ray

    pending = {submit(g): (g, 0) for g in groups}
    while pending:
        ready, _ = ray.wait(list(pending), timeout=1.0)
        refresh([c for g, _ in pending.values() for c in g])
        for ref in ready:
            group, attempt = pending.pop(ref)
            failed, lost = collect(ref, group, store)
            if failed and attempt < retry_limit(retries, lost):
                pending[submit(failed)] = (failed, attempt + 1)


def _drive(
    cells: Sequence[Cell],
    configs: Mapping[str, Any],
    todo: list[Cell],
    store: ResultsStore,
    opts: GridOptions,
    argv: Sequence[str],
) -> int:
    """`run_grid`'s body, with Ray up: the plan and its checks, the price, the record, then the groups."""
    import ray

    from harness.progress import GridProgress

    plan = run_plan(cells, configs, todo, opts, argv)
    check_resumable(store, plan.record, configs)
    if todo and opts.memory_gb > 0:
        check_memory_fits(opts.memory_gb, ray.nodes())
    cost = plan_for(todo, configs, plan.budgets, opts, ray.cluster_resources() if todo else {})
    for line in [*cost.lines(opts.gpus, store.root), grid_line(plan, cells, todo)]:
        print(line, file=sys.stderr, flush=True)
    local = {c.task: get_suite(c.suite).dataset(c.task, c.profile) for c in todo}  # once per task
    record = with_data(plan.record, cells, {task: fingerprint(data) for task, data in local.items()})
    check_same_data(store, record)
    store.write_manifest(record)
    view = GridProgress(store, cells, quiet=opts.quiet, plan=cost)
    if todo:
        datasets, prepared = share_inputs(todo, configs, local, ray.put)
        remote = ray.remote(**task_options(opts))(_group_task)

        def submit(group: list[Cell]) -> Any:
            c = group[0]
            return remote.remote(group, str(opts.out), datasets[c.task], prepared[c.cell_id], plan.budgets[c.cell_id])

        submit_and_retry(plan.groups, submit, store, opts.retries, view.refresh)
    view.finish()
    return 1 if any(not store.is_done(c) for c in cells) else 0
