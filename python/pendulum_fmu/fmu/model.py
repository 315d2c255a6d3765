"""An FMU archive, unpacked once, and its modelDescription.xml (fmpy's
read_model_description): value references, types, units, start values and the parameters by
name.  Nothing about the pendulum is written here: it is all read from the model description.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from fmpy import extract, read_model_description

if TYPE_CHECKING:
    from pendulum_fmu.fmu.instance import Instance

CO_SIMULATION, MODEL_EXCHANGE = "CoSimulation", "ModelExchange"


class Model:
    """An FMU archive and its model description.

    path: the .fmu (extracted into a temporary folder, removed by cleanup()); or unzipdir:
    an already extracted FMU (left in place).  extract=False reads only the model
    description (no instances can be made)."""

    def __init__(self, path=None, unzipdir=None, extract_archive: bool = True):
        self.path = Path(path) if path else None
        self._own_dir = unzipdir is None and extract_archive
        if unzipdir is not None:
            self.unzipdir = Path(unzipdir)
        elif extract_archive:
            self.unzipdir = Path(extract(str(self.path)))
        else:
            self.unzipdir = None
        self.md = read_model_description(str(self.unzipdir or self.path))
        self.guid = self.md.guid
        self.vars = {v.name: v for v in self.md.modelVariables}
        exp = self.md.defaultExperiment
        self.default_tolerance = float(exp.tolerance) if exp and exp.tolerance else None

    @property
    def identifier(self) -> str:
        """The Co-Simulation model identifier."""
        return self.identifier_of(CO_SIMULATION)

    def identifier_of(self, interface: str) -> str:
        kind = self.md.coSimulation if interface == CO_SIMULATION else self.md.modelExchange
        if kind is None:
            raise ValueError(f"{self.md.modelName} does not offer {interface}")
        return kind.modelIdentifier

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def type(self, name: str) -> str:
        """Real, Integer (also for an Enumeration), Boolean or String."""
        t = self.vars[name].type
        return "Integer" if t == "Enumeration" else t

    def unit(self, name: str) -> str | None:
        v = self.vars[name]
        return v.unit or getattr(v.declaredType, "unit", None)

    def start(self, name: str):
        """The start value as a number (None where the variable has none)."""
        v = self.vars[name]
        if v.start is None:
            return None
        if v.type == "Real":
            return float(v.start)
        if v.type in ("Integer", "Enumeration"):
            return int(v.start)
        if v.type == "Boolean":
            return 1 if str(v.start).lower() in ("true", "1") else 0
        return v.start

    def names(self, causality: str) -> list[str]:
        """The variables of one causality (parameter, input, output, ...), in XML order."""
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    @property
    def state_names(self) -> list[str]:
        """The continuous states, in the order of <Derivatives>."""
        return [u.variable.derivative.name for u in self.md.derivatives]

    @property
    def derivative_names(self) -> list[str]:
        return [u.variable.name for u in self.md.derivatives]

    def instance(self, **kw) -> Instance:
        from pendulum_fmu.fmu.instance import Instance

        return Instance(self, **kw)

    def cleanup(self):
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.cleanup()
