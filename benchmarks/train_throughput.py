"""Training throughput (updates/s) per algorithm and profile, for four ways of running the same math:

  reference  host-sampled batches (numpy on the CPU), one jitted update per call: the usual loop
  single     device-sampled batches, one update per call (Trainer chunk=1)
  fused      K updates per call in one lax.scan (Trainer chunk=K)
  vmap4      fused, 4 seeds trained at once by one vmapped program (updates/s counts all 4 seeds)

With --seed-groups 1,2,4: updates/s per seed of one fused program training a seed group of K seeds
(K=1: the plain fused trainer, as `harness run --seed-group 1`), i.e. whether K>1 pays on this device.

Usage: python benchmarks/train_throughput.py [--algos hiql,rdhrl] [--profiles cpu,paper] [--steps 200]
       python benchmarks/train_throughput.py --seed-groups 1,2,4 [--set actor_hidden_dims=512x512x512] [--json F]
Data: a generated pointmaze-medium-navigate dataset (smoke size by default, --data-profile cpu for 1M).
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import jax
import numpy as np

from harness.cell import prepare
from harness.data.samplers import device_tables
from harness.plugin import Spec
from harness.registry import get_algorithm
from harness.train import Trainer, init_state
from suites.pointmaze import SUITE


def host_batch_fn(algo, config, tables_np):  # noqa: ANN001, ANN201
    """The reference: relabel on the host with numpy, same index math as the device sampler."""
    sample = jax.jit(lambda key, tables: algo.sample(key, tables, config), backend="cpu")
    host_tables = {k: jax.device_put(v, jax.devices("cpu")[0]) for k, v in tables_np.items()}

    def make(key):  # noqa: ANN001, ANN202
        return jax.tree.map(np.asarray, sample(key, host_tables))  # arrays travel host -> device each step

    return make


def timed(fn, steps: int) -> float:  # noqa: ANN001
    fn()  # compile / warm up
    start = time.perf_counter()
    fn()
    return steps / (time.perf_counter() - start)


def setup(name: str, profile: str, dataset, overrides: dict[str, str]) -> tuple[Any, Any, dict, Spec]:  # noqa: ANN001
    """The algorithm, its config (profile + overrides), the device tables and the spec it trains with."""
    algo = get_algorithm(name)
    config = algo.config(profile, overrides)
    prepared = prepare(algo, dataset, config)
    return (
        algo,
        config,
        device_tables(dataset, dict(prepared.tables)),
        Spec(dataset.obs_dim, dataset.action_dim, prepared.info),
    )


def trainer_rate(algo, config, tables: dict, spec: Spec, steps: int, chunk: int, seeds: int) -> float:  # noqa: ANN001
    """Updates/s, all seeds together, of a Trainer with `chunk` updates per call (`seeds` > 1: vmapped)."""
    trainer = Trainer(algo, config, tables, chunk=chunk, vmap_seeds=seeds > 1)
    st, k = init_state(algo, spec, config, list(range(seeds)) if seeds > 1 else 0)
    holder = {"st": st, "k": k, "step": 0}

    def run() -> None:
        holder["st"], holder["k"], _ = trainer.run(holder["st"], holder["k"], holder["step"], steps)
        holder["step"] += steps

    return timed(run, steps * seeds)


def bench(name: str, profile: str, dataset, steps: int, overrides: dict[str, str]) -> dict[str, float]:  # noqa: ANN001
    algo, config, tables, spec = setup(name, profile, dataset, overrides)
    out: dict[str, float] = {}

    update = jax.jit(algo.update)
    make_batch = host_batch_fn(algo, config, {k: np.asarray(v) for k, v in tables.items()})
    state, key = init_state(algo, spec, config, 0)

    def reference() -> None:
        nonlocal state, key
        for _ in range(steps):
            key, k = jax.random.split(key)
            state, metrics = update(state, make_batch(k))
        jax.block_until_ready(metrics)

    out["reference"] = timed(reference, steps)
    for label, chunk, seeds in [("single", 1, 1), ("fused", steps, 1), ("vmap4", steps, 4)]:
        out[label] = trainer_rate(algo, config, tables, spec, steps, chunk, seeds)
    return out


def seed_group_rates(
    name: str,
    profile: str,
    dataset,
    steps: int,
    groups: list[int],  # noqa: ANN001
    overrides: dict[str, str],
) -> dict[int, float]:
    """Updates/s per seed of one fused program training K seeds, for each K in `groups`."""
    algo, config, tables, spec = setup(name, profile, dataset, overrides)
    return {k: trainer_rate(algo, config, tables, spec, steps, steps, k) / k for k in groups}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--algos", default="gcbc,gciql,hgcbc,hiql")
    p.add_argument("--profiles", default="cpu,paper")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--data-profile", default="smoke")
    p.add_argument("--seed-groups", help="comma-separated K: updates/s per seed of a seed group of K")
    p.add_argument("--set", action="append", default=[], help="FIELD=VALUE config override (every algorithm)")
    p.add_argument("--json", help="also write the figures to this file")
    args = p.parse_args()
    overrides = dict(item.split("=", 1) for item in args.set)
    dataset = SUITE.dataset("pointmaze-medium-navigate", args.data_profile)
    print(
        f"devices: {jax.devices()}; dataset {dataset.size} transitions; {args.steps} updates per measurement"
        f"{'; overrides ' + str(overrides) if overrides else ''}"
    )
    results: dict[str, dict[str, Any]] = {}
    if args.seed_groups:
        groups = [int(k) for k in args.seed_groups.split(",")]
        print(f"{'algo':12s} {'profile':8s} " + " ".join(f"{f'K={k}':>9s}" for k in groups) + "  (updates/s per seed)")
    else:
        print(
            f"{'algo':12s} {'profile':8s} {'reference':>10s} {'single':>10s} {'fused':>10s} {'vmap4':>10s}"
            f" {'fused/ref':>10s}"
        )
    for profile in args.profiles.split(","):
        for name in args.algos.split(","):
            if args.seed_groups:
                g = seed_group_rates(name, profile, dataset, args.steps, groups, overrides)
                print(f"{name:12s} {profile:8s} " + " ".join(f"{g[k]:9.1f}" for k in groups), flush=True)
                results.setdefault(name, {})[profile] = g
            else:
                r = bench(name, profile, dataset, args.steps, overrides)
                print(
                    f"{name:12s} {profile:8s} {r['reference']:10.1f} {r['single']:10.1f} {r['fused']:10.1f} "
                    f"{r['vmap4']:10.1f} {r['fused'] / r['reference']:9.2f}x",
                    flush=True,
                )
                results.setdefault(name, {})[profile] = r
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"devices": [str(d) for d in jax.devices()], "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
