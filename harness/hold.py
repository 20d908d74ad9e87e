"""One driver per run directory: `DIR/driver.json` names the `harness run` that holds DIR.

The hold is written to a temporary file and linked onto its final name, so it appears complete and
only one of two drivers starting together creates it (`os.link` fails where the name exists). A second
driver finds it and is refused while the holder lives; a hold whose process is gone (same host: no
such pid, or the pid now belongs to a process started later) is taken over with a notice. A hold from
another host (a run dir on a shared filesystem) cannot be checked: it is refused unless the user says
it is stale (`harness run --take-over`). The hold is removed when its driver ends, also on an error.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

from harness.errors import HarnessError
from harness.paths import create_exclusive

HOLD_FILE = "driver.json"


@dataclass(frozen=True)
class Holder:
    """The driver holding a run dir: its host, pid, start time and when its process began (pid reuse)."""

    host: str
    pid: int
    started: str
    proc_start: str | None = None  # /proc/<pid>/stat's start tick where there is one
    command: str = ""

    def describe(self) -> str:
        return f"host {self.host}, pid {self.pid}, started {self.started}"


def proc_start(pid: int) -> str | None:
    """When process `pid` began (clock ticks since boot, Linux /proc), or None where unknown."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rpartition(")")[2].split()[19]  # field 22; the name before ")" may hold spaces


def current_holder(command: str = "") -> Holder:
    pid = os.getpid()
    return Holder(socket.gethostname(), pid, time.strftime("%Y-%m-%dT%H:%M:%S%z"), proc_start(pid), command)


def is_alive(holder: Holder) -> bool:
    """Whether the holder's process (on this host) still runs: its pid exists and, where its start
    tick was recorded, began at that tick (a reused pid is another process)."""
    try:
        os.kill(holder.pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # exists, another user's
    return holder.proc_start is None or proc_start(holder.pid) in (None, holder.proc_start)


def read_holder(path: Path) -> Holder | None:
    """The hold at `path`; None where there is none or it is unreadable (never half-written: corrupt)."""
    try:
        held = Holder(**json.loads(path.read_text()))
    except (OSError, ValueError, TypeError):
        return None
    return held if isinstance(held.pid, int) and isinstance(held.host, str) else None


def refusal(root: Path, held: Holder, host: str) -> str | None:
    """Why `held` keeps this driver out of `root` (one line), or None where it may be taken over."""
    who = held.describe() + (f": `{held.command}`" if held.command else "")
    if held.host != host:
        return (
            f"run dir {root} is held by a driver on another host ({who}); this host cannot check whether it "
            "still runs: wait for it to end, or, if it has died, re-run this command with --take-over"
        )
    if is_alive(held):
        return (
            f"run dir {root} is held by a running driver ({who}); wait for it to finish, or stop it "
            f"(kill {held.pid}) and re-run this command to resume"
        )
    return None


def takeover_notice(root: Path, held: Holder | None, host: str) -> str:
    if held is None:
        return f"harness: run dir {root} had an unreadable {HOLD_FILE}; taking it over"
    why = "which --take-over says is gone" if held.host != host else "whose process is gone"
    return f"harness: run dir {root} was held by a driver ({held.describe()}) {why}; taking it over"


def _remove_if(path: Path, held: Holder | None) -> bool:
    """Remove the hold at `path` if it is still `held` (another driver may have replaced it since);
    whether this call removed it."""
    aside = path.with_name(f".{path.name}.{os.getpid()}.stale")
    try:
        os.replace(path, aside)
    except FileNotFoundError:
        return False
    moved = read_holder(aside)
    if moved != held and moved is not None:  # someone else's fresh hold: put it back
        try:
            os.link(aside, path)
        except FileExistsError:
            pass
        aside.unlink()
        return False
    aside.unlink()
    return True


def acquire(root: Path, me: Holder, take_over: bool = False) -> None:
    """Hold `root` for `me`; raise HarnessError naming the holder where another driver holds it."""
    path = Path(root) / HOLD_FILE
    for _ in range(5):
        if create_exclusive(path, json.dumps(asdict(me)) + "\n"):
            return
        held = read_holder(path)  # None: removed meanwhile (then nothing to remove), or corrupt
        why = None if held is None else refusal(Path(root), held, me.host)
        if held is not None and why is not None and not (take_over and held.host != me.host):
            raise HarnessError(why)
        if _remove_if(path, held):
            print(takeover_notice(Path(root), held, me.host), file=sys.stderr, flush=True)
    raise HarnessError(f"could not hold run dir {root}: its {HOLD_FILE} keeps changing; another driver is starting")


def release(root: Path, me: Holder) -> None:
    """Remove the hold if it is still `me`'s."""
    path = Path(root) / HOLD_FILE
    if read_holder(path) == me:
        _remove_if(path, me)


@contextmanager
def hold_run_dir(root: Path, command: str = "", take_over: bool = False) -> Iterator[Holder]:
    """Hold `root` for this process while the block runs (released also when it raises); a `root` made
    for the hold and left empty (e.g. the run was refused for bad input) is removed again."""
    me, made = current_holder(command), not Path(root).exists()
    acquire(root, me, take_over)
    try:
        yield me
    finally:
        release(root, me)
        if made and not any(Path(root).iterdir()):
            Path(root).rmdir()
