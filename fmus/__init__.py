"""Modelica → FMU compiler: ``modelica`` front end, CasADi code generation, our FMI runtime.

>>> from fmus import build
>>> build(["modelica/StabilizedPlatform"], "StabilizedPlatform.Systems.PitchAxis", "fmus/build")  # doctest: +SKIP
"""

from fmus.api import Structure, build, check
from fmus.errors import BuildError, ModelError, SelfCheckError

__all__ = ["BuildError", "ModelError", "SelfCheckError", "Structure", "build", "check"]
