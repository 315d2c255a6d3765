"""The monolithic reference of the closed loop, which the masters are compared with."""

from __future__ import annotations

import numpy as np

from pendulum_fmu.master import Result


def monolithic(h=1e-3, t_end=10.0, pendulum_params=None, controller_params=None) -> Result:
    """The monolithic reference of the closed loop: the same plant and the controller's law
    held over each communication step (zero-order hold), integrated as one system by scipy
    (pendulum_fmu.reference.zoh, rtol = atol = 1e-12), with the parameters given (those the
    reference knows: M m b l I g, K1..K4 Nbar Fmax)."""
    from dataclasses import fields

    from pendulum_fmu import reference as R
    from pendulum_fmu.angles import phi_of

    pp, cp = dict(pendulum_params or {}), dict(controller_params or {})
    p = R.Params(**{f.name: float(pp[f.name]) for f in fields(R.Params) if f.name in pp})
    K = tuple(float(cp.get(f"K{i + 1}", R.K_DEFAULT[i])) for i in range(4))
    Y, Fs = R.zoh(
        h,
        t_end,
        p=p,
        K=K,
        Nbar=float(cp.get("Nbar", R.NBAR_DEFAULT)),
        Fmax=float(cp.get("Fmax", 0.0)),
    )
    t = np.arange(Y.shape[0]) * h
    F = np.append(Fs, np.nan)  # F[k]: the force on [t_k, t_k+1] (none after the last point)
    x, v, theta, omega = Y.T
    return Result(t=t, x=x, v=v, theta=theta, omega=omega, phi=phi_of(theta), F=F)
