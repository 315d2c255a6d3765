"""The FMI 2.0 status codes (fmi2Status) and their names."""

from __future__ import annotations

from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2Fatal, fmi2OK, fmi2Warning

OK, WARNING, DISCARD, ERROR, FATAL = fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal
STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


def status_name(status) -> str:
    return STATUS_NAMES.get(status, str(status)) if isinstance(status, int) else str(status)
