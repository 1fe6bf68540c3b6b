"""The compiler's Python API: :func:`build` an FMU, :func:`check` a model's structure."""

from __future__ import annotations

import hashlib
import logging
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from fmus.codegen import write_sources
from fmus.description import build_description, model_description

from fmus.frontend import analyse
from fmus.package import compile_library, shipped_sources, write_fmu
from fmus.selfcheck import self_check
from fmus.source import load
from fmus.translate import translate

__all__ = ["Structure", "build", "check"]

log = logging.getLogger(__name__)


def _token(model_name: str, texts: dict[str, str], fmi_version: int) -> str:
    digest = hashlib.sha256(f"{model_name}|{fmi_version}".encode())
    for name in sorted(texts):
        digest.update(texts[name].encode())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16])) + "}"


def build(paths: list[str | Path] | str | Path, model: str, out_dir: str | Path = ".", *,
          fmi_version: int = 2, guard: bool = True) -> Path:
    """Compile a Modelica model into an FMU (Model Exchange and Co-Simulation).

    Parameters
    ----------
    paths : path or list of paths
        ``.mo`` files and/or library folders (with ``package.mo``).
    model : str
        Qualified name of the model to export.
    out_dir : path
        Folder for ``<Name>.fmu``.
    fmi_version : {2, 3}
        FMI version of the FMU.
    guard : bool
        Protect against the front end's discontinuity folding (see :mod:`fmus.frontend`);
        only tests disable it, to show the self-check refusing the result.

    Returns
    -------
    Path
        The FMU written.

    Raises
    ------
    ModelError
        The model is wrong or uses what we cannot translate (``file:line: message``);
        :class:`~fmus.errors.SelfCheckError` when the generated code fails the self-check.
    BuildError
        The C compiler failed.
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, not {fmi_version!r}")
    paths = [paths] if isinstance(paths, str | Path) else list(paths)
    started = time.perf_counter()
    sources = load(paths)
    translated = translate(analyse(sources, model, guard=guard))
    token = _token(model, sources.texts, fmi_version)
    target = Path(out_dir) / f"{translated.name}.fmu"
    with tempfile.TemporaryDirectory(prefix="fmus-") as tmp:
        folder = Path(tmp)
        c_files = write_sources(translated, token, folder)
        library = compile_library(c_files, fmi_version, folder / f"{translated.name}.so")
        points = self_check(translated, library)
        sources = shipped_sources(c_files, fmi_version)
        extra = {f"sources/{name}": text for name, text in sources.items()}
        if fmi_version == 3:
            extra["sources/buildDescription.xml"] = build_description(translated, list(sources))
        description = model_description(translated, token, fmi_version, list(sources))
        write_fmu(target, translated.name, description, library, fmi_version, extra)
    log.info("built %s (FMI %d, %d variables, self-check %d points) in %.2f s", target, fmi_version,
             len(translated.variables), points, time.perf_counter() - started)
    return target


@dataclass(frozen=True)
class Structure:
    """What :func:`check` reports about a model."""

    model: str
    equations: int
    states: tuple[str, ...]
    index: int
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    parameters: int
    linear_loops: tuple[tuple[str, ...], ...]
    nonlinear_loops: tuple[tuple[str, ...], ...]
    initial_equations: int

    def report(self) -> str:
        """Human-readable summary."""
        lines = [
            f"model {self.model}: {self.equations} equations, {len(self.states)} states, index {self.index}",
            f"  states: {', '.join(self.states) or 'none'}",
            f"  inputs: {', '.join(self.inputs) or 'none'}",
            f"  outputs: {', '.join(self.outputs) or 'none'}",
            f"  parameters: {self.parameters}; initial equations: {self.initial_equations}",
        ]
        for kind, loops in (("linear", self.linear_loops), ("nonlinear", self.nonlinear_loops)):
            for loop in loops:
                lines.append(f"  {kind} algebraic loop ({len(loop)}): {', '.join(loop)}")
        if not self.linear_loops and not self.nonlinear_loops:
            lines.append("  no algebraic loops")
        lines.append("  supported: yes (no unsupported constructs found)")
        return "\n".join(lines)


def check(paths: list[str | Path] | str | Path, model: str) -> Structure:
    """Parse, flatten, causalize and translate without compiling; report the structure.

    Raises the same :class:`ModelError` as :func:`build` for unsupported constructs.
    """
    paths = [paths] if isinstance(paths, str | Path) else list(paths)
    fe = analyse(load(paths), model)
    translated = translate(fe)
    loops = [tuple(b.solved) for b in fe.system.blocks if b.assignment is None]
    nonlinear = set(translated.z_names)
    return Structure(
        model=model, equations=len(fe.flat.equations), states=tuple(fe.system.states), index=fe.system.index,
        inputs=tuple(v.name for v in translated.variables if v.causality == "input"),
        outputs=tuple(v.name for v in translated.variables if v.causality == "output"),
        parameters=translated.sizes["p"],
        linear_loops=tuple(lp for lp in loops if not nonlinear & set(lp)),
        nonlinear_loops=tuple(lp for lp in loops if nonlinear & set(lp)),
        initial_equations=len(fe.system.initial_equations),
    )


