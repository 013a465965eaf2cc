"""The compiled closed loop (numba): DOP853 of the fin's power-law equation of motion driven by a
control law, :func:`solve`; :mod:`magfin.integrate.closed_loop` describes the method and calls it.

:mod:`magfin.integrate.aot` compiles :func:`solve` ahead of time at install, into the module that
holds the serial batch kernel too; a run calls that module's copy when it is there (the same
numba lowering, bit for bit), and this module's JIT dispatcher otherwise.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from magfin.core.jit import jit
from magfin.integrate import dop853_tableau as _dop
from magfin.integrate.closed_loop_law_kernels import acceleration, law_output
from magfin.integrate.closed_loop_laws import BUDGET, CONTACT, FINISHED, TOO_SMALL
from magfin.integrate.dop853_step import control, dense_eval, locate

FloatArray = NDArray[np.float64]

_A = np.ascontiguousarray(_dop.A)
_B = np.ascontiguousarray(_dop.B)
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)
_D = np.ascontiguousarray(_dop.D)
#: The nodes c_s of scipy's DOP853 (scipy.integrate._ivp.dop853_coefficients.C; the 12 stages,
#: the final-derivative stage and the three dense-output stages). The laws depend on time, so
#: each stage is evaluated at t + c_s h as scipy does; tests/test_closed_loop_kernel.py checks
#: them against scipy's.
C = np.array([0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01,
              0.118350341907227396726757197510, 0.281649658092772603273242802490,
              0.333333333333333333333333333333, 0.25, 0.307692307692307692307692307692,
              0.651282051282051282051282051282, 0.6, 0.857142857142857142857142857142,
              1.0, 1.0, 0.1, 0.2, 0.777777777777777777777777777778])

_N_STAGES = 12
_N_EXT = 16


@jit()
def _rhs(t: float, y: FloatArray, out: FloatArray, plant: FloatArray, code: int,
         lp: FloatArray) -> None:
    x = y[0]
    v = y[1]
    u = law_output(code, lp, t, x, v, y[2:], out[2:])
    out[0] = v
    out[1] = acceleration(plant, 0, x, v) + u


@jit()
def _stage(K: FloatArray, s: int, y: FloatArray, h: float, ys: FloatArray) -> None:
    """ys = y + h sum_j A[s, j] K[j] (scipy's dot, then times h)."""
    for c in range(y.size):
        acc = 0.0
        for j in range(s):
            a = _A[s, j]
            if a != 0.0:
                acc += K[j, c] * a
        ys[c] = y[c] + acc * h


@jit()
def _rms(a: FloatArray, b: FloatArray, scale: FloatArray) -> float:
    """scipy's norm(x)/sqrt(n) of (a - b)/scale."""
    acc = 0.0
    for c in range(a.size):
        q = (a[c] - b[c]) / scale[c]
        acc += q * q
    return math.sqrt(acc) / math.sqrt(a.size)


@jit()
def _dense(K: FloatArray, t_old: float, h: float, y_old: FloatArray, y: FloatArray,
           plant: FloatArray, code: int, lp: FloatArray, ys: FloatArray, F: FloatArray) -> None:
    """The three extra stages and the 7 coefficients per component F[c] of the dense output."""
    for s in range(_N_STAGES + 1, _N_EXT):
        _stage(K, s, y_old, h, ys)
        _rhs(t_old + C[s] * h, ys, K[s], plant, code, lp)
    for c in range(y.size):
        dy = y[c] - y_old[c]
        F[c, 0] = dy
        F[c, 1] = h * K[0, c] - dy
        F[c, 2] = 2 * dy - h * (K[_N_STAGES, c] + K[0, c])
        for i in range(4):
            acc = 0.0
            for j in range(_N_EXT):
                d = _D[i, j]
                if d != 0.0:
                    acc += d * K[j, c]
            F[c, 3 + i] = h * acc


@jit()
def solve(y0: FloatArray, t_eval: FloatArray, t_end: float, rtol: float, atol: FloatArray,
          plant: FloatArray, code: int, lp: FloatArray, left: float, right: float,
          max_nfev: float) -> tuple[FloatArray, int, int, float, float, int, FloatArray, int]:
    """DOP853 of the closed loop from t = 0 to ``t_end`` (s), sampled at ``t_eval`` (s).

    ``plant`` is the plant's acceleration pack, ``code``/``lp`` the law, ``left``/``right`` (m)
    the contact positions, ``max_nfev`` the budget of right-hand-side evaluations. Returns
    (samples (n, len(t_eval)), samples filled, status, time reached (s), contact time (s),
    contact side (0 left, 1 right, -1 none), contact state, evaluations).
    """
    n = y0.size
    m = t_eval.size
    Y = np.empty((n, m))
    K = np.empty((_N_EXT, n))
    F = np.empty((n, 7))
    ys = np.empty(n)
    y = y0.copy()
    y_new = np.empty(n)
    y_old = np.empty(n)
    y_ev = np.full(n, np.nan)
    scale = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    t = 0.0
    _rhs(t, y, f, plant, code, lp)
    # select_initial_step
    for c in range(n):
        scale[c] = atol[c] + abs(y[c]) * rtol
        ys[c] = 0.0
    d0 = _rms(y, ys, scale)
    d1 = _rms(f, ys, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_end)
    for c in range(n):
        ys[c] = y[c] + h0 * f[c]
    _rhs(t + h0, ys, f1, plant, code, lp)
    d2 = _rms(f1, f, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / 8)
    h_abs = min(100 * h0, h1, t_end)
    nfev = 2
    g_l = y[0] - left
    g_r = right - y[0]
    i_out = 0
    status = FINISHED
    t_ev = math.nan
    side = -1
    while True:
        if nfev > max_nfev:
            status = BUDGET
            break
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        h = 0.0
        t_new = t
        failed = False
        while True:
            if not h_abs >= min_step:  # (a NaN step, from a NaN derivative, fails too)
                failed = True
                break
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)
            for c in range(n):
                K[0, c] = f[c]
            for s in range(1, _N_STAGES):
                _stage(K, s, y, h, ys)
                _rhs(t + C[s] * h, ys, K[s], plant, code, lp)
            for c in range(n):
                acc = 0.0
                for j in range(_N_STAGES):
                    b = _B[j]
                    if b != 0.0:
                        acc += K[j, c] * b
                y_new[c] = y[c] + h * acc
            _rhs(t + h, y_new, K[_N_STAGES], plant, code, lp)
            nfev += 12
            e5 = 0.0
            e3 = 0.0
            for c in range(n):
                sc = atol[c] + max(abs(y[c]), abs(y_new[c])) * rtol
                s5 = 0.0
                s3 = 0.0
                for j in range(_N_STAGES + 1):
                    s5 += K[j, c] * _E5[j]
                    s3 += K[j, c] * _E3[j]
                e5 += (s5 / sc) ** 2
                e3 += (s3 / sc) ** 2
            err = 0.0
            if not (e5 == 0.0 and e3 == 0.0):
                err = h_abs * e5 / math.sqrt((e5 + 0.01 * e3) * n)
            accepted, h_abs = control(err, h_abs, rejected)
            if accepted:
                break
            rejected = True
        if failed:
            status = TOO_SMALL
            break
        t_old = t
        for c in range(n):
            y_old[c] = y[c]
            y[c] = y_new[c]
            f[c] = K[_N_STAGES, c]
        t = t_new
        have_dense = False
        g_l_new = y[0] - left
        g_r_new = right - y[0]
        hit_l = g_l >= 0 and g_l_new <= 0
        hit_r = g_r >= 0 and g_r_new <= 0
        if hit_l or hit_r:
            _dense(K, t_old, h, y_old, y, plant, code, lp, ys, F)
            nfev += 3
            have_dense = True
            th_l = locate(F[0], y_old[0], left, 0.0, 1.0) if hit_l else 2.0
            th_r = locate(F[0], y_old[0], right, 0.0, 1.0) if hit_r else 2.0
            side = 0 if th_l <= th_r else 1
            t_ev = t_old + min(th_l, th_r) * h
            theta = (t_ev - t_old) / h
            for c in range(n):
                y_ev[c] = dense_eval(F[c], y_old[c], theta)
            status = CONTACT
            t = t_ev
        while i_out < m and t_eval[i_out] <= t:
            if not have_dense:
                _dense(K, t_old, h, y_old, y, plant, code, lp, ys, F)
                nfev += 3
                have_dense = True
            theta = (t_eval[i_out] - t_old) / h
            for c in range(n):
                Y[c, i_out] = dense_eval(F[c], y_old[c], theta)
            i_out += 1
        if status == CONTACT or t >= t_end:
            break
        g_l = g_l_new
        g_r = g_r_new
    return Y, i_out, status, t, t_ev, side, y_ev, nfev
