"""Training throughput (updates/s) per algorithm and profile, for four ways of running the same math:

  reference  host-sampled batches (numpy on the CPU), one jitted update per call: the usual loop
  single     device-sampled batches, one update per call (Trainer chunk=1)
  fused      K updates per call in one lax.scan (Trainer chunk=K)
  vmap4      fused, 4 seeds trained at once by one vmapped program (updates/s counts all 4 seeds)

Usage: python benchmarks/train_throughput.py [--algos hiql,rdhrl] [--profiles cpu,paper] [--steps 200]
Data: a generated pointmaze-medium-navigate dataset (smoke size by default, --data-profile cpu for 1M).
"""

from __future__ import annotations

import argparse
import time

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


def bench(name: str, profile: str, dataset, steps: int) -> dict[str, float]:  # noqa: ANN001
    algo = get_algorithm(name)
    config = algo.config(profile)
    prepared = prepare(algo, dataset, config)
    tables = device_tables(dataset, dict(prepared.tables))
    spec = Spec(dataset.obs_dim, dataset.action_dim, prepared.info)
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
    for label, chunk, seeds in [("single", 1, 0), ("fused", steps, 0), ("vmap4", steps, [0, 1, 2, 3])]:
        trainer = Trainer(algo, config, tables, chunk=chunk, vmap_seeds=bool(seeds))
        st, k = init_state(algo, spec, config, seeds if seeds else 0)
        holder = {"st": st, "k": k, "step": 0}

        def run(trainer: Trainer = trainer, holder: dict = holder) -> None:
            holder["st"], holder["k"], _ = trainer.run(holder["st"], holder["k"], holder["step"], steps)
            holder["step"] += steps

        out[label] = timed(run, steps * (len(seeds) if seeds else 1))
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--algos", default="gcbc,gciql,hgcbc,hiql")
    p.add_argument("--profiles", default="cpu,paper")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--data-profile", default="smoke")
    args = p.parse_args()
    dataset = SUITE.dataset("pointmaze-medium-navigate", args.data_profile)
    print(f"devices: {jax.devices()}; dataset {dataset.size} transitions; {args.steps} updates per measurement")
    print(f"{'algo':12s} {'profile':8s} {'reference':>10s} {'single':>10s} {'fused':>10s} {'vmap4':>10s}"
          f" {'fused/ref':>10s}")
    for profile in args.profiles.split(","):
        for name in args.algos.split(","):
            r = bench(name, profile, dataset, args.steps)
            print(f"{name:12s} {profile:8s} {r['reference']:10.1f} {r['single']:10.1f} {r['fused']:10.1f} "
                  f"{r['vmap4']:10.1f} {r['fused'] / r['reference']:9.2f}x", flush=True)


if __name__ == "__main__":
    main()
