"""Compiled pieces of the batched DOP853 integrator (numba): one step's arithmetic, events, kernel.

The scheme is Dormand and Prince's DOP853 as :class:`scipy.integrate.DOP853` implements it (same
tableau, taken from scipy; same error norm, step-size controller, initial-step rule and
7th-order dense output; the controller's power err^(-1/8) is taken as three square roots),
written for scalar trajectories ``(x, v)``. Each trajectory has its own step; nothing per step
is stored: each accepted step updates a summary row (see the ``S_*`` column indices) and, when
asked, writes the dense output at the user's grid times that fall inside it.

The compiled kernel gives each thread chunks of trajectories and advances a block of them
(``BLOCK``) in lock-step, one attempt of all of them at a time, a finished trajectory's slot
taken by the next of the chunk. For the paper's force law the attempt is the generated, SIMD
loop of :mod:`magfin.integrate.dop853_block`; for any other exponent or number of magnets it is
:func:`attempt_general`, the same arithmetic through the scalar functions of
:mod:`magfin.integrate.dop853_step`; each trajectory's summary row is kept by
:mod:`magfin.integrate.trajectory_record`.

The dense output costs three extra stages (and, in the compiled kernel, which does not keep a
step's stages, those stages again), so it is built only for steps that contain something to
locate: a grid time, the first upward crossing of the reference position (for the period), a
turning point (v = 0, for the extremes), a contact or an escape; ``P_ORBIT = 0`` drops the
crossings and turning points. The later crossings are only counted, and the step of the latest
kept, until the run ends: the period needs only the last one's time, which
:func:`locate_last_crossing` then takes from that step's dense output (the same numbers as
locating every crossing, at one dense output per run instead of one per period).

Caching: the functions are compiled with ``cache=True`` when numba finds a writable cache
directory (next to this file, else numba's user-wide cache, or ``NUMBA_CACHE_DIR`` if set); when
it finds none, decorating with ``cache=True`` raises, and they are compiled without a cache.
numba checks a cached function against its own file only; :mod:`magfin.core.kernel_cache` drops
every kernel's entries when any of their sources (:mod:`magfin.core.jit`,
:mod:`magfin.integrate.dop853_step`, :mod:`magfin.integrate.trajectory_record`,
:mod:`magfin.integrate.dop853_block`, ...) changed.
"""

from __future__ import annotations

import numba
import numpy as np

from magfin.core.jit import jit
from magfin.integrate.dop853_block import attempt_paper, dense_paper
from magfin.integrate.dop853_step import (
    N_EXT,
    N_STAGES,
    accel,
    control,
    dense,
    error_norm,
    initial_h,
    initial_h0,
    locate,
    min_step,
    new_state,
    potential,
    stage_state,
)
from magfin.integrate.kernel_layout import (
    BLOCK,
    N_SUMMARY,
    P_ALPHA,
    P_ATOL_V,
    P_ATOL_X,
    P_DRAG,
    P_GAMMA,
    P_K,
    P_MAX_STEP,
    P_MAX_STEPS,
    P_ORBIT,
    P_RTOL,
    P_XREF,
    S_CROSS_LAST,
    S_CROSS_N,
    S_ENERGY_DRIFT,
    S_NFEV,
    S_REJECTED,
    S_STATUS,
    S_STEPS,
    S_V,
    S_X,
    STATUS_FAILED,
)
from magfin.integrate.numba_blas import preload_cython_blas
from magfin.integrate.trajectory_record import (
    needs_dense,
    record,
    record_plain,
    start_row,
)

# before numba loads its CPU target (the first call of a kernel): scipy.linalg's cython_blas
# without the rest of scipy.linalg (0.2 s of a cold process; see magfin.integrate.numba_blas)
preload_cython_blas()

# Rows of a block's attempt input and output arrays (IN, OUT).
IN_X, IN_V, IN_H, IN_FX, IN_FV = 0, 1, 2, 3, 4
OUT_X, OUT_V, OUT_FV, OUT_ERR = 0, 1, 2, 3
N_IN, N_OUT = 5, 4


@jit(inline="always")
def stages(first: int, stop: int, x: float, v: float, h: float, Kx: np.ndarray, Kv: np.ndarray,
           k: float, g: float, dr: float, alpha: float, cs: np.ndarray, xs: np.ndarray) -> None:
    """Stages ``first..stop-1`` (not 12, the new state's) of a step (x, v, h) into Kx, Kv,
    given the ones before."""
    for s in range(first, stop):
        xq, vq = stage_state(s, x, v, Kx, Kv, h)
        Kx[s] = vq
        Kv[s] = accel(xq, vq, k, g, dr, alpha, cs, xs)


@jit(inline="always")
def step_stages(x: float, v: float, h: float, fx: float, fv: float, Kx: np.ndarray,
                Kv: np.ndarray, k: float, g: float, dr: float, alpha: float, cs: np.ndarray,
                xs: np.ndarray) -> tuple[float, float]:
    """Stages 0..12 of the step (x, v, h) with f0 = (fx, fv) into Kx, Kv; returns the
    8th-order state (x, v) at which stage 12 is taken."""
    Kx[0] = fx
    Kv[0] = fv
    stages(1, N_STAGES, x, v, h, Kx, Kv, k, g, dr, alpha, cs, xs)
    xn, vn = new_state(x, v, Kx, Kv, h)
    Kx[N_STAGES] = vn
    Kv[N_STAGES] = accel(xn, vn, k, g, dr, alpha, cs, xs)
    return xn, vn


@jit(error_model="numpy")
def attempt_general(IN: np.ndarray, OUT: np.ndarray, n: int, k: float, g: float, dr: float,
                    alpha: float,
                    cs: np.ndarray, xs: np.ndarray, atx: float, atv: float, rtol: float) -> None:
    """One attempt of trajectories 0..n-1 of a block, any exponent and number of magnets.

    The layout (rows ``IN_*``, ``OUT_*``) of :func:`magfin.integrate.dop853_block.attempt_paper`,
    which gives the same bits for the paper's law, through the scalar step functions.
    """
    kx = np.empty(N_EXT)
    kv = np.empty(N_EXT)
    for j in range(n):
        x, v, h = IN[IN_X, j], IN[IN_V, j], IN[IN_H, j]
        xn, vn = step_stages(x, v, h, IN[IN_FX, j], IN[IN_FV, j], kx, kv, k, g, dr, alpha, cs,
                             xs)
        OUT[OUT_X, j] = xn
        OUT[OUT_V, j] = vn
        OUT[OUT_FV, j] = kv[N_STAGES]
        OUT[OUT_ERR, j] = error_norm(x, v, xn, vn, kx, kv, h, atx, atv, rtol)


@jit(error_model="numpy")
def dense_general(IN: np.ndarray, FD: np.ndarray, n: int, k: float, g: float, dr: float,
                  alpha: float,
                  cs: np.ndarray, xs: np.ndarray) -> None:
    """The dense-output sums of accepted steps 0..n-1, any exponent and number of magnets: the
    layout (and, for the paper's law, the bits) of
    :func:`magfin.integrate.dop853_block.dense_paper`."""
    kx = np.empty(N_EXT)
    kv = np.empty(N_EXT)
    Fx = np.empty(7)
    Fv = np.empty(7)
    for j in range(n):
        x, v, h = IN[IN_X, j], IN[IN_V, j], IN[IN_H, j]
        xn, vn = step_stages(x, v, h, IN[IN_FX, j], IN[IN_FV, j], kx, kv, k, g, dr, alpha, cs,
                             xs)
        stages(N_STAGES + 1, N_EXT, x, v, h, kx, kv, k, g, dr, alpha, cs, xs)
        dense(kx, kv, h, x, v, xn, vn, Fx, Fv)
        for i in range(4):
            FD[i, j] = Fx[3 + i]
            FD[4 + i, j] = Fv[3 + i]


@jit(inline="always")
def dense_from_sums(x: float, v: float, xn: float, vn: float, fx: float, fv: float, fvn: float,
                    h: float, FD: np.ndarray, q: int, Fx: np.ndarray, Fv: np.ndarray) -> None:
    """The 7 dense-output coefficients of :func:`dense` from the step's ends (x, v, f at both)
    and its sums (column ``q`` of FD)."""
    Fx[0] = xn - x
    Fv[0] = vn - v
    Fx[1] = h * fx - Fx[0]
    Fv[1] = h * fv - Fv[0]
    Fx[2] = 2 * Fx[0] - h * (vn + fx)
    Fv[2] = 2 * Fv[0] - h * (fvn + fv)
    for i in range(4):
        Fx[3 + i] = FD[i, q]
        Fv[3 + i] = FD[4 + i, q]


@jit(inline="always")
def slot_start(j: int, x: float, v: float, t_end: float, p: np.ndarray, cs: np.ndarray,
               xs: np.ndarray, grid: np.ndarray, SL: np.ndarray, GX: np.ndarray,
               GV: np.ndarray, IN: np.ndarray, T: np.ndarray, TN: np.ndarray, TE: np.ndarray,
               E0: np.ndarray, MS: np.ndarray, REJ: np.ndarray) -> None:
    """Put a run from (x, v) at t = 0 to ``t_end`` (s) in slot ``j``: summary row, f0,
    scipy's first step."""
    k, g, dr, a = p[P_K], p[P_GAMMA], p[P_DRAG], p[P_ALPHA]
    atx, atv, rtol = p[P_ATOL_X], p[P_ATOL_V], p[P_RTOL]
    TE[j] = t_end
    start_row(SL, j, x, v, grid, GX, GV)
    E0[j] = 0.5 * v * v + potential(x, k, a, cs, xs)
    fx, fv = v, accel(x, v, k, g, dr, a, cs, xs)
    h0 = initial_h0(x, v, fx, fv, t_end, atx, atv, rtol)
    f1v = accel(x + h0 * fx, v + h0 * fv, k, g, dr, a, cs, xs)
    h_abs = initial_h(x, v, fx, fv, v + h0 * fv, f1v, h0, t_end, atx, atv, rtol,
                      p[P_MAX_STEP])
    SL[j, S_NFEV] = 2
    ms = min_step(0.0)
    MS[j] = ms
    T[j] = 0.0
    TN[j] = min(min(max(h_abs, ms), p[P_MAX_STEP]), t_end)
    IN[IN_X, j] = x
    IN[IN_V, j] = v
    IN[IN_H, j] = TN[j]
    IN[IN_FX, j] = fx
    IN[IN_FV, j] = fv
    REJ[j] = False


@jit(inline="always")
def locate_last_crossing(j: int, PC: np.ndarray, SL: np.ndarray, p: np.ndarray, paper: bool,
                         cs: np.ndarray, xs: np.ndarray, IN1: np.ndarray, FD1: np.ndarray,
                         Fx: np.ndarray, Fv: np.ndarray) -> None:
    """The time of the upward crossing in the step kept in column ``j`` of PC (rows t, h, x,
    v, f0 = (v, a), x and v at its end, a there) into ``SL[j, S_CROSS_LAST]``: the step's dense
    output (three more stages) and the root :func:`magfin.integrate.trajectory_record.record`
    finds."""
    k, g, dr, a = p[P_K], p[P_GAMMA], p[P_DRAG], p[P_ALPHA]
    t, h, x, v = PC[0, j], PC[1, j], PC[2, j], PC[3, j]
    IN1[IN_X, 0] = x
    IN1[IN_V, 0] = v
    IN1[IN_H, 0] = h
    IN1[IN_FX, 0] = PC[4, j]
    IN1[IN_FV, 0] = PC[5, j]
    if paper:
        dense_paper(IN1, FD1, 1, k, g, dr, cs[0], xs[0], cs[1], xs[1])
    else:
        dense_general(IN1, FD1, 1, k, g, dr, a, cs, xs)
    dense_from_sums(x, v, PC[6, j], PC[7, j], PC[4, j], PC[5, j], PC[8, j], h, FD1, 0, Fx, Fv)
    SL[j, S_CROSS_LAST] = t + locate(Fx, x, p[P_XREF], 0.0, 1.0) * h
    SL[j, S_NFEV] += N_EXT - N_STAGES - 1


def _run_chunk(first: int, last: int, x0: np.ndarray, v0: np.ndarray, te: np.ndarray,
               p_in: np.ndarray,
               cs_in: np.ndarray, xs_in: np.ndarray, grid_in: np.ndarray, S: np.ndarray,
               gx: np.ndarray, gv: np.ndarray) -> None:
    """Trajectories ``first:last``, a block of them at a time in lock-step.

    Each pass makes one attempt of every slot's trajectory (each with its own step), then
    accepts or rejects each, records the accepted steps and starts the next trajectory of the
    chunk in the slot of one that ended; once the chunk is used up, the slots still running are
    packed to the front, so that the attempt runs over them only. Everything the loop touches is
    the thread's own (the constants are copied in, summaries and grid rows kept per slot and
    copied out when a run ends): arrays shared between threads would have their reference counts
    updated by every thread at every step.
    """
    p = p_in.copy()
    cs = cs_in.copy()
    xs = xs_in.copy()
    grid = grid_in.copy()
    k, g, dr, a = p[P_K], p[P_GAMMA], p[P_DRAG], p[P_ALPHA]
    atx, atv, rtol = p[P_ATOL_X], p[P_ATOL_V], p[P_RTOL]
    max_step, max_steps = p[P_MAX_STEP], p[P_MAX_STEPS]
    paper = a == 4.0 and cs.size == 2
    nb = min(BLOCK, last - first)
    SL = np.empty((nb, N_SUMMARY))
    GX = np.empty((nb, grid.size))
    GV = np.empty((nb, grid.size))
    IN = np.empty((N_IN, nb))
    OUT = np.empty((N_OUT, nb))
    T, TN, TE, E0, MS = np.empty(nb), np.empty(nb), np.empty(nb), np.empty(nb), np.empty(nb)
    REJ = np.zeros(nb, dtype=np.bool_)
    ACC = np.zeros(nb, dtype=np.bool_)
    IDX = np.empty(nb, dtype=np.int64)
    DQ = np.empty(nb, dtype=np.int64)
    HN = np.empty(nb)
    IN2 = np.empty((N_IN, nb))
    FD = np.empty((8, nb))
    Fx, Fv = np.empty(7), np.empty(7)
    orbit, xref = p[P_ORBIT] != 0.0, p[P_XREF]
    PEND = np.zeros(nb, dtype=np.bool_)  # a later crossing's step awaits its location
    PC = np.empty((9, nb))  # that step: t, h, x, v, f0 = (v, a), x and v at its end, a there
    IN1 = np.empty((N_IN, 1))
    FD1 = np.empty((8, 1))
    nxt = first
    for j in range(nb):
        slot_start(j, x0[nxt], v0[nxt], te[nxt], p, cs, xs, grid, SL, GX, GV, IN, T, TN, TE, E0,
                   MS, REJ)
        PEND[j] = False
        IDX[j] = nxt
        nxt += 1
    active = nb
    while active > 0:
        if paper:
            attempt_paper(IN, OUT, active, k, g, dr, cs[0], xs[0], cs[1], xs[1], atx, atv, rtol)
        else:
            attempt_general(IN, OUT, active, k, g, dr, a, cs, xs, atx, atv, rtol)
        nd = 0  # accept or reject each attempt; gather the accepted steps that need a dense output
        for j in range(active):
            accepted, h_next = control(OUT[OUT_ERR, j], abs(IN[IN_H, j]), REJ[j])
            HN[j] = h_next
            ACC[j] = accepted
            DQ[j] = -1
            if not accepted:
                continue
            if needs_dense(SL, j, T[j], IN[IN_H, j], IN[IN_X, j], IN[IN_V, j], OUT[OUT_X, j],
                           OUT[OUT_V, j], p, grid):
                DQ[j] = nd
                for r in range(N_IN):
                    IN2[r, nd] = IN[r, j]
                nd += 1
        if nd > 0:  # their sixteen stages, all at once
            if paper:
                dense_paper(IN2, FD, nd, k, g, dr, cs[0], xs[0], cs[1], xs[1])
            else:
                dense_general(IN2, FD, nd, k, g, dr, a, cs, xs)
        ended_runs = 0
        for j in range(active):
            t, x, v, h = T[j], IN[IN_X, j], IN[IN_V, j], IN[IN_H, j]
            h_next = HN[j]
            ended = False
            if not ACC[j]:
                REJ[j] = True
                SL[j, S_REJECTED] += 1
                if h_next < MS[j]:  # the step size underflowed
                    SL[j, S_STATUS] = STATUS_FAILED
                    ended = True
                else:
                    TN[j] = min(t + h_next, TE[j])
                    IN[IN_H, j] = TN[j] - t
            else:
                xn, vn = OUT[OUT_X, j], OUT[OUT_V, j]
                q = DQ[j]
                if q >= 0:
                    SL[j, S_NFEV] += N_EXT - N_STAGES - 1
                    dense_from_sums(x, v, xn, vn, IN[IN_FX, j], IN[IN_FV, j], OUT[OUT_FV, j],
                                    h, FD, q, Fx, Fv)
                    crossings = SL[j, S_CROSS_N]
                    ended = record(SL, j, t, h, x, v, xn, vn, Fx, Fv, p, grid, GX, GV)
                    if SL[j, S_CROSS_N] != crossings:  # located here: the latest one
                        PEND[j] = False
                else:
                    if orbit and x < xref <= xn:  # a later crossing: counted, its step kept
                        SL[j, S_CROSS_N] += 1
                        PEND[j] = True
                        PC[0, j], PC[1, j], PC[2, j], PC[3, j] = t, h, x, v
                        PC[4, j], PC[5, j] = IN[IN_FX, j], IN[IN_FV, j]
                        PC[6, j], PC[7, j], PC[8, j] = xn, vn, OUT[OUT_FV, j]
                    record_plain(SL, j, t + h, xn, vn)
                if not ended:
                    tn = TN[j]
                    T[j] = tn
                    IN[IN_X, j] = xn
                    IN[IN_V, j] = vn
                    IN[IN_FX, j] = vn
                    IN[IN_FV, j] = OUT[OUT_FV, j]
                    REJ[j] = False
                    if tn >= TE[j]:
                        ended = True
                    elif SL[j, S_STEPS] >= max_steps:
                        SL[j, S_STATUS] = STATUS_FAILED
                        ended = True
                    else:
                        ms = min_step(tn)
                        MS[j] = ms
                        TN[j] = min(tn + min(max(h_next, ms), max_step), TE[j])
                        IN[IN_H, j] = TN[j] - tn
            if not ended:
                continue
            if PEND[j]:
                locate_last_crossing(j, PC, SL, p, paper, cs, xs, IN1, FD1, Fx, Fv)
                PEND[j] = False
            SL[j, S_ENERGY_DRIFT] = (0.5 * SL[j, S_V] ** 2 + potential(SL[j, S_X], k, a, cs, xs)
                                     - E0[j])
            SL[j, S_NFEV] += N_STAGES * (SL[j, S_STEPS] + SL[j, S_REJECTED])
            i = IDX[j]
            S[i, :] = SL[j, :]
            gx[i, :] = GX[j, :]
            gv[i, :] = GV[j, :]
            if nxt < last:
                slot_start(j, x0[nxt], v0[nxt], te[nxt], p, cs, xs, grid, SL, GX, GV, IN, T, TN,
                           TE, E0, MS, REJ)
                PEND[j] = False
                IDX[j] = nxt
                nxt += 1
            else:
                IDX[j] = -1
                ended_runs += 1
        if ended_runs > 0:  # pack the running slots to the front
            w = 0
            for j in range(active):
                if IDX[j] < 0:
                    continue
                if w != j:
                    IN[:, w] = IN[:, j]
                    T[w], TN[w], TE[w], E0[w], MS[w] = T[j], TN[j], TE[j], E0[j], MS[j]
                    REJ[w], IDX[w] = REJ[j], IDX[j]
                    PEND[w] = PEND[j]
                    PC[:, w] = PC[:, j]
                    SL[w, :] = SL[j, :]
                    GX[w, :] = GX[j, :]
                    GV[w, :] = GV[j, :]
                w += 1
            active = w


_run_chunk_jit = jit()(_run_chunk)


def _kernel_parallel(x0: np.ndarray, v0: np.ndarray, te: np.ndarray, p: np.ndarray,
                     cs: np.ndarray,
                     xs: np.ndarray, grid: np.ndarray, S: np.ndarray, gx: np.ndarray,
                     gv: np.ndarray, bounds: np.ndarray) -> None:
    for c in numba.prange(bounds.size - 1):
        if bounds[c + 1] > bounds[c]:
            _run_chunk_jit(bounds[c], bounds[c + 1], x0, v0, te, p, cs, xs, grid, S, gx, gv)


def _kernel_serial(x0: np.ndarray, v0: np.ndarray, te: np.ndarray, p: np.ndarray,
                   cs: np.ndarray,
                   xs: np.ndarray, grid: np.ndarray, S: np.ndarray, gx: np.ndarray,
                   gv: np.ndarray, bounds: np.ndarray) -> None:
    for c in range(bounds.size - 1):
        if bounds[c + 1] > bounds[c]:
            _run_chunk_jit(bounds[c], bounds[c + 1], x0, v0, te, p, cs, xs, grid, S, gx, gv)


#: Chunks over all numba threads; and the same chunks in the calling thread (for callers that
#: are themselves run in parallel, e.g. Dask tasks, where nested numba parallelism is not
#: supported). Two functions, not one compiled twice: numba's cache keys a function by its name
#: and signature, not by ``parallel``, and would hand one version's machine code to the other.
kernel_parallel = jit(parallel=True)(_kernel_parallel)
kernel_serial = jit(nogil=True)(_kernel_serial)
