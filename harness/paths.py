"""Where the harness keeps data and caches ($HARNESS_HOME, default ~/.cache/harness)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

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
