"""One drive period of the forced fin with its variational equations, on the compiled closed
loop (:func:`magfin.integrate.closed_loop_kernel.solve` with the law
:data:`~magfin.integrate.closed_loop_laws.FORCED`): the shooting of
:mod:`magfin.dynamics.forced` for the models :func:`magfin.integrate.closed_loop.qualifies`
accepts.

The shooting integrates ``x'' = a(x, x') + U cos(omega t)`` over one period in the phase
tau = omega t, the state (x, v), the monodromy columns d(x, v)/dx0, d(x, v)/dv0 and d(x, v)/domega
(8 components). The kernel's plant is ``x' = v, v' = a(x, v) + u``, so the period runs in the
state (x, w = v / omega): dx/dtau = w, dw/dtau = a(x, omega w) / omega^2 + (U / omega^2) cos tau,
which is the power law of the pack scaled to k / omega^2, gamma / omega, drag, c_i / omega^2
(:func:`period`). Every velocity-like component is divided by omega, and its absolute tolerance
with it, so that the error norm, and with it DOP853's step sequence, is the one of ``solve_ivp``
on the unscaled 8 components: the two paths differ by rounding (tests/test_forced_kernel.py
measures by how much). In the scaled state the variational equations (the law's states z) read
z' = J z for the two monodromy columns, J = [[0, 1], [g_x, g_w]] with g_x = a_x / omega^2 and
g_w = a_v / omega (the scaled pack's own derivatives), and for (p, q) = (dx/domega,
(dv/domega) / omega): p' = q - w / omega, q' = g_x p + g_w q - (dw/dtau) / omega.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from magfin.integrate.closed_loop import qualifies, solver
from magfin.integrate.closed_loop_laws import FORCED, acceleration_pack
from magfin.physics.model import Model

FloatArray = NDArray[np.float64]


def forced_pack(model: Model) -> FloatArray | None:
    """The model's acceleration pack (:func:`~magfin.integrate.closed_loop_laws.
    acceleration_pack`) as an array for :func:`period`; None unless the kernel integrates it.

    Parameters
    ----------
    model : Model
        The plant (per unit mass).

    Returns
    -------
    ndarray or None
        k (s^-2), gamma (s^-1), drag (1/m), alpha, n, the c_i (m^(alpha+1) s^-2), the x_i (m).
    """
    if not qualifies(model):  # a power-law model of terms the kernel knows: a pack
        return None
    return np.array(acceleration_pack(model), dtype=np.float64)


def period(pack: FloatArray, drive: float, omega: float, x0: float, v0: float, tau: FloatArray,
           *, rtol: float, atol: FloatArray,
           contact: tuple[float, float]) -> tuple[FloatArray, int]:
    """One drive period, tau from 0 to 2 pi, of the state and its variational columns.

    Parameters
    ----------
    pack : ndarray
        :func:`forced_pack` of the model.
    drive : float, m s^-2
        U (per unit mass).
    omega : float, rad/s
        The drive's angular frequency, > 0.
    x0, v0 : float
        The state at tau = 0 (m, m/s).
    tau : ndarray, rad
        Phases to sample, increasing, in [0, 2 pi] (the last one 2 pi for the period's end).
    rtol : float
        Relative tolerance (-).
    atol : ndarray, shape (8,)
        Absolute tolerance of each component in its unit: x (m), v (m/s), dx/dx0 (-),
        dv/dx0 (s^-1), dx/dv0 (s), dv/dv0 (-), dx/domega (m s), dv/domega (m).
    contact : (float, float), m
        Positions (left, right) whose crossing ends the period early.

    Returns
    -------
    samples : ndarray, shape (8, k)
        The 8 components (units as ``atol``) at the first k phases reached.
    status : int
        :data:`magfin.integrate.closed_loop_laws.FINISHED` (0) when the period was completed, else
        the kernel's stop (a contact, a step below the smallest or NaN, the budget of 1e6
        evaluations).
    """
    n = int(pack[4])
    plant = np.array(pack, dtype=np.float64)
    plant[0] /= omega**2
    plant[1] /= omega
    plant[5:5 + n] /= omega**2
    lp = np.concatenate(([drive / omega**2, 1.0 / omega], plant))
    scale = np.tile([1.0, 1.0 / omega], 4)
    y0 = np.array([x0, v0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]) * scale
    # a budget of 1e6 evaluations (a period takes 300-2,000 here) only stops a runaway
    ys, k, status, *_ = solver()(y0, np.ascontiguousarray(tau, dtype=np.float64), 2 * math.pi,
                                 float(rtol), np.ascontiguousarray(atol * scale, dtype=np.float64),
                                 plant, FORCED, lp, float(contact[0]), float(contact[1]), 1e6)
    return ys[:, :k] / scale[:, None], int(status)
