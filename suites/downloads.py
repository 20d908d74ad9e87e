"""Downloads the suites share: a quick reachability check that makes an offline fetch fail at once, and
Minari's datasets (antmaze's and kitchen's D4RL data)."""

from __future__ import annotations

import os
import socket
import threading
import urllib.parse
from pathlib import Path

from harness.errors import DatasetError


def _probe(host: str, port: int, timeout: float) -> bool:
    """True if a TCP connection to host:port opens within `timeout` s (DNS included, bounded by a thread)."""
    result: list[bool] = []

    def connect() -> None:
        try:
            with socket.create_connection((host, port), timeout=timeout):
                result.append(True)
        except OSError:
            result.append(False)

    worker = threading.Thread(target=connect, daemon=True)
    worker.start()
    worker.join(timeout + 0.5)
    return bool(result and result[0])


def require_network(url: str, instructions: str, timeout: float = 3.0) -> None:
    """Raise a one-line DatasetError within ~timeout s if `url`'s host (or the HTTPS proxy) is unreachable.

    Download clients retry for tens of seconds when offline (huggingface_hub: 5 retries with backoff);
    probing first makes an offline `harness data fetch` fail at once with what to do instead.
    """
    target = urllib.parse.urlsplit(url)
    proxy = os.environ.get("HTTPS_PROXY") or os.environ.get("https_proxy")
    host, port = target.hostname or "", target.port or 443
    if proxy:
        parsed = urllib.parse.urlsplit(proxy if "://" in proxy else f"http://{proxy}")
        host, port = parsed.hostname or host, parsed.port or 80
    if not _probe(host, port, timeout):
        raise DatasetError(f"cannot reach {host}:{port} (no network?); {instructions}")


def minari_location() -> Path:
    return Path(os.environ.get("MINARI_DATASETS_PATH", Path.home() / ".minari" / "datasets")).expanduser()


def minari_remote_url() -> str:
    remote = os.environ.get("MINARI_REMOTE", "hf://farama-minari")
    return "https://storage.googleapis.com" if remote.startswith("gcp://") else "https://huggingface.co"


def fetch_minari(dataset_id: str) -> Path:
    """`minari.download_dataset`, failing within seconds (one DatasetError line) when offline."""
    where = minari_location() / dataset_id
    if (where / "data" / "metadata.json").is_file():
        return where  # already here: nothing to download
    instructions = (
        f"on a machine with network run `minari download {dataset_id}` and copy the folder "
        f"{dataset_id} to {where} (the folder MINARI_DATASETS_PATH points at)"
    )
    require_network(minari_remote_url(), instructions)
    import minari

    try:
        minari.download_dataset(dataset_id)
    except Exception as exc:  # network/remote errors of minari/huggingface_hub: one line, with the fallback
        message = " ".join(str(exc).split())[:200]
        raise DatasetError(
            f"downloading {dataset_id} failed ({type(exc).__name__}: {message}); {instructions}"
        ) from exc
    return where
