"""`harness run --address` on a Ray cluster of two nodes on this machine (`ray.cluster_utils.Cluster`): the grid's
cells run on both nodes and each row names its node; a node killed mid-grid loses no row, and the cell it was
running is retried on the node left, where it resumes from its checkpoint."""

from __future__ import annotations

import json
import re
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from harness.results import load_results

pytestmark = pytest.mark.slow  # a two-node Ray cluster and a killed grid: about 3.5 min of a worker (-m slow)

ROOT = Path(__file__).resolve().parent.parent
STEPS, EVERY = 500, 100  # five rows a cell: the kill lands after a cell's first, well before its last


@dataclass(frozen=True)
class KilledGrid:
    out: Path
    head: str  # Ray node ids
    worker: str
    victim: str  # the cell the worker node was running when it was killed
    before: dict[str, bytes]  # every row file when the node was gone
    returncode: int
    stderr: str


def rows_of(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted((out / "rows").glob("*/*.json"))}


def node_of(row: bytes) -> str:
    return json.loads(row)["node"]


def first_checkpointed_on(out: Path, node_id: str) -> str | None:
    """A cell with a row from node `node_id` and the checkpoint of that row's step (what a resume starts from)."""
    for path, row in rows_of(out).items():
        cell, step = Path(path).parent.name, int(Path(path).stem)
        if node_of(row).endswith("/" + node_id) and (out / "checkpoints" / cell / f"step-{step}.pkl").exists():
            return cell
    return None


@pytest.fixture(scope="module")
def killed_grid(tmp_path_factory: pytest.TempPathFactory, session_home: Path) -> KilledGrid:
    """Two cells of one CPU each on a head and a worker node of one CPU each; the worker node is killed
    (SIGKILL, as in a crash) once its cell has written its first row and checkpoint."""
    from ray.cluster_utils import Cluster

    out = tmp_path_factory.mktemp("cluster") / "run"
    # started after session_home set $HARNESS_HOME: the nodes' workers inherit it
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    driver = None
    try:
        worker = cluster.add_node(num_cpus=1)
        log = out.parent / "driver.err"
        with open(log, "w") as err:
            driver = subprocess.Popen(
                [sys.executable, "-m", "harness.cli", "run", "--suite", "pointmaze", "--profile", "smoke"]
                + ["--tasks", "pointmaze-medium-navigate", "--algos", "gcbc", "--seeds", "2", "--cpus", "1"]
                + ["--steps", str(STEPS), "--eval-every", str(EVERY), "--eval-episodes", "1", "--quiet"]
                + ["--address", cluster.address, "--out", str(out)],  # no --retries: a lost node is retried anyway
                cwd=ROOT,
                stdout=subprocess.DEVNULL,
                stderr=err,
            )
        deadline = time.time() + 300
        while (victim := first_checkpointed_on(out, worker.node_id)) is None:
            assert driver.poll() is None and time.time() < deadline, log.read_text()[-2000:]
            time.sleep(0.1)
        cluster.remove_node(worker, allow_graceful=False)
        before = rows_of(out)
        returncode = driver.wait(timeout=300)
        return KilledGrid(out, cluster.head_node.node_id, worker.node_id, victim, before, returncode, log.read_text())
    finally:
        if driver is not None and driver.poll() is None:
            driver.kill()
            driver.wait()
        cluster.shutdown()


def test_cells_run_on_two_nodes_and_rows_name_theirs(killed_grid: KilledGrid) -> None:
    g, host = killed_grid, socket.gethostname()
    head, worker = f"{host}/{g.head}", f"{host}/{g.worker}"
    rows = rows_of(g.out)
    assert {node_of(v) for v in rows.values()} == {head, worker}
    assert {node_of(v) for k, v in rows.items() if not k.startswith(f"rows/{g.victim}/")} == {head}  # the other cell
    assert {node_of(v) for k, v in g.before.items() if k.startswith(f"rows/{g.victim}/")} == {worker}


def test_a_node_lost_mid_grid_loses_no_row_and_its_cell_resumes_on_the_other(killed_grid: KilledGrid) -> None:
    g = killed_grid
    assert g.returncode == 0, g.stderr[-2000:]
    assert len(list((g.out / "done").glob("*.json"))) == 2 and not list((g.out / "failed").glob("*.json"))
    after = rows_of(g.out)
    assert {k: after.get(k) for k in g.before} == g.before  # byte for byte: no row lost or rewritten
    assert len(load_results([g.out])) == 2 * STEPS // EVERY  # every row, once
    steps_before = sorted(int(Path(k).stem) for k in g.before if k.startswith(f"rows/{g.victim}/"))
    later = {k: v for k, v in after.items() if k.startswith(f"rows/{g.victim}/") and k not in g.before}
    assert later, f"the kill should land before {g.victim} finished (it had rows at {steps_before})"
    assert {node_of(v) for v in later.values()} == {f"{socket.gethostname()}/{g.head}"}
    resumed = re.findall(
        r"resumed from its step-(\d+) checkpoint on (\S+)", (g.out / "logs" / f"{g.victim}.log").read_text()
    )
    assert len(resumed) == 1, resumed  # retried once, and not from step 0
    step, node = int(resumed[0][0]), resumed[0][1]
    assert step in steps_before and node == f"{socket.gethostname()}/{g.head}"
