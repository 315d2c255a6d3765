"""Ask an FMU whether it accepts a set-up before a master is handed it.

Some masters cannot take a refusal: libcosim (and so the SSP runner) aborts the whole process
(`terminate called after throwing an instance of 'cosim::error'`) when an FMU returns
fmi2Error during its initialization.  The bounds the model description declares (min, max,
the items of an enumeration) are checked where the arguments are parsed
(pendulum_fmu.argtypes); what only the FMU knows (M > 0, l > 0, I + m l^2 > 0, ...) is asked
here: one instance of the FMU is set up, given the values, taken through initialization and
terminated, with a logger of its own that keeps the FMU's messages.  A refusal raises
UsageError naming the argument, the values and the FMU's own message.
"""

from __future__ import annotations

from pendulum_fmu.argtypes import UsageError
from pendulum_fmu.fmu import ERROR, Model, unique_name


def _callbacks(messages: list):
    """fmi2CallbackFunctions whose logger keeps (status, message); the FMU passes each
    message as a printf format that prints it verbatim ('%' doubled)."""
    import fmpy
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    def logger(env, instance, status, category, message):
        text = (message or b"").decode("utf-8", "replace").replace("%%", "%")
        messages.append((int(status), text))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    return cb, logger


def refusal(fmu, values: dict, tolerance=None, stop=None) -> str | None:
    """None when the FMU (a path) accepts `values` (set after fmi2SetupExperiment, before
    fmi2EnterInitializationMode) and initializes; else its error message(s)."""
    from fmpy.fmi1 import FMICallException

    messages: list = []
    cb, keep = _callbacks(messages)
    model = Model(fmu)
    try:
        inst = model.instance(name=unique_name("check"), instantiate=False)
        inst.instantiate(callbacks=cb)
        try:
            inst.setup(tolerance=tolerance, start=0.0, stop=stop)
            inst.set(**values)
            inst.enter_init()
            inst.exit_init()
            inst.terminate()  # (the state allows it: initialized)
        except FMICallException as e:
            said = [m for s, m in messages if s >= ERROR]
            return "; ".join(said) or str(e)
        finally:
            inst.free()
            del keep
    finally:
        model.cleanup()
    return None


def check_accepted(fmu, values: dict, argument: str, given: str, **setup):
    """UsageError(argument, given, ...) when the FMU refuses the values (see refusal)."""
    said = refusal(fmu, values, **setup)
    if said is not None:
        name = Model(fmu, extract_archive=False).md.modelName
        raise UsageError(argument, given, f"values {name} accepts; it refused them: {said}")
