"""Builds evaluated one by one through the one path, where no composition follows the spreads.

:func:`magfin.studies.tolerance.tolerance` composes the builds' constants and follows a magnet
whose law changes shape with a bank of tables (:mod:`magfin.studies.tolerance_banks`). Two cases
have no such bank: three or more shape dimensions on one magnet (the radius and length of a
magnet and the fin magnet's size: a tensor grid of 9^3 exact-law tables, each of its 729 laws
evaluated at every step of every build), and under the magpylib law the fin magnet's size
(getFT's mesh of it jumps with its proportions: :mod:`magfin.studies.tolerance_magpylib`). Those
studies make every build through the one path (:func:`magfin.studies.tolerance_dimensions.build`,
its own force tables) and analyse it (:func:`magfin.dynamics.equilibria.analyse`): exact by
construction, at the one path's cost per build (:data:`BUILD_S`), which the CPU budget checks
before the first build.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.dynamics.equilibria import analyse
from magfin.studies import tolerance_dimensions as tdim
from magfin.studies import tolerance_magpylib as tmag

if TYPE_CHECKING:
    from magfin.design import Design

FloatArray = NDArray[np.float64]
Dimension = Any

#: CPU-seconds of one build through the one path and analyse(): the dipole law 4.5 ms, the exact
#: law 57 ms (its two tables; docs/tolerance.md, "Speed and limits"), magpylib's two tables of
#: :data:`magfin.studies.tolerance_magpylib.MAGPYLIB_TABLE_S` each.
BUILD_S = {"dipole": 0.0045, "exact": 0.057, "magpylib": 2 * tmag.MAGPYLIB_TABLE_S + 0.06}
#: CPU-seconds :func:`at_amplitude` adds to a build (the orbit's period, loss and the coil's
#: least k_f: 0.135-0.142 CPU-s measured on the paper's design, dipole and exact laws).
AMPLITUDE_S = 0.15
#: The dimensions that change a magnet's law's shape (the fin magnet's change every magnet's).
SHAPE = ("magnets.radius", "magnets.length", "fin_magnet.radius", "fin_magnet.length")
#: Shape dimensions of one magnet a bank follows (two: a 17 x 17 grid at most).
MAX_BANK_DIMS = 2


def needs_direct(design: Design, dims: tuple[Dimension, ...]) -> bool:
    """Whether no bank follows the spreads (module docstring): build by build instead.

    Parameters
    ----------
    design : Design
        The nominal design.
    dims : tuple of Dimension
        The sample dimensions.

    Returns
    -------
    bool
    """
    if design.force_law == "dipole":
        return False
    if design.force_law == "magpylib":
        loose = tdim.relaxed(tmag.proxy(design))
        try:
            for d in dims:
                tmag.shape_terms(loose, d, d.nominal + (1e-3 * d.nominal if d.spread.relative
                                                        else 1e-6))
        except MagfinError:
            return True
    fin = sum(d.label.startswith("fin_magnet.") and d.label in SHAPE for d in dims)
    for side in ("left", "right"):
        own = sum(d.label.endswith("." + side) and d.label.rsplit(".", 1)[0] in SHAPE
                  for d in dims)
        if fin + own > MAX_BANK_DIMS:
            return True
    return False


def direct_seconds(design: Design, samples: int, evaluated: int, *,
                   budget: float | None = None, amplitude: bool = False) -> float:
    """Refuse, before the first build, a build-by-build study beyond the CPU budget, naming
    ``--samples`` and the most that fit.

    Parameters
    ----------
    design : Design
        The nominal design (its force law sets the cost per build, :data:`BUILD_S`).
    samples : int
        Builds drawn.
    evaluated : int
        Builds evaluated in all (``samples`` plus the Sobol matrices').
    budget : float or None, s
        The budget; None: :func:`magfin.studies.tolerance_magpylib.max_seconds`.
    amplitude : bool
        Whether each build also gets its orbit at an amplitude (:data:`AMPLITUDE_S`).

    Returns
    -------
    float, s
        The estimate.
    """
    cap = tmag.max_seconds() if budget is None else budget
    per = BUILD_S[design.force_law] + (AMPLITUDE_S if amplitude else 0.0)
    total = per * evaluated
    if total > cap:
        most = int(cap / per) - (evaluated - samples)
        raise MagfinError("--samples", samples, "a study within the CPU budget: its spreads "
                          "are evaluated build by build through the one path (no bank follows "
                          f"them), ~{per:.2g} s a build, {evaluated} builds: ~{total:.3g} s > "
                          f"{cap:g} s; " + (f"at most {most} samples fit" if most >= 2 else
                                            "fewer --sensitivity-samples or --no-sensitivity")
                          + " (or raise MAGFIN_MAX_TOLERANCE_SECONDS)")
    return total


def at_amplitude(build: Design, amplitude: float) -> tuple[float, float]:
    """One build's free-orbit frequency at ``amplitude`` and the coil turns that hold that
    orbit within the current limit, as the vectorised study defines them
    (:data:`magfin.studies.tolerance.TURNS_METHOD`): the bang-bang force
    ``u_min = loss per cycle / (2 (x_r - x_l))`` (:func:`magfin.dynamics.orbit_loss.
    holding_accel`) over the smallest |k_f| of the build's coil pair between the orbit's turning
    points (a grid of 401 points, then a bounded Brent search about its least).

    Parameters
    ----------
    build : Design
        The build (its model has a center).
    amplitude : float, m
        The release displacement A from the center.

    Returns
    -------
    (float, float)
        frequency (Hz) and turns per coil; NaN where the orbit is not bounded.
    """
    from scipy.optimize import minimize_scalar

    from magfin.dynamics.orbit_loss import holding_accel, loss_integrals
    from magfin.dynamics.period import natural_frequency

    model = build.model()
    try:
        f = natural_frequency(model, amplitude)
        u = holding_accel(model, amplitude)
        lo, hi = loss_integrals(model, amplitude)[2:]
    except MagfinError:
        return math.nan, math.nan
    if not math.isfinite(f):
        return math.nan, math.nan
    if u == 0:
        return f, 0.0
    pair = build.coil_pair()
    x = np.linspace(lo, hi, 401)
    try:
        kf = np.abs(pair.force_per_ampere(x))
        k = int(np.argmin(kf))
        best = minimize_scalar(lambda s: abs(float(pair.force_per_ampere(s))),
                               bounds=(float(x[max(k - 1, 0)]),
                                       float(x[min(k + 1, x.size - 1)])),
                               method="bounded", options={"xatol": 1e-12 * (hi - lo)})
    except MagfinError:  # the orbit runs into a winding: no turns hold it (as the vectorised)
        return f, math.nan
    least = min(float(kf[k]), float(best.fun))
    return f, pair.winding.n * build.mass * u / (build.coil.current_limit * least)


def evaluate(design: Design, dims: tuple[Dimension, ...], values: FloatArray,
             amplitude: float | None = None
             ) -> tuple[dict[str, FloatArray], list[tuple[str, NDArray[np.bool_]]]]:
    """The quantities of builds ``values`` (rows), each made and analysed through the one path.

    Parameters
    ----------
    design : Design
        The nominal design.
    dims : tuple of Dimension
        The sample dimensions, the columns of ``values``.
    values : ndarray, shape (n, len(dims)), SI
        The builds' dimension values.
    amplitude : float or None, m
        With it, each build with a center also gets ``frequency_hz`` and ``turns``
        (:func:`at_amplitude`).

    Returns
    -------
    out : dict of str to ndarray, shape (n,)
        ``center``, ``det``, ``saddle_left``, ``saddle_right`` (m, s^-2), ``barrier`` (J/kg),
        ``small_amplitude_frequency_hz`` (Hz), ``has_center`` and ``general`` (0); with an
        amplitude ``frequency_hz`` (Hz) and ``turns``.
    fails : list of (str, ndarray of bool)
        The one path's refusals and the builds refused for each.
    """
    n = values.shape[0]
    names = ["center", "det", "saddle_left", "saddle_right", "barrier",
             "small_amplitude_frequency_hz"]
    if amplitude is not None:
        names += ["frequency_hz", "turns"]
    out = {q: np.full(n, np.nan) for q in names}
    out["has_center"], out["general"] = np.zeros(n), np.zeros(n)
    why: dict[str, NDArray[np.bool_]] = {}
    for j, row in enumerate(values):
        try:
            build = tdim.build(design, dims, row)
            an = analyse(build.model())
        except MagfinError as exc:
            why.setdefault(str(exc), np.zeros(n, dtype=bool))[j] = True
            continue
        for q, p in (("saddle_left", an.saddle_left), ("saddle_right", an.saddle_right)):
            if p is not None:
                out[q][j] = p.x
        if an.center is not None:
            out["center"][j], out["det"][j] = an.center.x, an.center.det
            out["small_amplitude_frequency_hz"][j] = math.sqrt(an.center.det) / (2 * math.pi)
            out["has_center"][j] = 1.0
            out["barrier"][j] = np.nan if an.barrier is None else an.barrier
            if amplitude is not None:
                out["frequency_hz"][j], out["turns"][j] = at_amplitude(build, amplitude)
    return out, list(why.items())


def nominal_quantities(design: Design) -> dict[str, float]:
    """The nominal design's center, f0, saddles and barrier (analyse(); NaN where absent).

    Parameters
    ----------
    design : Design
        The nominal design.

    Returns
    -------
    dict of str to float
        ``small_amplitude_frequency_hz`` (Hz), ``saddle_left``, ``saddle_right``, ``center``
        (m), ``barrier`` (J/kg).
    """
    an = analyse(design.model())
    nan = math.nan
    return {"small_amplitude_frequency_hz": nan if an.center is None
            else math.sqrt(an.center.det) / (2 * math.pi),
            "saddle_left": nan if an.saddle_left is None else an.saddle_left.x,
            "saddle_right": nan if an.saddle_right is None else an.saddle_right.x,
            "barrier": nan if an.barrier is None else float(an.barrier),
            "center": nan if an.center is None else an.center.x}
