"""System Structure Packages (SSP 1.0): a ``.ssp`` as a scenario, and a scenario as a ``.ssp``.

Import (:func:`load_ssp`, also ``python -m cosim run system.ssp``, :mod:`cosim.ssp.read`): the
package's ``SystemStructure.ssd`` and the ``.ssv``/``.ssm``/``.ssb`` files it references are
validated against the SSP 1.0 schemas fmpy bundles, and the system is flattened into one
scenario of FMU slaves: nested systems (a slave is named by its path, ``"plant/motor"``),
connections through system connectors and signal dictionaries (their linear transformations
composed), parameter bindings (inline or ``.ssv``; with parameter mappings, inline or ``.ssm``;
a binding's ``prefix``) and unit conversions between connectors. A mistake is reported with its
``file:line`` inside the package.

Export (:func:`save_ssp`, ``python -m cosim export scenario.toml --out system.ssp``,
:mod:`cosim.ssp.write`): FMU slaves as components (slaves named by a path become nested
systems again), their parameters as ``.ssv`` parameter sets; what the SSD cannot hold (the
communication step, interfaces, solvers, outputs, events, seed) travels in an annotation of
type ``org.gyrocosim.scenario``.
"""

from cosim.ssp.read import load_ssp
from cosim.ssp.write import save_ssp

__all__ = ["load_ssp", "save_ssp"]
