"""The plant over one sample period of a sampled controller: its force held (zero-order hold)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.integrate.dop853_scalar import dop853_step
from magfin.physics.model import Model, rhs, scalar_acceleration

FloatArray = NDArray[np.float64]


class HeldForce:
    """x' = v, v' = a(x, v) + u over one period dt with u held, from state y.

    Parameters
    ----------
    model : Model
        The plant (per unit mass).
    dt : float, s
        The sample period (s).
    rtol : float
        Relative tolerance (-).
    atol : (float, float)
        Absolute tolerances of x (m) and v (m/s).
    one_step : bool
        Take the period as the one DOP853 step ``solve_ivp`` would try first, in plain floats
        (:func:`magfin.integrate.dop853_scalar.dop853_step`), and call ``solve_ivp`` only where
        its error is too large; False: ``solve_ivp`` for every period (the same numbers, ten
        times the cost).
    sample_rate : float, Hz
        For the message when the integrator fails (Hz).
    """

    def __init__(self, model: Model, dt: float, rtol: float, atol: tuple[float, float], *,
                 one_step: bool = True, sample_rate: float = float("nan")) -> None:
        self.model, self.dt, self.rtol, self.atol = model, dt, rtol, atol
        self.one_step, self.sample_rate = one_step, sample_rate
        self._free = scalar_acceleration(model)

    def __call__(self, y: FloatArray, u: float) -> FloatArray:
        """The state one period on (m, m/s).

        Parameters
        ----------
        y : ndarray, shape (2,)
            (x m, v m/s) now.
        u : float, m s^-2
            The held control acceleration.

        Returns
        -------
        ndarray, shape (2,)
        """
        free, dt = self._free, self.dt
        if self.one_step:
            def held(x: float, v: float) -> float:
                return free(x, v) + u

            xn, vn, err = dop853_step(held, float(y[0]), float(y[1]), dt, self.rtol,
                                      self.atol[0], self.atol[1])
            if err < 1:  # accepted, as solve_ivp's first attempt would be
                return np.array([xn, vn])
        from scipy.integrate import solve_ivp

        def fun(tt: float, yy: FloatArray) -> Any:
            return rhs(self.model, tt, yy, u)

        sol = solve_ivp(fun, (0.0, dt), y, method="DOP853", rtol=self.rtol, atol=self.atol,
                        first_step=dt)
        if sol.status < 0:
            raise MagfinError("sample_rate", self.sample_rate,
                              f"a loop the integrator can follow ({sol.message})")
        return np.asarray(sol.y[:, -1], dtype=np.float64)
