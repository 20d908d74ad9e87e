"""Where the harness keeps data and caches ($HARNESS_HOME, default ~/.cache/harness)."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from harness.errors import HarnessError


def harness_home() -> Path:
    return Path(os.environ.get("HARNESS_HOME", Path.home() / ".cache" / "harness")).expanduser()


def data_dir() -> Path:
    return harness_home() / "data"


def dir_problem(path: Path) -> str | None:
    """Why `path` cannot be a directory this process writes into (it is a file, or it is missing and the nearest
    existing folder above it is a file or cannot be written), or None. Nothing is left behind."""
    path = Path(path).expanduser().absolute()
    if path.exists() and not path.is_dir():
        return "it is a file, not a directory"
    found = next(p for p in (path, *path.parents) if p.exists())
    if not found.is_dir():
        return f"{found} is a file, not a directory"
    try:  # a real write: permissions alone do not tell (root; a read-only or virtual filesystem)
        fd, probe = tempfile.mkstemp(dir=found, prefix=".harness-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        cause = exc.strerror or type(exc).__name__
        return f"it cannot be written ({cause})" if found == path else f"it cannot be made ({found}: {cause})"
    return None


def check_dir(path: Path, what: str, fix: str) -> Path:
    """`path`, once `dir_problem` finds nothing wrong with it; else a one-line HarnessError naming `what` (e.g.
    `--out`) and saying what to do (`fix`)."""
    problem = dir_problem(path)
    if problem:
        raise HarnessError(f"{what} {path}: {problem}; {fix}")
    return Path(path)


def check_home() -> Path:
    """$HARNESS_HOME (`harness_home`), once it can be written (`check_dir`)."""
    return check_dir(harness_home(), "HARNESS_HOME", "set HARNESS_HOME to a directory you can write")


def damaged(path: Path, what: str, why: str, fix: str) -> HarnessError:
    """The one line for a file the harness reads that is missing, cut short, unreadable or of the wrong shape:
    the file, what is wrong with it, and what to do."""
    return HarnessError(f"{what} {path} is damaged ({why}); {fix}")


def reading_problem(exc: BaseException) -> str:
    """An exception raised while reading a file, as the `why` of `damaged`: its type and first line."""
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def object_problem(payload: Any, keys: Sequence[str]) -> str | None:
    """What keeps `payload` from being a JSON object with every one of `keys`, or None."""
    if not isinstance(payload, dict):
        return f"a JSON {type(payload).__name__}, not an object"
    missing = [k for k in keys if k not in payload]
    return f"no {missing[0]!r}" if missing else None


def read_json(path: Path, what: str, fix: str, shape: Callable[[Any], str | None] | None = None) -> Any:
    """The JSON in `path`, once `shape` (what is wrong with it, or None) accepts it; a missing, cut-short or
    ill-shaped file is one `damaged` line naming it, with `fix` (what to do)."""
    try:
        payload = json.loads(Path(path).read_text())
    except FileNotFoundError as exc:
        raise damaged(path, what, "missing", fix) from exc
    except (OSError, ValueError) as exc:  # ValueError: not JSON, or not text (UnicodeDecodeError)
        raise damaged(path, what, reading_problem(exc), fix) from exc
    problem = shape(payload) if shape else None
    if problem:
        raise damaged(path, what, problem, fix)
    return payload


@contextmanager
def atomic_path(final: Path) -> Iterator[Path]:
    """Yield a temporary path next to `final`; rename it onto `final` only if the block succeeds.

    A crash or an exception never leaves a partial file under the final name.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=final.parent, prefix=f".{final.name}.", suffix=".tmp")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, final)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def create_exclusive(final: Path, text: str) -> bool:
    """Write `text` to `final` only if no file has that name; False where one has.

    Like `atomic_path` the file appears complete (written under a temporary name first), but it is
    hard-linked onto `final` instead of renamed over it: of two processes creating it at once, exactly
    one succeeds, and an existing file is never replaced.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=final.parent, prefix=f".{final.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.link(tmp, final)
        return True
    except FileExistsError:
        return False
    finally:
        os.unlink(tmp)
