"""The numpy backend's bookkeeping in :mod:`magfin.integrate.batch`: the compiled kernel's own
step functions (:mod:`magfin.integrate.dop853_step`) and record
(:mod:`magfin.integrate.trajectory_record`) over arrays of trajectories whose stages numpy
evaluated (any force law), so that both backends share every step's arithmetic but the force.
"""

from __future__ import annotations

import numpy as np

from magfin.core.jit import jit
from magfin.integrate.dop853_step import (
    N_EXT,
    N_STAGES,
    control,
    dense,
    error_norm,
    initial_h,
    initial_h0,
    min_step,
    new_state,
    stage_state,
)
from magfin.integrate.kernel_layout import (
    P_ATOL_V,
    P_ATOL_X,
    P_MAX_STEP,
    P_MAX_STEPS,
    P_RTOL,
    P_TEND,
    S_NFEV,
    S_REJECTED,
    S_STATUS,
    S_STEPS,
    STATUS_FAILED,
)
from magfin.integrate.trajectory_record import record, start_row


@jit()
def finish_attempts(idx: np.ndarray, S: np.ndarray, T: np.ndarray, X: np.ndarray,
                    V: np.ndarray, FX: np.ndarray, FV: np.ndarray, H: np.ndarray,
                    REJ: np.ndarray, Kx: np.ndarray, Kv: np.ndarray, p: np.ndarray,
                    grid: np.ndarray, gx: np.ndarray, gv: np.ndarray, done: np.ndarray) -> None:
    """The numpy backend's per-attempt bookkeeping, with the kernel's own step functions.

    ``Kx, Kv`` (len(idx), 16) hold all stages (extended ones included) of each active
    trajectory's attempt with step ``H``; accepted steps are recorded (and their last stage kept
    in ``FX, FV`` as the next step's first), rejected ones shrink ``H``.
    """
    Fx = np.empty(7)
    Fv = np.empty(7)
    for j in range(idx.size):
        i = idx[j]
        x, v, h = X[i], V[i], H[i]
        kx = Kx[j]
        kv = Kv[j]
        xn, vn = new_state(x, v, kx, kv, h)
        err = error_norm(x, v, xn, vn, kx, kv, h, p[P_ATOL_X], p[P_ATOL_V], p[P_RTOL])
        accepted, h_next = control(err, h, REJ[i])
        S[i, S_NFEV] += N_EXT
        if not accepted:
            REJ[i] = True
            S[i, S_REJECTED] += 1
            H[i] = h_next
            if h_next < min_step(T[i]):
                S[i, S_STATUS] = STATUS_FAILED
                done[i] = True
            continue
        REJ[i] = False
        dense(kx, kv, h, x, v, xn, vn, Fx, Fv)
        stop = record(S, i, T[i], h, x, v, xn, vn, Fx, Fv, p, grid, gx, gv)
        T[i] = T[i] + h
        X[i], V[i] = xn, vn
        FX[i], FV[i] = kx[N_STAGES], kv[N_STAGES]
        H[i] = h_next
        if stop or T[i] >= p[P_TEND] or S[i, S_STEPS] >= p[P_MAX_STEPS]:
            done[i] = True
            if not stop and T[i] < p[P_TEND]:
                S[i, S_STATUS] = STATUS_FAILED


@jit()
def start_all(S: np.ndarray, X: np.ndarray, V: np.ndarray, FV: np.ndarray, p: np.ndarray,
              grid: np.ndarray, gx: np.ndarray, gv: np.ndarray, H0: np.ndarray) -> None:
    """numpy backend: summary rows at t = 0 and the trial steps h0, given f0 = (V, FV)."""
    for i in range(X.size):
        start_row(S, i, X[i], V[i], grid, gx, gv)
        H0[i] = initial_h0(X[i], V[i], V[i], FV[i], p[P_TEND], p[P_ATOL_X], p[P_ATOL_V],
                           p[P_RTOL])
        S[i, S_NFEV] = 2


@jit()
def first_steps(X: np.ndarray, V: np.ndarray, FV: np.ndarray, F1V: np.ndarray, H0: np.ndarray,
                p: np.ndarray, H: np.ndarray) -> None:
    """numpy backend: the initial steps, given f1 at y + h0 f0."""
    for i in range(X.size):
        H[i] = initial_h(X[i], V[i], V[i], FV[i], V[i] + H0[i] * FV[i], F1V[i], H0[i],
                         p[P_TEND], p[P_ATOL_X], p[P_ATOL_V], p[P_RTOL], p[P_MAX_STEP])


@jit()
def clip_steps(idx: np.ndarray, T: np.ndarray, H: np.ndarray, p: np.ndarray) -> None:
    """numpy backend: the step each active trajectory attempts (kernel's min-step and end rule)."""
    for i in idx:
        h = min(max(H[i], min_step(T[i])), p[P_MAX_STEP])
        H[i] = min(T[i] + h, p[P_TEND]) - T[i]


@jit()
def stage_inputs(s: int, idx: np.ndarray, X: np.ndarray, V: np.ndarray, H: np.ndarray,
                 Kx: np.ndarray, Kv: np.ndarray, xs_out: np.ndarray, vs_out: np.ndarray) -> None:
    """numpy backend: the states where stage ``s`` is evaluated (stage 12 at the new state)."""
    for j in range(idx.size):
        i = idx[j]
        if s == N_STAGES:
            xs_out[j], vs_out[j] = new_state(X[i], V[i], Kx[j], Kv[j], H[i])
        else:
            xs_out[j], vs_out[j] = stage_state(s, X[i], V[i], Kx[j], Kv[j], H[i])
