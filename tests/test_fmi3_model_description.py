"""The FMI 3.0 modelDescription.xml of both models, as their describe examples write it
(`describe-inverted-pendulum xml3 <date>`, `describe-state-feedback xml3 <date>`), checked
against the standard with the tools that can be had here, and against the FMI 2.0
description written from the same declarations.

* The XSD of FMI 3.0 that fmpy 0.3.32 ships (fmpy/schema/fmi3), with lxml.
* fmpy.model_description.read_model_description with every validation it has (schema,
  variable names, causality/variability/initial, start values, units, ModelStructure), and
  fmpy.validation.validate_fmu on an archive that holds only the XML: no problem.
* fmu_manipulation_toolbox 2.0 (`fmutool -check`): "compliant with FMI-3.0", no semantic
  error.  Each of the two checkers has a negative control: a broken copy is caught.
* Rules of FMI 3.0.2 section 2.4 that neither tool checks, computed here from the parsed
  XML: every state derivative listed as ContinuousStateDerivative; event indicators are
  continuous Float64 locals or outputs and never initial unknowns; every dependency is a
  known of its list (inputs, states, parameters, the independent variable at communication
  points and in event mode; inputs, exact variables and the independent variable in
  Initialization Mode); no parameter is marked intermediateUpdate; capability flags that
  need each other.
* The same interface as FMI 2.0: every FMI 2.0 variable with its value reference, causality,
  variability, start value, unit and display unit, bounds, derivative and enumeration type;
  the FMI 3.0 units are read through the variable's declared Float64Type (the FMI 3.0
  writer puts them there, none on the variable: fmi-sim 0.7.0 reads no other; fmpy 0.3.32
  keeps `variable.unit` None then and only links `variable.declaredType`); the FMI 2.0
  dependencies kept; beyond them only event indicators and, among the dependencies, tunable
  parameters (knowns in FMI 3.0 only).
* The instantiationToken: a {uuid} of version 5, independent of the generation date,
  different from the model's FMI 2.0 GUID.

The describe examples are run through cargo (the dev profile, as build-fmu runs them).
"""

from __future__ import annotations

import functools
import os
import re
import subprocess
import sys
import uuid
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy import read_model_description
from fmpy.model_description import ValidationError
from fmpy.validation import validate_fmu
from lxml import etree

from pendulum_fmu import paths

# model: its cargo package (whose example describe-<package> prints its model description)
MODELS = {
    "InvertedPendulum": "inverted-pendulum",
    "StateFeedback": "state-feedback",
}
DATE = "2026-01-01T00:00:00Z"
FMI2_TO_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Enumeration"}


@functools.cache
def describe(model: str, command: str, date: str = DATE) -> str:
    """What `<describe example> <command> <date>` prints."""
    package = MODELS[model]
    cargo = os.environ.get("CARGO", "cargo")
    run = subprocess.run(
        [cargo, "run", "--quiet", "-p", package, "--example", f"describe-{package}"]
        + ["--", command, date],
        cwd=paths.REPO,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert run.returncode == 0, run.stderr
    return run.stdout


def written(tmp_path: Path, text: str, name: str = "modelDescription.xml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def archive(tmp_path: Path, text: str, name: str = "Only.fmu") -> Path:
    """An FMU archive that holds only the model description."""
    path = tmp_path / name
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", text)
    return path


def parsed(model: str, tmp_path: Path, command: str = "xml3"):
    path = written(tmp_path, describe(model, command), f"{model}-{command}.xml")
    return read_model_description(str(path), validate=False)


def unit_of(v, field: str = "unit") -> str | None:
    """A variable's `unit` or `displayUnit`: its own, else its declared type's (FMI 3.0.2
    section 2.4.4: a variable inherits them; fmpy 0.3.32 does not resolve this itself)."""
    own = getattr(v, field)
    if own is None and v.declaredType is not None:
        return getattr(v.declaredType, field)
    return own


def fmutool_check(fmu: Path) -> tuple[int, str]:
    run = subprocess.run(
        [sys.executable, "-m", "fmu_manipulation_toolbox", "-input", str(fmu), "-check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return run.returncode, run.stdout + run.stderr


models = pytest.mark.parametrize("model", list(MODELS))


# ---- the checkers ----------------------------------------------------------------------


@models
def test_the_fmi3_schema_accepts_it(model):
    schema_file = Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
    schema = etree.XMLSchema(file=str(schema_file))
    doc = etree.fromstring(describe(model, "xml3").encode())
    assert schema.validate(doc), [str(e) for e in schema.error_log]
    assert doc.get("fmiVersion") == "3.0"


@models
def test_fmpy_validates_it(model, tmp_path):
    path = written(tmp_path, describe(model, "xml3"))
    md = read_model_description(
        str(path), validate=True, validate_variable_names=True, validate_model_structure=True
    )
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None
    assert (md.modelExchange is not None) == (model == "InvertedPendulum")
    assert validate_fmu(str(archive(tmp_path, describe(model, "xml3")))) == []


def test_fmpy_catches_a_broken_copy(tmp_path):
    """Negative control: one <Output> left out."""
    text = re.sub(r"\n\s*<Output [^>]*/>", "", describe("StateFeedback", "xml3"), count=1)
    assert validate_fmu(str(archive(tmp_path, text)))
    with pytest.raises(ValidationError):
        read_model_description(
            str(written(tmp_path, text)), validate=True, validate_model_structure=True
        )


@models
def test_fmutool_finds_it_compliant(model, tmp_path):
    rc, out = fmutool_check(archive(tmp_path, describe(model, "xml3")))
    assert rc == 0, out
    assert "This FMU seems to be compliant with FMI-3.0." in out, out
    assert "No semantic error against the FMI-3 standard." in out, out


def test_fmutool_catches_a_broken_copy(tmp_path):
    """Negative control: two variables with one value reference."""
    text = describe("StateFeedback", "xml3").replace('valueReference="2"', 'valueReference="1"', 1)
    rc, out = fmutool_check(archive(tmp_path, text))
    assert "valueReference 1 is used by" in out, out


# ---- the rules the checkers leave out (FMI 3.0.2 section 2.4) ------------------------------


def states_of(md) -> set:
    return {v.derivative for v in md.modelVariables if v.derivative is not None}


@models
def test_every_state_derivative_is_listed(model, tmp_path):
    md = parsed(model, tmp_path)
    listed = [u.variable for u in md.derivatives]
    assert len(listed) == len(set(listed))
    assert set(listed) == {v for v in md.modelVariables if v.derivative is not None}
    assert md.numberOfContinuousStates == len(states_of(md))


@models
def test_event_indicators_are_continuous_float64_and_no_initial_unknowns(model, tmp_path):
    md = parsed(model, tmp_path)
    initial = {u.variable for u in md.initialUnknowns}
    for u in md.eventIndicators:
        v = u.variable
        assert (v.type, v.variability) == ("Float64", "continuous"), v.name
        assert v.causality in {"local", "output"}, v.name
        assert v not in initial, v.name
    expected = 1 if model == "InvertedPendulum" else 0
    assert md.numberOfEventIndicators == expected


def test_the_pendulum_bound_is_its_event_indicator(tmp_path):
    md = parsed("InvertedPendulum", tmp_path)
    (u,) = md.eventIndicators
    v = u.variable
    assert v.name == "phiMargin"
    assert (v.causality, v.initial, v.start) == ("local", "calculated", None)
    assert unit_of(v) == "rad"
    # After every variable FMI 2.0 has, depending on theta only.
    assert v.valueReference == max(x.valueReference for x in md.modelVariables)
    assert [d.name for d in u.dependencies] == ["theta"]


@models
def test_dependencies_are_knowns_of_their_list(model, tmp_path):
    md = parsed(model, tmp_path)
    states = states_of(md)

    def known_at_runtime(k):  # Event Mode, Continuous-Time Mode, communication points
        return k.causality in {"input", "parameter", "independent"} or k in states

    def known_initially(k):  # Initialization Mode
        return k.causality in {"input", "independent"} or k.initial == "exact"

    for lists, known in [
        ((md.outputs, md.derivatives, md.eventIndicators), known_at_runtime),
        ((md.initialUnknowns,), known_initially),
    ]:
        for unknowns in lists:
            for u in unknowns:
                for k in u.dependencies or []:
                    assert known(k), f"{u.variable.name} depends on {k.name}"


@models
def test_no_parameter_is_marked_intermediate_update(model):
    doc = etree.fromstring(describe(model, "xml3").encode())
    marked = doc.findall("ModelVariables/*[@intermediateUpdate='true']")
    assert marked, "the outputs can be read in the intermediate update"
    assert all(e.get("causality") not in {"parameter", "structuralParameter"} for e in marked)


@models
def test_capability_flags_that_need_each_other(model, tmp_path):
    md = parsed(model, tmp_path)
    for interface in (md.coSimulation, md.modelExchange):
        if interface is not None:
            assert interface.canGetAndSetFMUstate or not interface.canSerializeFMUstate
    cs = md.coSimulation
    assert cs.providesIntermediateUpdate or not cs.canReturnEarlyAfterIntermediateUpdate


# ---- the same declarations as FMI 2.0 ------------------------------------------------------


@models
def test_the_interface_is_the_fmi2_one(model, tmp_path):
    md2 = parsed(model, tmp_path, "xml")
    md3 = parsed(model, tmp_path)
    by_name = {v.name: v for v in md3.modelVariables}
    for v2 in md2.modelVariables:
        v3 = by_name[v2.name]
        assert v3.type == FMI2_TO_FMI3_TYPE[v2.type], v2.name
        for field in ["valueReference", "causality", "variability"]:
            assert getattr(v3, field) == getattr(v2, field), (v2.name, field)
        for field in ["unit", "displayUnit"]:
            assert unit_of(v3, field) == getattr(v2, field), (v2.name, field)
            assert getattr(v3, field) is None, (v2.name, field, "only on the declared type")
        if v2.unit is not None:
            assert v3.declaredType.type == "Float64", v2.name
        if v2.causality != "input":  # FMI 3.0 makes an input initial="exact"
            assert v3.initial == v2.initial, v2.name
        for field in ["start", "min", "max"]:
            a, b = getattr(v2, field), getattr(v3, field)
            assert (a is None) == (b is None), (v2.name, field)
            if a is not None:
                assert float(a) == float(b), (v2.name, field)
        d2, d3 = v2.derivative, v3.derivative
        assert (d2 and d2.name) == (d3 and d3.name), v2.name
        if v2.declaredType is not None:
            t2, t3 = v2.declaredType, v3.declaredType
            assert t3.name == t2.name
            assert [(i.name, int(i.value)) for i in t3.items] == [
                (i.name, int(i.value)) for i in t2.items
            ]
    extra = {v.name for v in md3.modelVariables} - {v.name for v in md2.modelVariables}
    assert extra == {u.variable.name for u in md3.eventIndicators}


@models
def test_the_fmi2_dependencies_are_kept(model, tmp_path):
    md2 = parsed(model, tmp_path, "xml")
    md3 = parsed(model, tmp_path)
    for l2, l3 in [(md2.outputs, md3.outputs), (md2.derivatives, md3.derivatives)]:
        assert [u.variable.name for u in l2] == [u.variable.name for u in l3]
        for u2, u3 in zip(l2, l3):
            assert (u2.dependencies is None) == (u3.dependencies is None)
            if u2.dependencies is None:
                continue
            names2 = {k.name for k in u2.dependencies}
            names3 = {k.name for k in u3.dependencies}
            assert names2 <= names3, u2.variable.name
            for k in u3.dependencies:
                if k.name not in names2:
                    assert (k.causality, k.variability) == ("parameter", "tunable"), k.name


# ---- the instantiation token ---------------------------------------------------------------


@models
def test_the_token_is_a_uuid_of_the_interface_not_the_guid(model, tmp_path):
    token = parsed(model, tmp_path).guid
    assert re.fullmatch(r"\{[0-9a-f]{8}(-[0-9a-f]{4}){3}-[0-9a-f]{12}\}", token), token
    assert uuid.UUID(token[1:-1]).version == 5
    later = written(tmp_path, describe(model, "xml3", "2027-06-30T12:00:00Z"), "later.xml")
    assert read_model_description(str(later), validate=False).guid == token, "not the date"
    assert parsed(model, tmp_path, "xml").guid != token
