"""The one wrapper around fmpy's FMU2Slave and FMU2Model, one concept per module:

* `model.Model`: an FMU archive, unpacked once, and its modelDescription.xml.
* `instance.Instance`: one instance of either interface, with its variables by name, the
  life cycle, the FMU state, derivatives, and `raw()` for calls that must return their status.
* `logbook.LOGBOOK`: the process-wide FMU logger.
* `status`: the fmi2Status codes and their names.

The names are re-exported here (`from pendulum_fmu.fmu import Model, Instance, LOGBOOK`).
"""

from pendulum_fmu.fmu.instance import Instance, unique_name
from pendulum_fmu.fmu.logbook import LOGBOOK, Logbook
from pendulum_fmu.fmu.model import CO_SIMULATION, MODEL_EXCHANGE, Model
from pendulum_fmu.fmu.status import (
    DISCARD,
    ERROR,
    FATAL,
    OK,
    STATUS_NAMES,
    WARNING,
    status_name,
)

__all__ = [
    "CO_SIMULATION",
    "DISCARD",
    "ERROR",
    "FATAL",
    "LOGBOOK",
    "MODEL_EXCHANGE",
    "OK",
    "STATUS_NAMES",
    "WARNING",
    "Instance",
    "Logbook",
    "Model",
    "status_name",
    "unique_name",
]
