"""One trajectory's record in the batch kernel (its summary row and the shared parameter vector
are laid out in :mod:`magfin.integrate.kernel_layout`): the compiled functions that start a row
and update it after each accepted step
(extremes, energy drift, crossings of the reference position, contact, escape, the dense output
at the user's grid times).
"""

from __future__ import annotations

import numpy as np

from magfin.core.jit import jit
from magfin.integrate.dop853_step import dense_eval, locate
from magfin.integrate.kernel_layout import (
    P_ESC_HI,
    P_ESC_LO,
    P_HI,
    P_LO,
    P_ORBIT,
    P_STOP_CROSS,
    P_XREF,
    S_CONTACT_T,
    S_CONTACT_X,
    S_CROSS_FIRST,
    S_CROSS_LAST,
    S_CROSS_N,
    S_ESCAPE_T,
    S_GRID_INDEX,
    S_STATUS,
    S_STEPS,
    S_T,
    S_V,
    S_X,
    S_XMAX,
    S_XMIN,
    STATUS_CONTACT,
)


@jit(inline="always")
def needs_dense(S: np.ndarray, r: int, t: float, h: float, x: float, v: float, xn: float,
                vn: float, p: np.ndarray, grid: np.ndarray) -> bool:
    """Whether the accepted step (t, t + h] of summary row ``r`` holds anything the dense
    output must locate now. An upward crossing of the reference position counts only while
    none has been recorded: the period needs the first and the last crossing times, so the
    compiled kernel counts the later ones and locates the last of them once the run ends
    (:func:`magfin.integrate.batch_kernel.locate_last_crossing`), with the same numbers."""
    gi = int(S[r, S_GRID_INDEX])
    return ((gi < grid.size and grid[gi] <= t + h)
            or xn <= p[P_LO] or xn >= p[P_HI]
            or (p[P_ORBIT] != 0.0 and ((x < p[P_XREF] <= xn
                                        and (S[r, S_CROSS_N] == 0
                                             or S[r, S_CROSS_N] + 1 == p[P_STOP_CROSS]))
                                       or (v * vn <= 0.0 and (v != 0.0 or vn != 0.0))))
            or (S[r, S_ESCAPE_T] != S[r, S_ESCAPE_T]
                and p[P_ESC_LO] <= x <= p[P_ESC_HI] and not p[P_ESC_LO] <= xn <= p[P_ESC_HI]))


@jit(inline="always")
def record_plain(S: np.ndarray, r: int, t: float, x: float, v: float) -> None:
    """What every accepted step records: its end (t, x, v), the step count and the extremes
    over step ends (the turning points between them are added by :func:`record`)."""
    S[r, S_XMIN] = min(S[r, S_XMIN], x)
    S[r, S_XMAX] = max(S[r, S_XMAX], x)
    S[r, S_T] = t
    S[r, S_X] = x
    S[r, S_V] = v
    S[r, S_STEPS] += 1


@jit()
def record(S: np.ndarray, r: int, t: float, h: float, x: float, v: float, xn: float,
           vn: float, Fx: np.ndarray, Fv: np.ndarray, p: np.ndarray, grid: np.ndarray,
           gx: np.ndarray, gv: np.ndarray) -> bool:
    """Update summary row ``r`` of ``S`` (and grid rows ``r`` of ``gx, gv``) with the accepted
    step (t, t + h] and its dense output (Fx, Fv); True if it ends the run. (A step without a
    dense output records only :func:`record_plain`.)

    A contact ends the run at the located touching time, and so does the upward crossing of the
    reference position that is the run's ``P_STOP_CROSS``-th; everything else in the step is
    taken up to that time only.
    """
    theta_end = 1.0
    if xn <= p[P_LO] or xn >= p[P_HI]:
        level = p[P_LO] if xn <= p[P_LO] else p[P_HI]
        theta_end = locate(Fx, x, level, 0.0, 1.0)
        xn = level
        vn = dense_eval(Fv, v, theta_end)
        S[r, S_STATUS] = STATUS_CONTACT
        S[r, S_CONTACT_T] = t + theta_end * h
        S[r, S_CONTACT_X] = xn
    orbit = p[P_ORBIT] != 0.0
    stopped = False
    if orbit and x < p[P_XREF] <= xn:
        th = locate(Fx, x, p[P_XREF], 0.0, theta_end)
        tc = t + th * h
        if S[r, S_CROSS_N] == 0:
            S[r, S_CROSS_FIRST] = tc
        S[r, S_CROSS_LAST] = tc
        S[r, S_CROSS_N] += 1
        if S[r, S_CROSS_N] == p[P_STOP_CROSS]:  # the run ends here (P_STOP_CROSS)
            theta_end = th
            xn = p[P_XREF]
            vn = dense_eval(Fv, v, th)
            stopped = True
    t_end = t + theta_end * h
    gi = int(S[r, S_GRID_INDEX])
    while gi < grid.size and grid[gi] <= t_end:
        th = (grid[gi] - t) / h
        gx[r, gi] = dense_eval(Fx, x, th)
        gv[r, gi] = dense_eval(Fv, v, th)
        gi += 1
    S[r, S_GRID_INDEX] = gi
    if orbit and v * vn <= 0.0 and (v != 0.0 or vn != 0.0):
        xe = dense_eval(Fx, x, locate(Fv, v, 0.0, 0.0, theta_end))
        S[r, S_XMIN] = min(S[r, S_XMIN], xe)
        S[r, S_XMAX] = max(S[r, S_XMAX], xe)
    lo, hi = p[P_ESC_LO], p[P_ESC_HI]
    if S[r, S_ESCAPE_T] != S[r, S_ESCAPE_T] and lo <= x <= hi and not lo <= xn <= hi:
        S[r, S_ESCAPE_T] = t + locate(Fx, x, lo if xn < lo else hi, 0.0, theta_end) * h
    record_plain(S, r, t_end, xn, vn)
    return stopped or S[r, S_STATUS] == STATUS_CONTACT


@jit()
def start_row(S: np.ndarray, r: int, x: float, v: float, grid: np.ndarray, gx: np.ndarray,
              gv: np.ndarray) -> None:
    """Initialise summary row ``r`` at t = 0 (NaN for events that have not happened)."""
    S[r, :] = 0.0
    S[r, S_X] = x
    S[r, S_V] = v
    S[r, S_CONTACT_T] = np.nan
    S[r, S_CONTACT_X] = np.nan
    S[r, S_ESCAPE_T] = np.nan
    S[r, S_CROSS_FIRST] = np.nan
    S[r, S_CROSS_LAST] = np.nan
    S[r, S_XMIN] = x
    S[r, S_XMAX] = x
    gx[r, :] = np.nan
    gv[r, :] = np.nan
    gi = 0
    while gi < grid.size and grid[gi] <= 0.0:
        gx[r, gi] = x
        gv[r, gi] = v
        gi += 1
    S[r, S_GRID_INDEX] = gi
