"""The committed lock, ./setup.sh installing from it once (then only checking), and the README's two commands."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tomllib
from pathlib import Path

from harness.environment import lock_differences, lock_status, normalise, parse_lock

ROOT = Path(__file__).resolve().parent.parent
LOCK = ROOT / "requirements.lock"


def test_the_lock_pins_every_dependency_exactly() -> None:
    locked = parse_lock(LOCK.read_text())
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = [*project["dependencies"], *(d for extra in project["optional-dependencies"].values() for d in extra)]
    names = {normalise(re.split(r"[ \[<>=!~;]", d, maxsplit=1)[0]) for d in wanted}
    assert names - set(locked) == set(), "pyproject dependencies missing from requirements.lock"
    assert locked["torch"] == "2.13.0+cpu"  # the CPU build, not a multi-GB CUDA one
    assert {"pip", "setuptools"} <= set(locked)  # torch needs a newer setuptools than a fresh venv's
    assert not {"rdhrl-harness", "harness-torch-gcbc"} & set(locked)  # the editable project packages are not locked
    assert all(re.fullmatch(r"[a-z0-9-]+==\S+", f"{k}=={v}") for k, v in locked.items())


def test_lock_status_compares_the_installed_versions(tmp_path: Path) -> None:
    lock = tmp_path / "requirements.lock"
    lock.write_text("# comment\nJax==0.10.2\nml_collections==1.1.0\n\ntorch==2.13.0+cpu  # cpu\n")
    assert parse_lock(lock.read_text()) == {"jax": "0.10.2", "ml-collections": "1.1.0", "torch": "2.13.0+cpu"}
    same = {"jax": "0.10.2", "ml-collections": "1.1.0", "torch": "2.13.0+cpu", "extra": "1"}
    assert lock_status(lock, same) == {"file": "requirements.lock", "locked": True, "differs": [], "n_differs": 0}
    other = {**same, "jax": "0.11.0"}
    del other["torch"]
    status = lock_status(lock, other)
    assert status["locked"] is False and status["differs"] == [
        "jax 0.11.0 (locked 0.10.2)",
        "torch missing (locked 2.13.0+cpu)",
    ]
    assert lock_status(tmp_path / "none.lock")["locked"] is None  # e.g. installed from a wheel: nothing to compare
    assert lock_differences({"a": "1"}, {"a": "1"}) == []


def _fake_python(path: Path, log: Path, drift: Path) -> Path:
    """An interpreter stand-in that logs its arguments; `-m venv DIR` makes DIR/bin/python (itself);
    `-m harness.environment` fails while the file `drift` exists (an installed version differs from the
    lock), which installing the lock removes."""
    path.write_text(
        "#!/usr/bin/env bash\n"
        f'echo "$*" >> {log}\n'
        'if [ "$1 $2" = "-m venv" ]; then mkdir -p "$3/bin"; cp "$0" "$3/bin/python"; fi\n'
        f'if [ "$*" = "-m pip install --quiet --no-deps -r requirements.lock" ]; then rm -f {drift}; fi\n'
        f'if [ "$1 $2" = "-m harness.environment" ] && [ -f {drift} ]; then exit 1; fi\n'
    )
    path.chmod(0o755)
    return path


def test_setup_installs_the_lock_once_then_only_checks(tmp_path: Path) -> None:
    """./setup.sh makes the venv, installs requirements.lock without resolving, then the editable packages,
    checks them and writes its stamp; run again it only checks (seconds), and reinstalls where the lock changed
    or an installed version no longer matches it."""
    repo = tmp_path / "repo"
    for name in ("setup.sh", "requirements.lock", "pyproject.toml", "examples/torch_gcbc/pyproject.toml"):
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, repo / name)
    log, drift = tmp_path / "calls.log", tmp_path / "drift"
    env = {**os.environ, "PYTHON": str(_fake_python(tmp_path / "python3.11", log, drift))}

    def setup() -> list[str]:
        log.write_text("")
        proc = subprocess.run(["./setup.sh"], cwd=repo, env=env, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return log.read_text().splitlines()

    first = setup()
    assert "-m venv .venv" in first
    assert "-m pip install --quiet --no-deps -r requirements.lock" in first
    assert "-m pip install --quiet --no-deps -e . -e ./examples/torch_gcbc" in first
    assert "-m pip check" in first and (repo / ".venv" / ".setup-stamp").is_file()
    assert setup() == ["-m harness.environment requirements.lock"]  # set up: only the check
    drift.touch()  # e.g. someone pip-installed another jax into the venv
    assert "-m pip install --quiet --no-deps -r requirements.lock" in setup()
    assert setup() == ["-m harness.environment requirements.lock"]
    with open(repo / "requirements.lock", "a") as f:
        f.write("# changed\n")
    changed = setup()
    assert "-m pip install --quiet --no-deps -r requirements.lock" in changed and "-m venv .venv" not in changed


def test_the_readme_commands_set_up_and_ci_runs_the_test_line() -> None:
    """The README's two top commands each set up what they need, in one line; .ci/run runs the test line."""
    block = re.search(r"```bash\n(.*?)```", (ROOT / "README.md").read_text(), re.S).group(1)
    default, tests = [line for line in block.splitlines() if line and not line.startswith("#")]
    assert default.startswith("./setup.sh && .venv/bin/harness run ") and "&& .venv/bin/harness report " in default
    assert tests == "./setup.sh && .venv/bin/python -m pytest"
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line and not line.startswith("#")]
    assert ci[-1] == tests and os.access(ROOT / ".ci" / "run", os.X_OK)
