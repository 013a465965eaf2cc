"""Many trajectories at a stated accuracy: adaptive DOP853 per trajectory, summaries, no step log.

:func:`integrate_batch` integrates each initial condition with its own adaptive DOP853 (the scheme
and step-size control of :class:`scipy.integrate.DOP853`, see :mod:`magfin.integrate.batch_kernel`)
at an absolute error tolerance on the position set by the user, and returns one summary per
trajectory: final state, contact (the run stops when the fin comes within the contact distance of a
magnet, located on the dense output), escape past a saddle of the center's well, extremes of x,
energy drift, the period from upward crossings of the center and the amplitude. Memory is
proportional to what is recorded: the summaries, plus, only when asked, the state on a coarse time
grid (checked against a memory budget before anything is allocated). No step is kept.

Two backends give the same numbers (the same step functions; only the force differs in
rounding):

``"numba"``
    The model's power law compiled in: chunks of trajectories over the numba threads, each
    thread advancing a block of them in lock-step (each with its own step), the paper's law
    (two magnets, exponent 4) through a generated SIMD loop (:mod:`magfin.integrate.batch_kernel`).
    Used
    whenever the model is a power-law model (every :class:`magfin.physics.model.Model` today).
    Work of one chunk (at most one block of trajectories, or ``parallel=False``) runs, when the
    install compiled it, on the same kernel compiled ahead of time (:mod:`magfin.integrate.aot`):
    the same numbers without importing numba, which costs a cold process more than such work.
``"numpy"``
    All trajectories advanced together, each with its own step, the stages evaluated with
    :func:`magfin.physics.model.force` on arrays: the fallback for models whose force laws are not
    :class:`magfin.physics.forcelaw.PowerLaw`, and a check of the compiled force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.core.jsonutil import clean
from magfin.dynamics.equilibria import EquilibriumAnalysis, analyse
from magfin.dynamics.simulate import DEFAULT_CONTACT
from magfin.integrate import aot
from magfin.integrate import kernel_layout as kl
from magfin.integrate.kernel_inputs import chunks, power_law_constants, step_parameters
from magfin.integrate.periodic_runs import periodic_summaries
from magfin.physics.contact import Contact, contact_positions
from magfin.physics.energetics import energy
from magfin.physics.model import MODEL_TERMS, Model, acceleration

#: Default ceiling (bytes) on the optional time-grid output of one call.
DEFAULT_MEMORY_BUDGET = 256e6

_BACKENDS = ("auto", "numba", "numpy")


@dataclass(frozen=True)
class BatchResult:
    """Per-trajectory summaries of a batch run; arrays of shape (n,) unless stated.

    Parameters
    ----------
    x_final, v_final, t_final : ndarray
        State (m, m/s) at the end of the run and its time (s): ``t_end``, or the contact time.
    status : ndarray
        0 finished, 1 stopped at a contact, 2 failed (step-size underflow or ``max_steps``).
    contact_time, contact_x : ndarray
        Time (s) and position (m) of the contact; NaN without one.
    escape_time : ndarray, s
        First time (s) the fin crossed a saddle of the center's well outward; NaN if never or if
        the design has no saddle.
    x_min, x_max : ndarray, m
        Extremes of x over the run (m), turning points located on the dense output.
    energy_drift : ndarray, J/kg
        E(end) - E(0) of the mechanical energy per unit mass (J/kg); the integration error when
        the model is undamped.
    period : ndarray, s
        Mean interval (s) between upward crossings of the center (of x = 0 without a center);
        NaN with fewer than two crossings.
    crossings : ndarray
        Number of those upward crossings.
    steps, rejected, nfev : ndarray
        Accepted steps, rejected steps and the scheme's force evaluations: 12 per attempt and
        3 more per step that builds the dense output (the compiled kernel also recomputes
        such a step's 11 inner stages, which is not counted).
    grid_t : ndarray
        Output times (s), shape (m,), empty unless asked for.
    grid_x, grid_v : ndarray
        State on ``grid_t`` (m, m/s), shape (n, m); NaN after a trajectory stopped.
    backend : str
        "numba" or "numpy".
    x_final_error, v_final_error, period_error, extremes_error : ndarray or None
        Error estimates (m, m/s, s, m) of ``x_final``, ``v_final``, ``period`` and of
        ``x_min``/``x_max`` (the larger), from the same run at a 16 times looser step tolerance
        (:func:`integrate_batch` with ``tolerance``); NaN when only a step tolerance was given.
    tolerance_met : ndarray or None
        True where every error estimate, in metres, is within the asked ``tolerance``; False
        where the refinements (``max_refinements``) or the step budget ran out first: such a
        trajectory is reported, and marked, never silently wrong.
    step_tolerance : ndarray or None, m
        The per-step tolerance (m) each trajectory's reported run used.
    """

    x_final: NDArray[np.float64]
    v_final: NDArray[np.float64]
    t_final: NDArray[np.float64]
    status: NDArray[np.int8]
    contact_time: NDArray[np.float64]
    contact_x: NDArray[np.float64]
    escape_time: NDArray[np.float64]
    x_min: NDArray[np.float64]
    x_max: NDArray[np.float64]
    energy_drift: NDArray[np.float64]
    period: NDArray[np.float64]
    crossings: NDArray[np.int64]
    steps: NDArray[np.int64]
    rejected: NDArray[np.int64]
    nfev: NDArray[np.int64]
    grid_t: NDArray[np.float64]
    grid_x: NDArray[np.float64]
    grid_v: NDArray[np.float64]
    backend: str
    x_final_error: NDArray[np.float64] | None = None
    v_final_error: NDArray[np.float64] | None = None
    period_error: NDArray[np.float64] | None = None
    extremes_error: NDArray[np.float64] | None = None
    tolerance_met: NDArray[np.bool_] | None = None
    step_tolerance: NDArray[np.float64] | None = None

    @property
    def frequency(self) -> NDArray[np.float64]:
        """1/period (Hz)."""
        return np.asarray(1.0 / self.period)

    @property
    def amplitude(self) -> NDArray[np.float64]:
        """Half the peak-to-peak excursion over the run, (x_max - x_min)/2 (m)."""
        return np.asarray(0.5 * (self.x_max - self.x_min))

    def to_dict(self) -> dict[str, Any]:
        """The summaries as JSON data (NaN as None), with ``frequency`` (Hz) and ``amplitude`` (m).

        Returns
        -------
        dict of str to Any
            Each field that is not None, by its name and in its unit (see above).
        """
        out: dict[str, Any] = {f.name: clean(getattr(self, f.name)) for f in fields(self)
                               if f.name != "backend" and getattr(self, f.name) is not None}
        out["backend"] = self.backend
        out["frequency"] = clean(self.frequency)
        out["amplitude"] = clean(self.amplitude)
        return out


#: The terms of the equation of motion both backends integrate (the numba kernel: power laws).
HONOURS = MODEL_TERMS


def grid_bytes(n_trajectories: int, n_times: int) -> int:
    """Bytes of the time-grid output: x and v, float64, per trajectory and time.

    Parameters
    ----------
    n_trajectories, n_times : int

    Returns
    -------
    int, bytes
    """
    return 16 * n_trajectories * n_times


def _check_grid(t_grid: ArrayLike | None, t_end: float, n: int,
                memory_budget: float) -> NDArray[np.float64]:
    if t_grid is None:
        return np.empty(0)
    g = np.atleast_1d(np.asarray(t_grid, dtype=float))
    if g.ndim != 1 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0) \
            or g[0] < 0 or g[-1] > t_end:
        raise MagfinError("t_grid", t_grid if g.size < 8 else f"{g.size} times",
                          f"increasing times within [0, t_end = {t_end:g}] s")
    need = grid_bytes(n, g.size)
    if need > memory_budget:
        raise MagfinError("t_grid", f"{g.size} times x {n} trajectories = {need / 1e6:.1f} MB",
                          f"output within memory_budget = {memory_budget / 1e6:.1f} MB: fewer "
                          "times, fewer trajectories per call, or a larger memory_budget")
    return g


def check_starts(model: Model, x0: NDArray[np.float64], v0: NDArray[np.float64],
                  contact_distance: Contact) -> None:
    """Refuse (MagfinError) starts outside the gap or non-finite velocities, before any work.

    Parameters
    ----------
    model : Model
        Model constants (its magnets bound the gap).
    x0, v0 : ndarray
        Initial positions (m) and velocities (m/s), 1-D.
    contact_distance : float or (float, float), m
        Center-to-center distance (m) at which the fin touches a magnet: a start must be
        farther than that from both.
    """
    lo, hi = model.domain
    a, b = contact_positions(model, contact_distance)
    bad = ~((x0 > a) & (x0 < b))
    if np.any(bad):
        raise MagfinError("initial position", float(x0[np.argmax(bad)]),
                          f"a position between the magnets, {a:.6g} < x < {b:.6g} m (magnets at "
                          f"{lo:g} and {hi:g} m, contact at {a:.6g} and {b:.6g} m)")
    if not np.all(np.isfinite(v0)):
        raise MagfinError("initial velocity", float(v0[np.argmax(~np.isfinite(v0))]),
                          "a finite number (m/s)")


def integrate_batch(model: Model, x0: ArrayLike, v0: ArrayLike = 0.0, t_end: float = 1.0, *,
                    tolerance: float = 1e-9, step_tolerance: float | None = None,
                    max_refinements: int = 6,
                    contact_distance: Contact = DEFAULT_CONTACT,
                    detect_escape: bool = True, t_grid: ArrayLike | None = None,
                    memory_budget: float = DEFAULT_MEMORY_BUDGET, max_steps: int = 1_000_000,
                    backend: str = "auto", parallel: bool = True,
                    analysis: EquilibriumAnalysis | None = None,
                    orbit: bool = True, periodic: bool = True) -> BatchResult:
    """Integrate the unforced model from many initial conditions, each with adaptive DOP853.

    Parameters
    ----------
    model : Model
        Model constants (damping and bias included).
    x0, v0 : array_like
        Initial positions (m) and velocities (m/s), broadcast to one shape, flattened to (n,).
    t_end : float, s
        Duration (s), > 0.
    tolerance : float, m
        The error (m) allowed in what is reported, not per step: ``x_final``, the grid states,
        ``x_min``/``x_max``, and, in metres, ``v_final / omega`` and ``omega A period_error``
        (omega = sqrt(k), A the run's amplitude: the position error the phase error makes).
        Each trajectory runs at two per-step tolerances, tolerance/100 and 16 times tighter;
        their difference is the error estimate of the reported (tighter) run, and trajectories
        whose estimate exceeds ``tolerance`` run again 16 times tighter, up to
        ``max_refinements`` times. DOP853's error at the end scales with its step tolerance to
        a power near 8/9, so the difference overestimates the tighter run's error some ten times
        (``tests/test_batch.py`` checks it bounds the true error against a tight reference near
        the separatrix, near contact and with drag). Unmet: ``tolerance_met`` False.
    step_tolerance : float or None, m
        Instead: one run at this absolute local error tolerance per step on x (m; on v it is
        ``step_tolerance * sqrt(k)`` m/s), with no error estimate (the error fields NaN).
    max_refinements : int
        How many times a trajectory's step tolerance is tightened 16-fold at most.
    contact_distance : float or (float, float), m
        Center-to-center distance (m) at which the fin touches a magnet; the run stops there.
    detect_escape : bool
        Record the first outward crossing of a saddle of the center's well.
    t_grid : array_like or None, s
        Optional increasing output times (s) in [0, t_end]; the state there comes from the dense
        output. Refused (MagfinError naming ``t_grid``) if it needs more than ``memory_budget``.
    memory_budget : float, bytes
        Ceiling (bytes) on the time-grid output.
    max_steps : int
        Accepted steps per trajectory and run before it is given up (status 2).
    backend : str
        "numba" (compiled power law), "numpy" (any force law) or "auto" (numba when the model's
        laws are power laws).
    parallel : bool
        Let the compiled kernel use all numba threads; False for callers already running in
        parallel (Dask tasks, process pools). Work of one lock-step block runs in the calling
        thread either way.
    analysis : EquilibriumAnalysis or None
        ``magfin.dynamics.equilibria.analyse(model)`` (center and saddles), if the caller has it.
    orbit : bool
        Locate each turning point and upward center crossing on the dense output, for
        ``x_min``, ``x_max``, ``period``, ``crossings`` (and ``amplitude``, ``frequency``).
        False skips them (those fields are NaN, ``crossings`` 0), in about three quarters of
        the time, when only the final states, contacts and escapes are wanted
        (``benchmarks/bench_sweep.py``).

    periodic : bool
        For a conservative model (gamma = 0, drag = 0) on the compiled backend without a time
        grid: integrate each bounded orbit over about two periods and take ``x_final`` and
        ``v_final`` from its periodicity (:mod:`magfin.integrate.periodic_runs`), the same
        answers within the same error estimate at a fraction of the steps over a long run.
        False, or with ``step_tolerance``: integrate every step to ``t_end``.

    Returns
    -------
    BatchResult
    """
    t_end = check_finite("t_end", t_end, positive=True, unit="s")
    tolerance = check_finite("tolerance", tolerance, positive=True, unit="m")
    if step_tolerance is not None:
        step_tolerance = check_finite("step_tolerance", step_tolerance, positive=True, unit="m")
    if isinstance(max_refinements, bool) or not isinstance(max_refinements, int) \
            or not 0 <= max_refinements <= 12:
        raise MagfinError("max_refinements", max_refinements, "an integer from 0 to 12")
    contact_positions(model, contact_distance)  # validated: one distance or (left, right), m
    memory_budget = check_finite("memory_budget", memory_budget, positive=True, unit="bytes")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise MagfinError("max_steps", max_steps, "an integer >= 1")
    if backend not in _BACKENDS:
        raise MagfinError("backend", backend, f"one of {', '.join(_BACKENDS)}")
    xa, va = np.broadcast_arrays(np.asarray(x0, dtype=float), np.asarray(v0, dtype=float))
    # copies: a broadcast view (a scalar against a list) is flagged to warn when written, and
    # numba would warn on reading the flag
    xa = np.array(xa.ravel(), dtype=float)
    va = np.array(va.ravel(), dtype=float)
    model.require("integrate_batch", HONOURS)
    check_starts(model, xa, va, contact_distance)
    grid = _check_grid(t_grid, t_end, xa.size, memory_budget)
    constants = power_law_constants(model)
    if backend == "numba" and constants is None:
        raise MagfinError("backend", backend,
                          "'numpy' or 'auto' for a model whose force laws are not power laws")
    use = "numba" if backend == "auto" and constants is not None else backend
    use = "numpy" if use == "auto" else use
    an = analyse(model) if analysis is None else analysis
    cyclic = (periodic and step_tolerance is None and use == "numba" and grid.size == 0
              and model.gamma == 0.0 and model.drag == 0.0)

    def run(idx: NDArray[np.intp] | slice, tau: float) -> BatchResult:
        p = step_parameters(model, t_end, tau, contact_distance, detect_escape, max_steps, an,
                            orbit)
        return _run_once(model, xa[idx], va[idx], p, grid, use, constants, parallel, orbit,
                         cyclic)

    if step_tolerance is not None:
        return run(slice(None), step_tolerance)
    return _refine(run, xa.size, tolerance, max_refinements, math.sqrt(model.k),
                   _TAU_FLOOR * max(abs(p) for p in model.domain))


#: Smallest per-step tolerance (m) relative to the magnets' distance: 64 ulps of a position
#: there; tighter steps only round.
_TAU_FLOOR = 64 * float(np.finfo(float).eps)
#: Loosest per-step tolerance of the first pair of runs (m).
_TAU_START = 1e-9
#: Each refinement tightens the step tolerance this many times.
_REFINE = 16.0
_PER_TRAJECTORY = ("x_final", "v_final", "t_final", "status", "contact_time", "contact_x",
                   "escape_time", "x_min", "x_max", "energy_drift", "period", "crossings",
                   "steps", "rejected", "nfev", "grid_x", "grid_v")


def _differences(a: BatchResult, b: BatchResult, omega: float
                 ) -> tuple[NDArray[np.float64], ...]:
    """Error estimates of ``b`` from the looser run ``a``: x, v, period, extremes (m, m/s, s, m)
    and the position-equivalent of all of them (m)."""
    def diff(u: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
        d = np.abs(u - w)
        both = np.isnan(u) & np.isnan(w)
        return np.where(both, 0.0, np.where(np.isnan(d), np.inf, d))
    ex, ev, ep = diff(a.x_final, b.x_final), diff(a.v_final, b.v_final), diff(a.period, b.period)
    ee = np.maximum(diff(a.x_min, b.x_min), diff(a.x_max, b.x_max))
    if b.grid_x.size:
        eg = np.max(diff(a.grid_x, b.grid_x), axis=1)
        ex = np.maximum(ex, eg)
    amp = np.nan_to_num(0.5 * (b.x_max - b.x_min))
    worst = np.maximum.reduce([ex, ev / omega, ee, omega * amp * ep])
    worst = np.where(a.status != b.status, np.inf, worst)
    return ex, ev, ep, ee, worst


def _refine(run: Any, n: int, tolerance: float, max_refinements: int, omega: float,
            floor: float) -> BatchResult:
    """Two runs, then 16-fold tighter reruns of the trajectories whose estimate is too large."""
    # the first pair's steps: 1/100 of the tolerance, and no looser than 1e-9 m, where DOP853's
    # error is not yet in its asymptotic regime and two runs can agree by chance (measured)
    step = min(tolerance / 100, _TAU_START)
    loose, tight = run(slice(None), step), run(slice(None), step / _REFINE)
    step /= _REFINE  # the reported run's step tolerance
    out = {name: np.array(getattr(tight, name)) for name in _PER_TRAJECTORY}
    keys = ("x", "v", "p", "e", "q")
    err = dict(zip(keys, _differences(loose, tight, omega), strict=True))
    taus = np.full(n, step)
    for _ in range(max_refinements):
        todo = np.flatnonzero((err["q"] > tolerance) & (out["status"] != kl.STATUS_FAILED))
        if todo.size == 0 or step / _REFINE < floor:
            break
        step /= _REFINE
        new = run(todo, step)
        # the estimate of the new run: its difference from the run it replaces
        old = BatchResult(**{name: out[name][todo] for name in _PER_TRAJECTORY},
                          grid_t=tight.grid_t, backend=tight.backend)
        for name, e in zip(keys, _differences(old, new, omega), strict=True):
            err[name][todo] = e
        for name in _PER_TRAJECTORY:
            out[name][todo] = getattr(new, name)
        taus[todo] = step
    met = (err["q"] <= tolerance) & (out["status"] != kl.STATUS_FAILED)
    return BatchResult(**out, grid_t=tight.grid_t, backend=tight.backend,
                       x_final_error=err["x"], v_final_error=err["v"], period_error=err["p"],
                       extremes_error=err["e"], tolerance_met=met, step_tolerance=taus)


def _run_once(model: Model, xa: NDArray[np.float64], va: NDArray[np.float64],
              p: NDArray[np.float64], grid: NDArray[np.float64], use: str,
              constants: tuple[NDArray[np.float64], NDArray[np.float64], float] | None,
              parallel: bool, orbit: bool, periodic: bool) -> BatchResult:
    """One run of every start at the step parameters ``p`` (batch_kernel.P_*); ``periodic``:
    through :func:`magfin.integrate.periodic_runs.periodic_summaries`."""
    n = xa.size
    gx = np.empty((n, grid.size))
    gv = np.empty((n, grid.size))

    def kernel(x: NDArray[np.float64], v: NDArray[np.float64], te: NDArray[np.float64],
               q: NDArray[np.float64]) -> NDArray[np.float64]:
        S = np.empty((x.size, kl.N_SUMMARY))
        _kernel(x, v, te, q, grid, S, gx, gv, constants, parallel)
        return S

    if use != "numba":
        S = np.empty((n, kl.N_SUMMARY))
        _run_numpy(model, xa, va, p, grid, S, gx, gv)
    elif periodic:
        S = periodic_summaries(kernel, xa, va, float(p[kl.P_TEND]), p)
    else:
        S = kernel(xa, va, np.full(n, p[kl.P_TEND]), p)
    if not orbit:
        S[:, [kl.S_XMIN, kl.S_XMAX]] = np.nan
    return _result(S, grid, gx, gv, use)


def _kernel(xa: NDArray[np.float64], va: NDArray[np.float64], te: NDArray[np.float64],
            p: NDArray[np.float64], grid: NDArray[np.float64], S: NDArray[np.float64],
            gx: NDArray[np.float64], gv: NDArray[np.float64],
            constants: tuple[NDArray[np.float64], NDArray[np.float64], float] | None,
            parallel: bool) -> None:
    """The compiled kernel over every start: all numba threads, or one chunk on the module
    compiled ahead of time (:mod:`magfin.integrate.aot`) when it is built."""
    assert constants is not None
    cs, xs, _ = constants
    n = xa.size
    if parallel and n > kl.BLOCK:
        from magfin.integrate import batch_kernel as bk

        bk.kernel_parallel(xa, va, te, p, cs, xs, grid, S, gx, gv, kl.chunk_bounds(n, chunks(n)))
        return
    # one chunk (or asked serial): the compiled module, if built, spares numba's import
    args = (xa, va, te, p, cs, xs, grid, S, gx, gv, kl.chunk_bounds(n, 1))
    compiled = aot.serial_kernel()
    if compiled is not None:
        aot.call_serial(compiled, *args)
    else:
        from magfin.integrate import batch_kernel as bk

        bk.kernel_serial(*args)


def _run_numpy(model: Model, x0: NDArray[np.float64], v0: NDArray[np.float64],
               p: NDArray[np.float64], grid: NDArray[np.float64], S: NDArray[np.float64],
               gx: NDArray[np.float64], gv: NDArray[np.float64]) -> None:
    """All trajectories in lock-step, each with its own step; stages through model.force."""
    from magfin.integrate import numpy_steps as ns

    def acc(x: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(acceleration(model, x, v), dtype=float)

    n = x0.size
    X, V, T = x0.copy(), v0.copy(), np.zeros(n)
    FV = acc(X, V)
    H0, H = np.empty(n), np.empty(n)
    ns.start_all(S, X, V, FV, p, grid, gx, gv, H0)
    ns.first_steps(X, V, FV, acc(X + H0 * V, V + H0 * FV), H0, p, H)
    rejected = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    FX = V.copy()
    while True:
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        ns.clip_steps(idx, T, H, p)
        m = idx.size
        Kx, Kv = np.empty((m, ns.N_EXT)), np.empty((m, ns.N_EXT))
        Kx[:, 0], Kv[:, 0] = FX[idx], FV[idx]
        xs_, vs_ = np.empty(m), np.empty(m)
        for s in range(1, ns.N_EXT):
            ns.stage_inputs(s, idx, X, V, H, Kx, Kv, xs_, vs_)
            Kx[:, s], Kv[:, s] = vs_, acc(xs_, vs_)
        ns.finish_attempts(idx, S, T, X, V, FX, FV, H, rejected, Kx, Kv, p, grid, gx, gv,
                           done)
    S[:, kl.S_ENERGY_DRIFT] = energy(model, S[:, kl.S_X], S[:, kl.S_V]) - energy(model, x0, v0)


def _result(S: NDArray[np.float64], grid: NDArray[np.float64], gx: NDArray[np.float64],
            gv: NDArray[np.float64], backend: str) -> BatchResult:
    nc = S[:, kl.S_CROSS_N]
    with np.errstate(invalid="ignore", divide="ignore"):
        period = np.where(nc >= 2, (S[:, kl.S_CROSS_LAST] - S[:, kl.S_CROSS_FIRST]) / (nc - 1),
                          np.nan)
    return BatchResult(
        x_final=S[:, kl.S_X].copy(), v_final=S[:, kl.S_V].copy(), t_final=S[:, kl.S_T].copy(),
        status=S[:, kl.S_STATUS].astype(np.int8), contact_time=S[:, kl.S_CONTACT_T].copy(),
        contact_x=S[:, kl.S_CONTACT_X].copy(), escape_time=S[:, kl.S_ESCAPE_T].copy(),
        x_min=S[:, kl.S_XMIN].copy(), x_max=S[:, kl.S_XMAX].copy(),
        energy_drift=S[:, kl.S_ENERGY_DRIFT].copy(), period=period,
        crossings=nc.astype(np.int64), steps=S[:, kl.S_STEPS].astype(np.int64),
        rejected=S[:, kl.S_REJECTED].astype(np.int64), nfev=S[:, kl.S_NFEV].astype(np.int64),
        grid_t=grid, grid_x=gx, grid_v=gv, backend=backend)
