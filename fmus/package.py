"""Compile the C sources and zip the FMU (atomically: no partial ``.fmu`` is ever left)."""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import subprocess
import tempfile
import zipfile
from pathlib import Path

import fmpy

from fmus.errors import BuildError

__all__ = ["RUNTIME", "compile_library", "platform_folder", "write_fmu"]

RUNTIME = Path(__file__).parent / "runtime"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
# Hidden visibility + -Bsymbolic: only the FMI functions are exported, so several of our FMUs
# loaded in one process never bind to each other's MODEL table or CasADi functions.
# -ftree-vectorize with the dynamic cost model: the solver's loops over the states (the
# Dormand-Prince stages) run two doubles at a time, each element still by the same IEEE
# operations in the same order (no reassociation without -ffast-math), so the results are unchanged.
_CFLAGS = ["-fPIC", "-O2", "-ftree-vectorize", "-fvect-cost-model=dynamic", "-std=gnu99",
           "-fvisibility=hidden", "-Wall", "-Wno-unused-variable", "-Wno-unused-function"]
_LDFLAGS = ["-shared", "-Wl,-Bsymbolic"]
# The runtime is the same for every model (it reaches the generated code through model_api.h):
# compiled once per content and compiler, and kept here, it is most of what a build used to spend in gcc.
CACHE = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gyrocosim" / "runtime"


def platform_folder(fmi_version: int) -> str:
    """``binaries/`` sub-folder for this machine (FMI 2 and FMI 3 spell it differently)."""
    machine = platform.machine().lower()
    system = platform.system().lower()
    if fmi_version == 2:
        return f"{system}{64 if machine in ('x86_64', 'amd64', 'aarch64', 'arm64') else 32}"
    arch = {"amd64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
    return f"{arch}-{system}"


def _gcc(command: list[str]) -> None:
    try:
        done = subprocess.run(command, capture_output=True, text=True, check=False)
    except FileNotFoundError:
        raise BuildError("gcc not found: a C compiler is needed to build FMUs") from None
    if done.returncode != 0:
        raise BuildError(f"C compilation failed:\n{done.stderr[-4000:]}")


@functools.cache
def _compiler() -> str:
    """What identifies the compiler in the runtime's cache key (version and target)."""
    try:
        return subprocess.run(["gcc", "-dumpfullversion", "-dumpmachine"], capture_output=True, text=True,
                              check=False).stdout
    except FileNotFoundError:
        raise BuildError("gcc not found: a C compiler is needed to build FMUs") from None


def _runtime_objects(fmi_version: int, scratch: Path) -> list[Path]:
    """Object files of the shared runtime for this FMI version, from the cache or compiled into it.

    The key hashes every file the objects depend on, the flags and the compiler, so an edited
    runtime or another gcc never reuses a stale object. Written under a temporary name and renamed,
    so concurrent builds (sweep workers) never read half an object. Where the cache cannot be
    written, the objects are compiled into ``scratch``.
    """
    inputs = [RUNTIME / "runtime.h", RUNTIME / "model_api.h", *sorted(FMI_HEADERS.glob(f"fmi{fmi_version}*.h"))]
    digest = hashlib.sha256(" ".join(_CFLAGS).encode() + _compiler().encode())
    for path in inputs:
        digest.update(path.read_bytes())
    objects = []
    for source in (RUNTIME / "runtime.c", RUNTIME / f"fmi{fmi_version}.c"):
        key = digest.copy()
        key.update(source.read_bytes())
        name = f"{source.stem}-{key.hexdigest()[:20]}.o"
        for folder in (CACHE, scratch):
            target = folder / name
            if target.exists():
                break
            try:
                folder.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}-")
                os.close(fd)
            except OSError:
                continue
            try:
                _gcc(["gcc", "-c", *_CFLAGS, f"-I{RUNTIME}", f"-I{FMI_HEADERS}", str(source), "-o", tmp])
                os.replace(tmp, target)
            finally:
                Path(tmp).unlink(missing_ok=True)
            break
        objects.append(target)
    return objects


def compile_library(sources: list[Path], fmi_version: int, out: Path) -> Path:
    """gcc the generated sources and link them with the shared runtime into ``out`` (a shared library)."""
    runtime = _runtime_objects(fmi_version, out.parent)
    _gcc(["gcc", *_LDFLAGS, *_CFLAGS, f"-I{RUNTIME}", f"-I{FMI_HEADERS}", f"-I{sources[0].parent}",
          *map(str, sources + runtime), "-o", str(out), "-lm"])
    return out


def shipped_sources(generated: list[Path], fmi_version: int) -> dict[str, str]:
    """Name → text of the C sources an importer needs to rebuild the FMU for its platform.

    The shared runtime, the FMI layer of this version, the generated files and the FMI
    headers (so ``sources/`` compiles on its own); ``.c`` files first, as they are listed.
    """
    headers = [RUNTIME / "runtime.h", RUNTIME / "model_api.h", *sorted(FMI_HEADERS.glob(f"fmi{fmi_version}*.h"))]
    files = [RUNTIME / "runtime.c", RUNTIME / f"fmi{fmi_version}.c", *generated,
             *(p.with_suffix(".h") for p in generated if p.with_suffix(".h").exists()), *headers]
    return {p.name: p.read_text() for p in files}


def write_fmu(target: Path, model_identifier: str, description: str, library: Path, fmi_version: int,
              extra: dict[str, str] | None = None) -> Path:
    """Zip ``modelDescription.xml``, the binary and extra text files into ``target``.

    The archive is written next to the target and renamed over it, so a failure leaves
    either the previous FMU or none, never a truncated one.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    suffix = ".dll" if platform.system() == "Windows" else ".dylib" if platform.system() == "Darwin" else ".so"
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}-", suffix=".fmu.part")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", description)
            archive.write(library, f"binaries/{platform_folder(fmi_version)}/{model_identifier}{suffix}")
            for name, text in (extra or {}).items():
                archive.writestr(name, text)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
