"""What SSP import and export share: namespaces, the package reader with ``file:line`` errors,
units and typed values."""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

from cosim.errors import ScenarioError

NS = {"ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
      "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary"}
SSD = "SystemStructure.ssd"
ANNOTATION = "org.gyrocosim.scenario"
SCENARIO_ELEMENT = "urn:gyrocosim:scenario"   # the annotation's element: the JSON of what the SSD cannot hold
FMU_TYPE = "application/x-fmu-sharedlibrary"
#: SSP connector and parameter types
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
_SCHEMA = {"ssd": "SystemStructureDescription.xsd", "ssv": "SystemStructureParameterValues.xsd",
           "ssm": "SystemStructureParameterMapping.xsd", "ssb": "SystemStructureSignalDictionary.xsd"}
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def q(prefix: str, tag: str) -> str:
    """Clark notation ``{namespace}tag`` of ``prefix:tag``."""
    return f"{{{NS[prefix]}}}{tag}"


class Package:
    """An opened ``.ssp``: its members parsed with line numbers and validated.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise ScenarioError(f"SSP file not found: {self.path}")
        try:
            with zipfile.ZipFile(self.path) as z:
                self.members = set(z.namelist())
        except (zipfile.BadZipFile, OSError) as exc:
            raise ScenarioError(f"not a System Structure Package: {exc}", str(self.path)) from None
        if SSD not in self.members:
            raise ScenarioError(f"not a System Structure Package: it has no {SSD}", str(self.path))

    def where(self, member: str, element: Any = None) -> str:
        """``system.ssp:member:line`` of an element (or of the member)."""
        line = getattr(element, "sourceline", None)
        return f"{self.path}:{member}" + (f":{line}" if line else "")

    def parse(self, member: str, kind: str, element: Any = None, at: str | None = None):
        """Parse and validate a member of kind ``"ssd"``, ``"ssv"``, ``"ssm"`` or ``"ssb"``.

        ``element``/``at`` locate the reference to the member for the error when it is missing.
        """
        from lxml import etree

        member = member.removeprefix("./")
        if member not in self.members:
            raise ScenarioError(f"{member} is referenced but not in the package", self.where(at or SSD, element))
        with zipfile.ZipFile(self.path) as z:
            data = z.read(member)
        try:
            root = etree.fromstring(data, etree.XMLParser(remove_blank_text=False))
        except etree.XMLSyntaxError as exc:
            raise ScenarioError(f"malformed XML: {exc.msg}", f"{self.path}:{member}:{exc.lineno}") from None
        schema = _schema(kind)
        if not schema.validate(root):
            err = schema.error_log.last_error
            raise ScenarioError(f"not valid SSP 1.0: {_schema_message(err.message)}", f"{self.path}:{member}:{err.line}")
        return root


_SCHEMAS: dict[str, Any] = {}


def _schema(kind: str):
    from lxml import etree
    import fmpy

    if kind not in _SCHEMAS:
        _SCHEMAS[kind] = etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "ssp" / "schema" / _SCHEMA[kind]))
    return _SCHEMAS[kind]


def _schema_message(message: str) -> str:
    for prefix, ns in NS.items():
        message = message.replace(f"{{{ns}}}", f"{prefix}:")
    return message


class Units:
    """Unit definitions (``ssc:Units``): SI value = ``factor * value + offset`` per unit."""

    def __init__(self) -> None:
        self.defs: dict[str, tuple[tuple[int, ...], float, float]] = {}

    def read(self, parent: Any) -> None:
        """Add the ``ssc:Unit`` children of the ``Units`` element under ``parent``."""
        for unit in parent.iterfind("ssd:Units/ssc:Unit", NS) if parent.tag == q("ssd", "SystemStructureDescription") \
                else parent.iterfind("*/ssc:Unit", NS):
            base = unit.find("ssc:BaseUnit", NS)
            dims = tuple(int(base.get(k, 0)) for k in _BASE)
            self.defs[unit.get("name")] = (dims, float(base.get("factor", 1.0)), float(base.get("offset", 0.0)))

    def conversion(self, source: str, target: str) -> tuple[float, float] | None:
        """``(gain, offset)`` taking a value in ``source`` to ``target``; None when the units are
        not both defined or not of one dimension."""
        a, b = self.defs.get(source), self.defs.get(target)
        if a is None or b is None or a[0] != b[0]:
            return None
        return a[1] / b[1], (a[2] - b[2]) / b[1]


def typed_value(element: Any) -> Any:
    """The value of an ``ssv:Real``/``Integer``/... element as a Python value of its type."""
    kind = element.tag.rsplit("}", 1)[-1]
    v = element.get("value")
    if kind == "Real":
        return float(v)
    if kind == "Integer":
        return int(v)
    if kind == "Boolean":
        return v in ("true", "1")
    if kind == "Binary":
        return bytes.fromhex(v)
    return v   # String; Enumeration by item name


def value_text(value: Any) -> str:
    """A Python value as the ``value`` attribute of an ``ssv`` parameter."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, bytes):
        return value.hex()
    return str(value)


def ssp_type(var: Any) -> str:
    """The SSP type of a :class:`cosim.variables.Variable`."""
    if var.declared_type == "Enumeration":
        return "Enumeration"
    return var.type if var.type in TYPES else "Real"
