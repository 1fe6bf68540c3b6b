"""Content hashes, and the files a sweep ships to workers that share no file system with it.

The client reads the scenario file and every FMU it names, and registers them with the cluster
as a worker plugin: each worker (also one that joins or restarts later) writes them into its
cache folder under their SHA-256, once, so a second sweep of the same FMUs ships nothing new to
disk. Runs then open the cached copies, never the client's paths.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["sha256", "source_hash", "project_hash", "cache_dir", "cached_path", "ShipFiles"]

ROOT = Path(__file__).resolve().parents[2]
# What a study function or a block may run besides its own module: our packages' code, the C of
# compiled block steps, the scenarios, and the built FMUs (which stand for the Modelica sources).
PROJECT_FILES = ("cosim/**/*.py", "cosim/**/*.c", "estimator/**/*.py", "experiments/**/*.py", "experiments/**/*.c",
                 "experiments/**/*.toml", "fmus/build/*.fmu")


def sha256(data: bytes | str) -> str:
    """Hex SHA-256 of bytes (or of a string's UTF-8)."""
    return hashlib.sha256(data.encode() if isinstance(data, str) else data).hexdigest()


def source_hash(modules: Iterable[str]) -> str:
    """Hash of the source files of Python modules (blocks, study functions): editing one re-runs its rows."""
    import importlib

    h = hashlib.sha256()
    for name in sorted(set(modules)):
        module = importlib.import_module(name)
        try:
            h.update(Path(inspect.getsourcefile(module)).read_bytes())
        except (TypeError, OSError):  # a built-in or compiled module: its name stands for it
            h.update(name.encode())
    return h.hexdigest()


def project_hash(root: Path = ROOT, patterns: Iterable[str] = PROJECT_FILES) -> str:
    """Hash of the project files a run may depend on beyond its own module (:data:`PROJECT_FILES`).

    A study function imports the estimators, the master and the FMUs; hashing only its own module
    would keep the rows of an older FMU or filter. Outputs (``experiments/out``) are not inputs.
    """
    h = hashlib.sha256()
    files = {f for pattern in patterns for f in root.glob(pattern) if "out" not in f.relative_to(root).parts[:2]}
    for f in sorted(files):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def cache_dir() -> Path:
    """Where a worker keeps shipped files: ``$GYROCOSIM_SWEEP_CACHE``, else ``<tmp>/gyrocosim-sweep-cache``."""
    return Path(os.environ.get("GYROCOSIM_SWEEP_CACHE") or Path(tempfile.gettempdir()) / "gyrocosim-sweep-cache")


def cached_path(digest: str, suffix: str) -> str:
    """Path of a shipped file on this worker."""
    return str(cache_dir() / f"{digest}{suffix}")


class ShipFiles(WorkerPlugin):
    """Worker plugin that writes ``{digest: (suffix, bytes)}`` into the worker's cache.

    Parameters
    ----------
    files : mapping
        Content by SHA-256; the suffix keeps ``.fmu`` / ``.toml`` recognizable.
    """

    def __init__(self, files: Mapping[str, tuple[str, bytes]]) -> None:
        self.files = dict(files)

    def setup(self, worker=None) -> None:
        folder = cache_dir()
        folder.mkdir(parents=True, exist_ok=True)
        for digest, (suffix, data) in self.files.items():
            path = Path(cached_path(digest, suffix))
            if path.is_file() and sha256(path.read_bytes()) == digest:
                continue
            # write aside and rename: a run never opens a half-written FMU, and two workers on one
            # host may write the same file at once
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{digest[:12]}", suffix=suffix)
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(tmp, path)
