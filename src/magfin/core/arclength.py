"""Pseudo-arclength continuation of a curve G(z) = 0 with G: R^(n+1) -> R^n.

The one predictor-corrector shared by the fixed-point branches (n = 1, z = (x, p)) and the
periodic orbits of the forced fin (n = 2, z = (x(0), v(0), omega)) of
:mod:`magfin.studies.continuation`
and :mod:`magfin.dynamics.forced`. It works in coordinates the caller has scaled to order one, so
that one
step length and one tolerance fit every component.

The tangent t solves [J; t_prev] t = e_(n+1) (J = dG/dz, n x (n+1)), which keeps its orientation
continuous through folds and branch points; the determinant of the augmented matrix [J; t] changes
sign at a simple branch point and keeps its sign through a fold (where instead the parameter's
component of t changes sign): the two test functions of :mod:`magfin.studies.continuation`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError

Vector = NDArray[np.float64]
#: z -> (G(z), dG/dz), shapes (n,) and (n, n + 1), in the caller's scaled coordinates.
Residual = Callable[[Vector], tuple[Vector, NDArray[np.float64]]]
#: An accepted point -> None to go on, or the reason to stop there (the point is dropped).
Stop = Callable[[Vector], str | None]

#: Newton corrections below this (scaled units) end a corrector: about 1e4 rounding units, far
#: below any step but above the noise of a finite-difference column of the Jacobian.
CORRECTOR_TOL = 1e-12
_MAX_NEWTON = 12
#: A corrector also ends when its estimate of the next Newton step is below this fraction of
#: ``tol``: the point is then within a tenth of the tolerance, one residual evaluation sooner.
_AHEAD = 0.1
#: Largest angle between consecutive tangents (rad) before a step is retried shorter: keeps the
#: predictor on the same branch near a sharp fold or another branch.
_MAX_TURN = 0.5


class ConvergenceError(ArithmeticError):
    """A Newton iteration that did not converge."""


@dataclass(frozen=True)
class Curve:
    """One traced curve, in the caller's scaled coordinates.

    Parameters
    ----------
    points, tangents : ndarray, shape (m, n + 1)
        The accepted points and their unit tangents, in order (scaled coordinates).
    dets : ndarray, shape (m,)
        det [J; t] at each point (branch-point test function).
    reason : str
        Why the trace ended: "end" (reached a bound of the bounded coordinate, the last point lies
        on it), a reason returned by the stop callback, "limit" (the residual refused the next
        parameter values: MagfinError), "stalled" (no step converged down to the smallest step)
        or "max steps".
    rejected : int
        Steps retried with a shorter length.
    """

    points: NDArray[np.float64]
    tangents: NDArray[np.float64]
    dets: NDArray[np.float64]
    reason: str
    rejected: int


def tangent(jac: NDArray[np.float64], prev: Vector) -> Vector:
    """Unit null vector of ``jac`` (n x (n+1)) oriented so that its product with ``prev`` is > 0.

    Parameters
    ----------
    jac : ndarray, shape (n, n + 1)
        Jacobian dG/dz of the residual at the point (scaled coordinates).
    prev : ndarray, shape (n + 1,)
        The previous tangent (or any direction) that fixes the sign.

    Returns
    -------
    ndarray, shape (n + 1,)
        The unit tangent, scaled coordinates.
    """
    a = np.vstack([jac, prev])
    e = np.zeros(a.shape[0])
    e[-1] = 1.0
    try:
        t = np.linalg.solve(a, e)
    except np.linalg.LinAlgError:
        t = np.linalg.svd(jac)[2][-1]
    if not np.all(np.isfinite(t)) or not np.any(t):
        t = np.linalg.svd(jac)[2][-1]
    t = t / np.linalg.norm(t)
    return t if float(t @ prev) >= 0 else -t


def correct(residual: Residual, z: Vector, normal: Vector, level: float, *,
            tol: float = CORRECTOR_TOL, ahead: bool = True
            ) -> tuple[Vector, NDArray[np.float64], int]:
    """Newton on G(z) = 0 with the extra equation normal . z = level.

    Returns the point, the Jacobian at the last iterate (within ``tol`` of it) and the number of
    Newton steps; raises on failure.

    Parameters
    ----------
    residual : callable
        z -> (G, dG/dz) with G of shape (n,) and dG/dz of shape (n, n + 1), scaled coordinates.
    z : ndarray, shape (n + 1,)
        Predicted point, the first iterate.
    normal : ndarray, shape (n + 1,)
        Normal of the hyperplane the corrected point lies on.
    level : float
        Value of ``normal . z`` on that hyperplane (scaled units).
    tol : float
        Largest Newton step component accepted as converged (scaled units).
    ahead : bool
        Also stop when the contraction so far puts the next step below :data:`_AHEAD` ``tol``
        (one evaluation sooner; the Jacobian returned is then a step larger than ``tol`` away).
        False: only a step of at most ``tol`` ends it (a Jacobian within ``tol``, for a test
        function located on it).

    Returns
    -------
    z : ndarray, shape (n + 1,)
        The corrected point.
    jac : ndarray, shape (n, n + 1)
        dG/dz at the last iterate (within ``tol`` of ``z`` when ``ahead`` is False).
    steps : int
        Newton steps taken.
    """
    zc = np.array(z, dtype=float)
    last = np.inf
    for it in range(1, _MAX_NEWTON + 1):
        g, jac = residual(zc)
        a = np.vstack([jac, normal])
        rhs = np.append(g, float(normal @ zc) - level)
        dz = np.linalg.solve(a, rhs)
        if not np.all(np.isfinite(dz)):
            raise ConvergenceError("non-finite Newton step")
        zc = zc - dz
        size = float(np.max(np.abs(dz)))
        # the next step's size, from the contraction so far (Newton: |dz_(k+1)| ~ K |dz_k|^2,
        # K = |dz_k| / |dz_(k-1)|^2), bounds what is left of the error; trusted only while the
        # steps contract at least fourfold
        nxt = size**3 / last**2 if ahead and last < np.inf and size <= 0.25 * last else np.inf
        if size <= tol or nxt <= _AHEAD * tol:
            # the Jacobian of the last iterate: good enough for the tangent, and one residual
            # evaluation (a shooting period) cheaper
            return zc, jac, it
        last = size
    raise ConvergenceError("Newton did not converge")


def trace(residual: Residual, z0: Vector, direction: Vector, *, bounded: int,
          bounds: tuple[float, float], stop: Stop | None = None, ds: float = 0.02,
          ds_min: float = 1e-9, ds_max: float = 0.05, max_steps: int = 4000,
          tol: float = CORRECTOR_TOL) -> Curve:
    """Follow the curve through ``z0`` (on it) in the sense of ``direction``.

    Parameters
    ----------
    residual : callable
        z -> (G, dG/dz), scaled coordinates.
    z0 : ndarray
        Start, shape (n + 1,), a solution.
    direction : ndarray
        Any vector whose product with the wanted tangent is positive.
    bounded, bounds : int, (float, float)
        Index of the coordinate that ends the trace when it leaves ``bounds`` (lo, hi); the last
        point is then placed on the bound it crossed.
    stop : callable or None
        Called with every new point; a string return ends the trace before that point.
    ds, ds_min, ds_max : float
        First, smallest and largest step (scaled arclength).
    max_steps : int
        Most accepted steps.
    tol : float
        Corrector tolerance (scaled units).

    Returns
    -------
    Curve
        The accepted points, tangents and test-function values, and why the trace ended.
    """
    z = np.asarray(z0, dtype=float)
    _, jac = residual(z)
    t = tangent(jac, np.asarray(direction, dtype=float))
    pts, tans, dets = [z], [t], [float(np.linalg.det(np.vstack([jac, t])))]
    rejected = 0
    reason = "max steps"
    invalid = False
    lo, hi = bounds
    while len(pts) <= max_steps:
        if ds < ds_min:
            reason = "limit" if invalid else "stalled"
            break
        zp = z + ds * t
        if not lo <= zp[bounded] <= hi:
            # land from the predictor: the model may refuse values beyond the bound (gamma < 0)
            landed = _land(residual, z, zp, bounded, hi if zp[bounded] > hi else lo, tol)
            if landed is not None:
                zl, jl = landed
                tl = tangent(jl, t)
                if float(np.linalg.norm(zl - zp)) <= ds:
                    pts.append(zl)
                    tans.append(tl)
                    dets.append(float(np.linalg.det(np.vstack([jl, tl]))))
                    reason = "end"
                    break
            ds *= 0.5
            rejected += 1
            continue
        try:
            # Newton starts from the parabola through the last two points (their tangents'
            # change over the chord, an O(ds^3) guess) on the tangent predictor's hyperplane: the
            # point it converges to is the same, in fewer steps
            zq = zp if len(pts) < 2 else zp + (0.5 * ds * ds / max(
                float(np.linalg.norm(z - pts[-2])), 1e-300)) * (t - tans[-2])
            zc, jac, its = correct(residual, zq, t, float(t @ zp), tol=tol)
            tn = tangent(jac, t)
        except (MagfinError, ConvergenceError, np.linalg.LinAlgError, FloatingPointError) as err:
            invalid = isinstance(err, MagfinError)
            ds *= 0.5
            rejected += 1
            continue
        turn = float(np.arccos(np.clip(tn @ t, -1.0, 1.0)))
        if turn > _MAX_TURN or float(np.linalg.norm(zc - zp)) > ds:
            ds *= 0.5
            rejected += 1
            continue
        invalid = False
        if not lo <= zc[bounded] <= hi:
            edge = hi if zc[bounded] > hi else lo
            landed = _land(residual, z, zc, bounded, edge, tol)
            if landed is not None:
                zl, jl = landed
                tl = tangent(jl, t)
                pts.append(zl)
                tans.append(tl)
                dets.append(float(np.linalg.det(np.vstack([jl, tl]))))
            reason = "end"
            break
        why = stop(zc) if stop is not None else None
        if why is not None:
            reason = why
            break
        pts.append(zc)
        tans.append(tn)
        dets.append(float(np.linalg.det(np.vstack([jac, tn]))))
        z, t = zc, tn
        if its <= 3:
            ds = min(1.5 * ds, ds_max)
    return Curve(np.array(pts), np.array(tans), np.array(dets), reason, rejected)


def _land(residual: Residual, za: Vector, zb: Vector, index: int, level: float,
          tol: float) -> tuple[Vector, NDArray[np.float64]] | None:
    """The curve's point on the hyperplane z[index] = level, between za and zb."""
    w = (level - za[index]) / (zb[index] - za[index])
    guess = za + w * (zb - za)
    normal = np.zeros_like(za)
    normal[index] = 1.0
    try:
        zl, jl, _ = correct(residual, guess, normal, level, tol=tol)
    except (MagfinError, ConvergenceError, np.linalg.LinAlgError, FloatingPointError):
        return None
    zl[index] = level
    return zl, jl


def newton(fun: Callable[[Vector], tuple[Vector, NDArray[np.float64]]], z: Vector, *,
           tol: float = 4 * np.finfo(float).eps, max_iter: int = 40) -> Vector:
    """Newton on a square system fun(z) = (residual, Jacobian) until the step stops shrinking.

    Iterates while the largest step component is above ``tol`` (scaled units) or still
    decreasing, so that the result is as accurate as the residual's rounding allows.

    Parameters
    ----------
    fun : callable
        z -> (residual, Jacobian), shapes (n,) and (n, n), scaled coordinates.
    z : ndarray, shape (n,)
        First iterate.
    tol : float
        Largest step component below which the iteration stops (scaled units).
    max_iter : int
        Most Newton steps before :class:`ConvergenceError` is raised.

    Returns
    -------
    ndarray, shape (n,)
        The root, scaled coordinates.
    """
    zc = np.array(z, dtype=float)
    last = np.inf
    for _ in range(max_iter):
        g, jac = fun(zc)
        dz = np.linalg.solve(jac, g)
        if not np.all(np.isfinite(dz)):
            raise ConvergenceError("non-finite Newton step")
        size = float(np.max(np.abs(dz)))
        if size >= last and size <= 1e-8:
            return zc
        zc = zc - dz
        if size <= tol:
            return zc
        last = size
    raise ConvergenceError("Newton did not converge")

