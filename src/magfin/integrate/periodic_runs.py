"""Long runs of a conservative model through one period: x(t_end) from the orbit's periodicity.

Without damping, drag or forcing (gamma = 0, drag = 0: the paper's design), the energy is
conserved, so a bounded orbit of the one-degree-of-freedom model is periodic: its state at
t_end is its state at t_end reduced modulo the period (e.g. Strogatz, *Nonlinear Dynamics and
Chaos*, section 6.5: conservative systems; every closed energy contour that holds no fixed point
is a periodic orbit). A run of 10 s over 50-100 periods then needs about two of them:

1. from the start, to the second upward crossing of the reference position (the center): the
   kernel stops there (``P_STOP_CROSS``), at t_2, having located both crossings t_1, t_2
   (T = t_2 - t_1) and every turning point of a whole period (the extremes);
2. from that crossing's state, for tau = (t_end - t_2) mod T.

Both are the same compiled DOP853 steps as a full run, so each reported number is what a full
run computes except that the phase accumulated over the periods is m T (m whole periods) with
the period T located once, instead of being integrated m times. A trajectory that does not cross
the reference twice before t_end (a contact, an orbit that never reaches the center, a period
longer than half the run) is its own full run, step for step.

The error of the answer is estimated as for any run (:func:`magfin.integrate.batch._refine`:
the difference of two runs at per-step tolerances 16 times apart); here it includes the period's
error times the m periods, which is what the periodicity trades: DOP853's error per period
rather than its accumulation. ``tests/test_periodic_runs.py`` holds the estimate to bound the
true error against a tight full reference, near the separatrix included.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from magfin.integrate import kernel_layout as kl

FloatArray = NDArray[np.float64]
#: One kernel run: (x0, v0, t_end per trajectory, parameters) -> the summary rows (n, N_SUMMARY).
Runner = Callable[[FloatArray, FloatArray, FloatArray, FloatArray], FloatArray]


def periodic_summaries(run: Runner, x0: FloatArray, v0: FloatArray, t_end: float,
                       p: FloatArray) -> FloatArray:
    """Summary rows (n, N_SUMMARY) of runs from (x0, v0) to ``t_end`` of a conservative model,
    each bounded orbit integrated over about two periods and reduced by its period.

    Parameters
    ----------
    run : callable
        ``run(x0, v0, te, p)``: the batch kernel's summary rows for starts (m, m/s), end times
        te (s) and parameters p (``kernel_layout.P_*``).
    x0, v0 : ndarray
        Initial positions (m) and velocities (m/s), shape (n,).
    t_end : float, s
        The runs' end time.
    p : ndarray
        The step parameters of a model with gamma = 0 and drag = 0 (``P_ORBIT`` as the caller
        wants the extremes; the crossings are located in any case).

    Returns
    -------
    ndarray, shape (n, N_SUMMARY)
        As a full run's rows: the final state at ``t_end`` (or at the contact), the extremes,
        the first and last crossing (whose difference over the count less one is the period),
        the crossing count over [0, t_end], the energy drift and the work (steps, rejected,
        evaluations) of both parts.
    """
    n = x0.size
    first = p.copy()
    first[kl.P_ORBIT] = 1.0
    first[kl.P_STOP_CROSS] = 2.0
    S = run(x0, v0, np.full(n, t_end), first)
    cyc = np.flatnonzero((S[:, kl.S_CROSS_N] == 2) & (S[:, kl.S_STATUS] == kl.STATUS_FINISHED)
                         & (S[:, kl.S_T] < t_end))
    if cyc.size:
        t2 = S[cyc, kl.S_T]
        period = S[cyc, kl.S_CROSS_LAST] - S[cyc, kl.S_CROSS_FIRST]
        rest = t_end - t2
        whole = np.floor(rest / period)
        tau = rest - whole * period
        go = tau > 0.0  # else t_end is a crossing: the first run's end is the answer
        rows = cyc[go]
        if rows.size:
            second = p.copy()
            second[kl.P_ORBIT] = 0.0
            second[kl.P_STOP_CROSS] = 0.0
            B = run(np.ascontiguousarray(S[rows, kl.S_X]), np.ascontiguousarray(S[rows, kl.S_V]),
                    np.ascontiguousarray(tau[go]), second)
            offset = t2[go] + whole[go] * period[go]
            S[rows, kl.S_X], S[rows, kl.S_V] = B[:, kl.S_X], B[:, kl.S_V]
            S[rows, kl.S_T] = offset + B[:, kl.S_T]
            S[rows, kl.S_STATUS] = B[:, kl.S_STATUS]
            S[rows, kl.S_CONTACT_T] = offset + B[:, kl.S_CONTACT_T]
            S[rows, kl.S_CONTACT_X] = B[:, kl.S_CONTACT_X]
            missing = np.isnan(S[rows, kl.S_ESCAPE_T])
            S[rows, kl.S_ESCAPE_T] = np.where(missing, offset + B[:, kl.S_ESCAPE_T],
                                              S[rows, kl.S_ESCAPE_T])
            for col in (kl.S_ENERGY_DRIFT, kl.S_STEPS, kl.S_REJECTED, kl.S_NFEV):
                S[rows, col] += B[:, col]
        S[cyc[~go], kl.S_T] = t2[~go] + whole[~go] * period[~go]
        # the crossings at t_1 + i T up to t_end, the last of them at t_1 + (1 + whole) T
        S[cyc, kl.S_CROSS_N] = 2.0 + whole
        S[cyc, kl.S_CROSS_LAST] = S[cyc, kl.S_CROSS_FIRST] + (1.0 + whole) * period
    if p[kl.P_ORBIT] == 0.0:  # as a run without the orbit summaries reports them
        S[:, kl.S_CROSS_N] = 0.0
    return S
