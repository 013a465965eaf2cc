"""The fixed points of many builds at once: center, saddles, barrier, on arrays.

A build's force is F(x) = sum_t s_t f_t(x - x_t) - k x plus the coil's bias
(:class:`magfin.studies.tolerance_builds.Builds`). Two searches:

* the fast one, for builds whose F''' > 0 on the whole domain, F < 0 at its left end and > 0 at
  its right (under the dipole law proven: at once when every position's summed constant is > 0,
  else cell by cell, :func:`third_derivative_positive`; checked on a grid for another law): F''
  rises through one zero, so F' has at most two, and F at most three; the center is F's root
  between F''s zeros when F changes sign there, the saddles its roots outside them;
* the general one, for every other build (repelling magnets, a bias stronger than a magnet, a
  law whose F''' changes sign): the cascade of :mod:`magfin.dynamics.roots` on arrays -- the
  zeros of F''' from a Chebyshev-spaced scan of :data:`SCAN_POINTS` points, then those of F'', F'
  and F, each bracketed between consecutive zeros of the next derivative (where the function is
  monotone) -- and analyse()'s choice of the points: the center is the stable root nearest the
  rest position, the saddles the nearest roots with Det <= 0 on each side (either may be absent:
  a repelling pair has a center and no saddles), the barrier the lower saddle's.

Each root is found by a safeguarded Newton iteration (bisection when a step leaves the bracket).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from magfin.dynamics.equilibria import DEGENERATE_RTOL
from magfin.physics.forcelaw import PowerLaw

if TYPE_CHECKING:
    from magfin.studies.tolerance_builds import Builds

FloatArray = NDArray[np.float64]

_EPS = float(np.finfo(float).eps)
#: A Newton step this small (relative) ends the iteration; the step is taken.
_STEP_RTOL = 1e-10
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X, _GL_W = (_GL_X + 1) / 2, _GL_W / 2
#: Points of the general search's scan of F''' (Chebyshev-spaced: denser near the magnets, where
#: the terms vary fastest); analyse() scans 4001, but a build's F''' has a handful of zeros at
#: most (about one per pair of opposite terms), far apart on this grid.
SCAN_POINTS = 801
#: Builds scanned together by the general search (bounds its (rows, SCAN_POINTS) arrays).
SCAN_CHUNK = 2048
#: Cells of :func:`third_derivative_positive`'s bound on F''' (Chebyshev-spaced; a cell in the
#: middle is ~2.5 % of the domain, across which a term of the paper's design changes by ~1.4x).
PROOF_CELLS = 64
_CASCADE = 3


def _solve(g: Callable[[FloatArray, NDArray[np.intp]], FloatArray],
           dg: Callable[[FloatArray, NDArray[np.intp]], FloatArray], rows: NDArray[np.intp],
           lo: FloatArray, hi: FloatArray, rising: bool, start: float | None = None
           ) -> FloatArray:
    """The root in (lo, hi) of g, monotone there (rising or falling), for each of ``rows``,
    from ``start`` (the nominal design's root: builds are near it) or the bracket's middle."""
    lo, hi = lo.copy(), hi.copy()
    x = 0.5 * (lo + hi)
    if start is not None and math.isfinite(start):
        x = np.where((lo < start) & (start < hi), start, x)
    # a root at ~0 (the symmetric design's center) is resolved to a thousandth of its bracket
    # times _STEP_RTOL, far below any length that matters
    floor = 1e-3 * (hi - lo)
    act = np.arange(rows.size)
    for _ in range(300):
        r = rows[act]
        gv, dv = g(x[act], r), dg(x[act], r)
        left = (gv < 0) == rising  # the root lies above x
        lo[act] = np.where(left, x[act], lo[act])
        hi[act] = np.where(left, hi[act], x[act])
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            xn = x[act] - gv / dv
        bad = ~np.isfinite(xn) | (xn <= lo[act]) | (xn >= hi[act])
        xn = np.where(bad, 0.5 * (lo[act] + hi[act]), xn)
        # Newton converges quadratically: after a step of 1e-10 of |x| the error is ~1e-20
        done = ((gv == 0) | (np.abs(xn - x[act]) <= _STEP_RTOL * np.maximum(np.abs(x[act]),
                                                                              floor[act]))
                | (hi[act] - lo[act] <= 4 * _EPS * np.maximum(np.abs(lo[act]), np.abs(hi[act]))))
        x[act] = np.where(gv == 0, x[act], xn)
        act = act[~done]
        if act.size == 0:
            break
    return x


def potential_difference(b: Builds, rows: NDArray[np.intp], x0: FloatArray,
                         x1: FloatArray) -> FloatArray:
    """V(x1) - V(x0) (J/kg) as -(x1 - x0) times the mean of F over [x0, x1] (16-point
    Gauss-Legendre: F is analytic there and the rule exact to rounding; no cancellation).

    Parameters
    ----------
    b : Builds
        The builds' composed constants.
    rows : ndarray of int
        The builds, one per entry of ``x0``.
    x0, x1 : ndarray, shape (len(rows),), m
        The ends of each build's interval.

    Returns
    -------
    ndarray, shape (len(rows),), J/kg
        V(x1) - V(x0) of each build.
    """
    out = np.zeros_like(x0)
    for t, w in zip(_GL_X, _GL_W, strict=True):
        out += w * b.deriv(x0 + (x1 - x0) * t, rows, 0)
    return np.asarray(-(x1 - x0) * out)


def _fast(b: Builds, rows: NDArray[np.intp], guess: dict[str, float] | None = None,
          *, keep_roots: bool = False) -> dict[str, FloatArray]:
    """Center, its determinant, the saddles and the barrier of builds ``rows`` (NaN if none).

    ``guess`` (:func:`roots_guess` of a call on the nominal with ``keep_roots``) starts each
    root's iteration; ``keep_roots`` adds the zeros of F'' and F' as ``_roots``.

    Returns
    -------
    dict
        ``center``, ``saddle_left``, ``saddle_right`` (m), ``det`` (s^-2), ``barrier`` (J/kg),
        ``small_amplitude_frequency_hz`` (Hz), ``has_center`` (1/0), each of shape (rows,).
    """
    n = rows.size
    nan = np.full(n, np.nan)
    out = {q: nan.copy() for q in ("center", "det", "saddle_left", "saddle_right", "barrier",
                                   "small_amplitude_frequency_hz")}
    out["has_center"] = np.zeros(n)
    if n == 0:
        return out
    lo, hi = b.domain(rows)

    def d(order: int) -> Callable[[FloatArray, NDArray[np.intp]], FloatArray]:
        return lambda x, r: b.deriv(x, r, order)
    gs = {} if guess is None else guess
    xm = _solve(d(2), d(3), rows, lo, hi, True, gs.get("xm"))  # F'' rises through one zero
    well = b.deriv(xm, rows, 1) < 0                        # F' dips below 0: Det > 0 there
    i = np.flatnonzero(well)
    r = rows[i]
    a = _solve(d(1), d(2), r, lo[i], xm[i], False, gs.get("a"))  # F' falls on (lo, xm)
    c = _solve(d(1), d(2), r, xm[i], hi[i], True, gs.get("c"))   # and rises on (xm, hi)
    fa, fc = b.deriv(a, r, 0), b.deriv(c, r, 0)
    ok = (fa > 0) & (fc < 0)
    i, r, a, c = i[ok], r[ok], a[ok], c[ok]
    xc = _solve(d(0), d(1), r, a, c, False, gs.get("center"))
    det = -b.deriv(xc, r, 1)
    scale = b.magnitude(xc, r, 1)
    keep = det > DEGENERATE_RTOL * scale  # analyse's degenerate points are no center either
    i, r, a, c, xc, det = i[keep], r[keep], a[keep], c[keep], xc[keep], det[keep]
    sl = _solve(d(0), d(1), r, lo[i], a, True, gs.get("saddle_left"))
    sr = _solve(d(0), d(1), r, c, hi[i], True, gs.get("saddle_right"))
    barrier = np.minimum(potential_difference(b, r, xc, sl), potential_difference(b, r, xc, sr))
    out["center"][i], out["det"][i] = xc, det
    out["saddle_left"][i], out["saddle_right"][i], out["barrier"][i] = sl, sr, barrier
    out["small_amplitude_frequency_hz"][i] = np.sqrt(det) / (2 * math.pi)
    out["has_center"][i] = 1.0
    if keep_roots and i.size == n:
        out["_roots"] = np.stack([xm, a, c], axis=-1)
    return out


def roots_guess(fp: dict[str, FloatArray]) -> dict[str, float]:
    """The starting points for :func:`fixed_points` from its result on the nominal design.

    Parameters
    ----------
    fp : dict of str to ndarray
        :func:`fixed_points` of the nominal build alone, with ``keep_roots``.

    Returns
    -------
    dict of str to float, m
        ``xm`` (F'' = 0), ``a`` and ``c`` (F' = 0), ``center`` and the saddles; empty when
        ``fp`` has no ``_roots`` (the fast search did not hold).
    """
    if "_roots" not in fp:
        return {}
    xm, a, c = (float(v) for v in fp["_roots"][0])
    return {"xm": xm, "a": a, "c": c, "center": float(fp["center"][0]),
            "saddle_left": float(fp["saddle_left"][0]),
            "saddle_right": float(fp["saddle_right"][0])}


def fast_rows(b: Builds, rows: NDArray[np.intp]) -> NDArray[np.bool_]:
    """Which of ``rows`` the fast search holds for (see the module notes).

    Parameters
    ----------
    b : Builds
        The builds' composed constants.
    rows : ndarray of int
        The builds to test.

    Returns
    -------
    ndarray of bool, shape (len(rows),)
        True where F''' > 0 on the domain, F < 0 at its left end and F > 0 at its right.
    """
    n = b.nominal
    lo, hi = b.domain(rows)
    if all(isinstance(w, PowerLaw) for w in n.laws):
        strength = b.scale[rows] * n.c[None, :]
        strength[:, n.left] -= n.bias
        strength[:, n.right] += n.bias
        ok = np.all(strength > 0, axis=1)
        if not np.all(ok):  # a repelling term: F''' > 0 may hold still, proven cell by cell
            ok[~ok] = third_derivative_positive(b, rows[~ok])
    else:
        ok = np.ones(rows.size, dtype=bool)
        for s in np.linspace(0.02, 0.98, 25):
            ok &= b.deriv(lo + s * (hi - lo), rows, 3) > 0
    return np.asarray(ok & (b.deriv(lo, rows, 0) < 0) & (b.deriv(hi, rows, 0) > 0))


def third_derivative_positive(b: Builds, rows: NDArray[np.intp]) -> NDArray[np.bool_]:
    """Whether F''' > 0 on each build's whole domain, proven for power laws (every magnet's law
    a :class:`~magfin.physics.forcelaw.PowerLaw`), repelling terms and a bias included.

    F''' = sum_t S_t (alpha_t)_3 |x - x_t|^-(alpha_t + 3) (the spring adds nothing), S_t a
    term's strength, of either sign. Every magnet lies outside the domain, so each term is
    monotone on it, and on a cell [a, c] it lies between its values at a and c: F''' on the
    cell is at least the sum of each term's smaller end value. The cells are
    :data:`PROOF_CELLS`, Chebyshev-spaced like the general scan (the terms vary fastest next
    to the magnets). The bound must exceed 1e-12 of the summed magnitudes of the values it adds,
    far above its rounding (a few ulp of each). A build for which it fails is not shown to have
    F''' <= 0 anywhere: it goes to the general search, which finds the zeros of F'''.

    Parameters
    ----------
    b : Builds
        The builds' composed constants (power laws, no shape banks).
    rows : ndarray of int
        The builds to test.

    Returns
    -------
    ndarray of bool, shape (len(rows),)
        True where the bound proves F''' > 0 on the whole domain.
    """
    n = b.nominal
    laws = [w for w in n.laws if isinstance(w, PowerLaw)]
    if len(laws) != len(n.laws) or b.banks:  # another law's third derivative is not this form
        return np.zeros(rows.size, dtype=bool)
    lo, hi = b.domain(rows)
    s = (np.cos(np.linspace(np.pi, 0.0, PROOF_CELLS + 1)) + 1) / 2
    nodes = lo[:, None] + (hi - lo)[:, None] * s[None, :]
    nodes[:, 0], nodes[:, -1] = lo, hi
    terms = [(b.scale[rows, t] * w.c, b.pos[rows, t], w.alpha) for t, w in enumerate(laws)]
    if n.bias != 0:  # -b at the left magnet, +b at the right (Builds.deriv)
        bias = np.full(rows.size, n.bias)
        terms += [(-bias, b.pos[rows, n.left], n.alpha), (bias, b.pos[rows, n.right], n.alpha)]
    low = np.zeros((rows.size, PROOF_CELLS))
    size = np.zeros((rows.size, PROOF_CELLS))
    for strength, pos, alpha in terms:
        v = (strength * alpha * (alpha + 1) * (alpha + 2))[:, None] \
            * np.abs(nodes - pos[:, None]) ** -(alpha + 3)
        end = np.minimum(v[:, :-1], v[:, 1:])  # the term's smaller value on each cell
        low += end
        size += np.abs(end)
    return np.asarray(np.all(low > 1e-12 * size, axis=1))


def fixed_points(b: Builds, rows: NDArray[np.intp], guess: dict[str, float] | None = None,
                 *, keep_roots: bool = False) -> dict[str, FloatArray]:
    """Center, its determinant, the saddles and the barrier of builds ``rows`` (NaN if none).

    ``guess`` (:func:`roots_guess` of a call on the nominal with ``keep_roots``) starts each
    root's iteration in the fast search; ``keep_roots`` adds the zeros of F'' and F' as
    ``_roots`` when the fast search holds for every row.

    Parameters
    ----------
    b : Builds
        The builds' composed constants.
    rows : ndarray of int
        The builds to search.
    guess : dict of str to float or None, m
        Starting points (:func:`roots_guess`); None: the brackets' middles.
    keep_roots : bool
        Add the zeros of F'' and F' (``_roots``, for :func:`roots_guess`).

    Returns
    -------
    dict
        ``center``, ``saddle_left``, ``saddle_right`` (m), ``det`` (s^-2), ``barrier`` (J/kg),
        ``small_amplitude_frequency_hz`` (Hz), ``has_center`` (1/0), each of shape (rows,);
        ``general`` (1 where the general search was used).
    """
    fast = fast_rows(b, rows)
    if np.all(fast):
        out = _fast(b, rows, guess, keep_roots=keep_roots)
        out["general"] = np.zeros(rows.size)
        return out
    out = _fast(b, rows[fast], guess)
    full = {q: np.full(rows.size, np.nan) for q in out}
    for q, v in out.items():
        full[q][fast] = v
    slow = np.flatnonzero(~fast)
    for a in range(0, slow.size, SCAN_CHUNK):
        i = slow[a:a + SCAN_CHUNK]
        for q, v in _general(b, rows[i]).items():
            full[q][i] = v
    full["has_center"] = np.where(np.isfinite(full["center"]), 1.0, 0.0)
    full["general"] = (~fast).astype(float)
    return full


def _roots_between(b: Builds, rows: NDArray[np.intp], order: int, nodes: FloatArray
                   ) -> FloatArray:
    """Zeros of d^order F between consecutive ``nodes`` (rows, M) (sorted, NaN-free), where
    the function is monotone: one per interval with a sign change, NaN where none."""
    r2 = np.broadcast_to(rows[:, None], nodes.shape)
    g = b.deriv(nodes, r2, order)
    a, c = nodes[:, :-1], nodes[:, 1:]
    ga, gc = g[:, :-1], g[:, 1:]
    out = np.full(a.shape, np.nan)
    with np.errstate(invalid="ignore"):
        change = (np.sign(ga) * np.sign(gc) < 0) & (c > a)
    hit = (ga == 0) & (c > a)
    out[hit] = a[hit]

    def g0(x: FloatArray, r: NDArray[np.intp]) -> FloatArray:
        return b.deriv(x, r, order)

    def g1(x: FloatArray, r: NDArray[np.intp]) -> FloatArray:
        return b.deriv(x, r, order + 1)
    for rising in (True, False):
        ri, ci = np.nonzero(change & ((ga < 0) == rising))
        if ri.size:
            out[ri, ci] = _solve(g0, g1, rows[ri], a[ri, ci], c[ri, ci], rising)
    return out


def _compact(x: FloatArray, fill: FloatArray) -> FloatArray:
    """Rows of ``x`` sorted with NaNs replaced by ``fill`` (rows,), columns of only NaN cut."""
    x = np.sort(x, axis=1)
    x = x[:, np.any(np.isfinite(x), axis=0)]
    return np.where(np.isfinite(x), x, fill[:, None])


def _general(b: Builds, rows: NDArray[np.intp]) -> dict[str, FloatArray]:
    """The general search (module notes) for ``rows``."""
    lo, hi = b.domain(rows)
    s = (np.cos(np.linspace(np.pi, 0.0, SCAN_POINTS)) + 1) / 2
    grid = lo[:, None] + (hi - lo)[:, None] * s[None, :]
    grid[:, 0], grid[:, -1] = lo, hi
    roots = _roots_between(b, rows, _CASCADE, grid)
    for order in range(_CASCADE - 1, -1, -1):
        nodes = np.column_stack([lo, _compact(roots, hi), hi])
        roots = _roots_between(b, rows, order, nodes)
    x = np.sort(roots, axis=1)
    n = rows.size
    out = {q: np.full(n, np.nan) for q in ("center", "det", "saddle_left", "saddle_right",
                                           "barrier", "small_amplitude_frequency_hz")}
    out["has_center"] = np.zeros(n)
    if x.shape[1] == 0:
        return out
    r2 = np.broadcast_to(rows[:, None], x.shape)
    xf = np.where(np.isfinite(x), x, 0.0)
    det = np.where(np.isfinite(x), -b.deriv(xf, r2, 1), np.nan)
    tol = DEGENERATE_RTOL * b.magnitude(xf, r2, 1)
    with np.errstate(invalid="ignore"):
        stable = det > tol
        bound = np.isfinite(x) & (det <= tol)
    has = np.any(stable, axis=1)
    ci = np.argmin(np.where(stable, np.abs(xf), np.inf), axis=1)
    xc = np.where(has, xf[np.arange(n), ci], np.nan)
    with np.errstate(invalid="ignore"):
        left = bound & (x < xc[:, None])
        right = bound & (x > xc[:, None])
    sl = np.where(np.any(left, axis=1), np.max(np.where(left, x, -np.inf), axis=1), np.nan)
    sr = np.where(np.any(right, axis=1), np.min(np.where(right, x, np.inf), axis=1), np.nan)
    i = np.flatnonzero(has)
    r, c, dc = rows[i], xc[i], det[i, ci[i]]
    barrier = np.full(i.size, np.inf)
    for side in (sl[i], sr[i]):
        j = np.flatnonzero(np.isfinite(side))
        barrier[j] = np.minimum(barrier[j], potential_difference(b, r[j], c[j], side[j]))
    out["center"][i], out["det"][i] = c, dc
    out["saddle_left"][i], out["saddle_right"][i] = sl[i], sr[i]
    out["barrier"][i] = np.where(np.isfinite(barrier), barrier, np.nan)
    out["small_amplitude_frequency_hz"][i] = np.sqrt(dc) / (2 * math.pi)
    out["has_center"][i] = 1.0
    return out
