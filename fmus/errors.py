"""Errors of the Modelica → FMU compiler.

A :class:`ModelError` is the modeller's mistake or a construct we refuse; it always knows
where (file and line) and prints as ``file:line: message``, the form editors jump to.
A :class:`BuildError` is the toolchain failing (gcc, a failed self-check of generated code).
"""

from __future__ import annotations

__all__ = ["BuildError", "ModelError", "SelfCheckError"]


class ModelError(ValueError):
    """A problem in the Modelica source, located at ``file:line``.

    Parameters
    ----------
    message : str
        What is wrong, in one sentence.
    file : str
        Source file the problem is in.
    line : int, optional
        One-based line; 0 when only the file is known.
    """

    def __init__(self, message: str, file: str, line: int = 0) -> None:
        self.message, self.file, self.line = message, file, line
        super().__init__(str(self))

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.message}" if self.line else f"{self.file}: {self.message}"


class SelfCheckError(ModelError):
    """The generated code does not satisfy a flat equation: the build is refused."""


class BuildError(RuntimeError):
    """The toolchain failed after the model was accepted (C compiler, packaging)."""
