"""The closed-loop experiment that every master runs (pendulum_fmu.closed_loop.masters)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Experiment:
    """The closed-loop experiment that every master runs: communication step h (s), stop
    time t_end (s), the controller's force bound fmax (N, parameter Fmax) and the pendulum's
    bound phi_max (rad, parameter phiMax) where given, and the start values of further
    parameters of the pendulum and the controller, by name."""

    h: float = 1e-3
    t_end: float = 10.0
    fmax: float | None = None
    phi_max: float | None = None
    pendulum_params: Mapping[str, object] | None = None
    controller_params: Mapping[str, object] | None = None

    def parameters(self) -> tuple[dict, dict]:
        """(pendulum's, controller's) parameters: the mappings given, with phiMax = phi_max
        and Fmax = fmax where those are given."""
        pp, cp = dict(self.pendulum_params or {}), dict(self.controller_params or {})
        if self.phi_max is not None:
            pp["phiMax"] = float(self.phi_max)
        if self.fmax is not None:
            cp["Fmax"] = float(self.fmax)
        return pp, cp
