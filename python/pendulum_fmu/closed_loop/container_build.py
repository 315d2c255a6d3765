"""The container FMU of the closed loop, ClosedLoopContainer.fmu, built from the two FMUs
with fmpy.container_fmu (the master that runs it: pendulum_fmu.closed_loop.container)."""

from __future__ import annotations

import shutil
import tempfile
import uuid
from pathlib import Path

from pendulum_fmu import master, paths
from pendulum_fmu.closed_loop.experiment import Experiment
from pendulum_fmu.experiments import THETA0


def build_container(out: Path, exp: Experiment) -> Path:
    """ClosedLoopContainer.fmu from the two FMUs with fmpy.container_fmu (fmpy 0.3.32).

    Outer interface: input r, parameter theta0 (-> pendulum.theta), outputs x, phi, F;
    the fixed internal step is exp.h.  fmax/phi_max and the (Real) parameters given become
    outer parameters of the same names, mapped to the inner FMUs'.  Two workarounds for
    fmpy 0.3.32: the connections' variables are typed "Float64" (fmpy copies "Real" into
    container.json, which the container binary refuses at instantiation), and the outer
    model description lists Outputs and InitialUnknowns (validate_fmu needs them).  And keep
    variableMappings in the order of modelVariables (see below)."""
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Configuration

    pend = _component("pendulum", paths.pendulum_fmu())
    ctrl = _component("controller", paths.controller_fmu())
    P, C = _variables(pend), _variables(ctrl)
    r = _outer("r", "input", 0.0)
    params = _outer_parameters(exp, pend, ctrl)
    outs = {n: _outer(n, "output", initial="calculated") for n in ("x", "phi", "F")}
    variables = [_outer("time", "independent"), r, *(p[0] for p in params.values())]
    md = _outer_description(exp.h, [*variables, *outs.values()], list(outs.values()))
    # fmpy 0.3.32 writes container.json's variables in the order of this dict but numbers
    # the outer value references in the order of modelVariables: keep the two orders equal
    # (otherwise e.g. the output F reads the pendulum's theta).
    mappings = {r: [(ctrl, C["r"])]}
    for var, comp, inner in params.values():
        mappings[var] = [(comp, inner)]
    mappings.update(
        {outs["x"]: [(pend, P["x"])], outs["phi"]: [(pend, P["phi"])], outs["F"]: [(ctrl, C["F"])]}
    )
    assert list(mappings) == md.modelVariables[1:]
    cfg = Configuration(
        parallelDoStep=False,
        modelDescription=md,
        components=[pend, ctrl],
        connections=_connections(pend, ctrl),
        variableMappings=mappings,
    )
    out = Path(out)
    work = Path(tempfile.mkdtemp(prefix="container_build_"))  # create_container_fmu rmtree()s it
    try:
        create_container_fmu(cfg, work, out)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


def _component(name: str, fmu: Path):
    """An inner FMU of the container, with its model description."""
    from fmpy import read_model_description
    from fmpy.container_fmu.config import Component

    return Component(name=name, filename=fmu, modelDescription=read_model_description(str(fmu)))


def _variables(component) -> dict:
    return {v.name: v for v in component.modelDescription.modelVariables}


def _outer(name, causality, start=None, variability="continuous", initial=None):
    """A Real variable of the container's own (outer) interface."""
    from fmpy.model_description import ModelVariable

    return ModelVariable(
        name=name,
        type="Real",
        causality=causality,
        variability=variability,
        initial=initial,
        start=None if start is None else repr(float(start)),
    )


def _outer_parameters(exp: Experiment, pend, ctrl) -> dict:
    """{name: (outer parameter, inner component, inner variable)}: theta0 (-> the pendulum's
    theta), then the experiment's parameters of the pendulum and the controller."""
    P, C = _variables(pend), _variables(ctrl)
    params = {"theta0": (_outer("theta0", "parameter", THETA0, "fixed", "exact"), pend, P["theta"])}
    pp, cp = exp.parameters()
    for comp, inner, values in ((pend, P, pp), (ctrl, C, cp)):
        for name, value in values.items():
            if inner[name].type != "Real":
                raise ValueError(f"{name}: the container takes Real parameters only")
            params[name] = (_outer(name, "parameter", value, "fixed", "exact"), comp, inner[name])
    return params


def _outer_description(h: float, variables: list, outputs: list):
    """The container's model description: fixed internal step h, Outputs and
    InitialUnknowns listed (validate_fmu needs them)."""
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, Unknown

    return ModelDescription(
        fmiVersion="2.0",
        modelName="ClosedLoop",
        instantiationToken=f"{{{uuid.uuid4()}}}",
        description="InvertedPendulum + StateFeedback (fmpy container)",
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=h),
        defaultExperiment=DefaultExperiment(startTime="0", stopTime="10", stepSize=repr(h)),
        modelVariables=variables,
        outputs=[Unknown(variable=v) for v in outputs],
        initialUnknowns=[Unknown(variable=v) for v in outputs],
    )


def _connections(pend, ctrl) -> list:
    """The pendulum's measured outputs to the controller, the controller's F to the
    pendulum."""
    from fmpy.container_fmu.config import Connection

    P, C = _variables(pend), _variables(ctrl)
    conns = [Connection(pend, [_typed(P[n])], ctrl, [_typed(C[n])]) for n in master.MEASURED]
    conns.append(Connection(ctrl, [_typed(C["F"])], pend, [_typed(P["F"])]))
    return conns


def _typed(v):
    """A connection's variable typed "Float64": fmpy 0.3.32 copies "Real" into
    container.json, which the container binary refuses at instantiation."""
    from fmpy.model_description import ModelVariable

    return ModelVariable(
        name=v.name,
        valueReference=v.valueReference,
        type="Float64",
        causality=v.causality,
        variability=v.variability,
    )
