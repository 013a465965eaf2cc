"""One drive period of the forced fin with its variational equations through scipy's
``solve_ivp(method="DOP853")``: the shooting of :mod:`magfin.dynamics.forced` for the models the
compiled one (:mod:`magfin.integrate.shooting`) does not integrate, and its reference in the
tests.

The 8 components x, v, the monodromy columns d(x, v)/dx0, d(x, v)/dv0 and d(x, v)/domega obey,
in the phase tau = omega t, d(x, v)/dtau = (v, a + U cos tau) / omega, each column y' = J y /
omega with J = [[0, 1], [da/dx, da/dv]], and the omega column gets the derivative of the
right-hand side's 1/omega, -(v, a + U cos tau) / omega^2.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from magfin.physics.scalar_rhs import ScalarJacobian

Vector = NDArray[np.float64]


def scipy_period(jac: ScalarJacobian, drive: float, omega: float, x0: float, v0: float,
                 tau: Vector, *, rtol: float, atol: Vector,
                 contact: tuple[float, float]) -> tuple[Vector, int]:
    """One period from (x0, v0), sampled at ``tau``; the arguments and the result as
    :func:`magfin.integrate.shooting.period` (``jac``: the model's
    :func:`~magfin.physics.scalar_rhs.scalar_acceleration_jacobian`; ``drive`` U in m s^-2,
    ``omega`` in rad/s, ``contact`` in m).

    Parameters
    ----------
    jac : callable
        (x, v) -> (a (m s^-2), da/dx (s^-2), da/dv (s^-1)).
    drive : float, m s^-2
        U.
    omega : float, rad/s
        The drive's angular frequency.
    x0, v0 : float
        The start (m, m/s).
    tau : ndarray, rad
        Phases to sample in [0, 2 pi].
    rtol : float
        Relative tolerance (-).
    atol : ndarray, shape (8,)
        Absolute tolerances in the components' units.
    contact : (float, float), m
        Positions whose crossing ends the period.

    Returns
    -------
    samples : ndarray, shape (8, k)
        The components at the phases reached.
    status : int
        ``solve_ivp``'s (0: the period completed).
    """
    cos, w, w2 = math.cos, 1.0 / omega, 1.0 / omega**2

    def fun(t: float, s: Vector) -> list[float]:
        x, v, a1, b1, a2, b2, a3, b3 = s.tolist()
        acc, dadx, dadv = jac(x, v)
        acc += drive * cos(t)
        return [v * w, acc * w, b1 * w, (dadx * a1 + dadv * b1) * w, b2 * w,
                (dadx * a2 + dadv * b2) * w, b3 * w - v * w2,
                (dadx * a3 + dadv * b3) * w - acc * w2]

    left, right = contact

    def near_magnet(t: float, s: Vector) -> float:
        return min(s[0] - left, right - s[0])

    near_magnet.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(fun, (0.0, 2 * math.pi), [x0, v0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
                    method="DOP853", rtol=rtol, atol=atol, events=near_magnet, t_eval=tau)
    return np.asarray(sol.y), int(sol.status)
