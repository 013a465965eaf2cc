"""Two-parameter stability maps: which fixed points exist where, and the fold and pitchfork
curves that bound those regions.

The regions come from :func:`magfin.dynamics.equilibria.fixed_points` on a grid (their kinds, in
order of position, name each region). The boundaries come from two-parameter continuation of the
codimension-one points (:mod:`magfin.core.arclength` in (x, p, q)): a fold curve solves F = F_x =
0, a pitchfork curve F_x = F_p = 0 (with F = 0 by the family's symmetry, checked at every point).
The
curves are seeded by one-parameter continuations in p at the two ends of the q range.

Cost: a model is built (and validated) for every parameter pair a residual needs, so the
two-parameter system keeps the models of its last stencils (:class:`_Models`) and differentiates
in q only the residual (the Jacobian in (x, p) is needed at the centre alone): 5 models a fold
evaluation and 11 a branch-point one, instead of 15 and 24. The grid's labels of power-law models
with attracting magnets come from :func:`_certain_labels` on arrays (the same kinds as
:func:`region_label`, which every undecided cell still goes through).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.arclength import trace
from magfin.core.errors import MagfinError
from magfin.core.jsonutil import clean
from magfin.dynamics.count_work import map_work
from magfin.dynamics.equilibria import DEGENERATE_RTOL, classify, fixed_points, search_domain
from magfin.physics.forcelaw import PowerLaw
from magfin.physics.model import Model
from magfin.studies.continuation import continue_fixed_points
from magfin.studies.scaled_family import ScaledFamily

if TYPE_CHECKING:
    pass

Family2 = Callable[[float, float], Model]
Vector = NDArray[np.float64]
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class CodimOneCurve:
    """A fold or pitchfork curve: parameter pairs (p, q) and the position x (m) along it.

    Parameters
    ----------
    kind : str
        "fold" or "pitchfork".
    p, q : ndarray, shape (n,)
        Parameter pairs along the curve, in their units.
    x : ndarray, shape (n,), m
        Position of the bifurcating fixed point.
    ends : tuple of str
        Why the curve ends, at each end.
    """

    kind: str
    p: NDArray[np.float64]
    q: NDArray[np.float64]
    x: NDArray[np.float64]
    ends: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """The curve as plain JSON data.

        Returns
        -------
        dict of str to Any
            kind, x_values and y_values (units of p and q), position (m), ends.
        """
        return {"kind": self.kind, "x_values": self.p.tolist(), "y_values": self.q.tolist(),
                "position": self.x.tolist(), "ends": list(self.ends)}


@dataclass(frozen=True)
class StabilityMap:
    """Fixed-point regions on a grid of (p, q) and the curves between them.

    Parameters
    ----------
    x_name, y_name : str
        Parameter names.
    x, y : ndarray, m
        Grid values, shapes (n,) and (m,).
    regions : tuple of str
        Distinct region labels (the fixed points' kinds in order of position, "none" if none).
    region : ndarray, m
        Shape (m, n): index into ``regions`` of each grid cell.
    curves : tuple of CodimOneCurve
        Fold and pitchfork curves from two-parameter continuation.
    """

    x_name: str
    y_name: str
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    regions: tuple[str, ...]
    region: NDArray[np.int64]
    curves: tuple[CodimOneCurve, ...]

    def to_dict(self) -> dict[str, Any]:
        """The map as plain JSON data (NaN as None).

        Returns
        -------
        dict of str to Any
            Axis names and values, region names and indices, and the curves.
        """
        return clean({"x_name": self.x_name, "y_name": self.y_name, "x": self.x.tolist(),
                      "y": self.y.tolist(), "regions": list(self.regions),
                      "region": self.region.tolist(),
                      "curves": [c.to_dict() for c in self.curves]})


def region_label(model: Model) -> str:
    """The kinds of a model's fixed points in order of position, e.g. "saddle, center, saddle".

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    str
    """
    kinds = [p.kind for p in fixed_points(model)]
    return ", ".join(kinds) if kinds else "none"


class _Models:
    """``family(p, q)`` remembered for the last :data:`_KEEP` parameter pairs asked for."""

    def __init__(self, family: Family2) -> None:
        self.family = family
        self.kept: dict[tuple[float, float], Model] = {}

    def __call__(self, p: float, q: float) -> Model:
        key = (p, q)
        m = self.kept.get(key)
        if m is None:
            m = self.family(p, q)
            if len(self.kept) >= _KEEP:
                del self.kept[next(iter(self.kept))]
            self.kept[key] = m
        return m


#: Models kept by :class:`_Models`: a few stencils' worth (a branch-point evaluation needs 11).
_KEEP = 64


class _TwoParameter:
    """Scaled z = (xi, pi, kappa) with q = q0 + dq kappa; the fold or branch-point system."""

    def __init__(self, family: Family2, p: tuple[float, float], q: tuple[float, float],
                 kind: str) -> None:
        self.models = _Models(family)
        m0 = self.models(p[0], q[0])
        lo, hi = m0.domain
        self.length = 0.5 * (hi - lo)
        self.family, self.p0, self.dp = family, p[0], p[1] - p[0]
        self.q0, self.dq = q[0], q[1] - q[0]
        self.force_scale = m0.k * self.length
        self.kind = kind

    def at(self, kappa: float) -> ScaledFamily:
        q = self.q0 + self.dq * kappa
        return ScaledFamily(functools.partial(_at_q, self.models, q), self.p0, self.dp,
                            self.length, self.force_scale)

    def system(self, z: Vector) -> tuple[Vector, NDArray[np.float64]]:
        kappa = float(z[2])
        fold = self.kind == "fold"
        sc = self.at(kappa)
        g, j2 = sc.fold_system(z[:2]) if fold else sc.hessian(z[:2])
        h = _EPS ** (1 / 3) * max(1.0, abs(self.q0 / self.dq + z[2]))
        up, down = self.at(kappa + h), self.at(kappa - h)
        if fold:
            dk = (up.fold_residual(z[:2]) - down.fold_residual(z[:2])) / (2 * h)
        else:
            dk = (up.branch_residual(z[:2]) - down.branch_residual(z[:2])) / (2 * h)
        return g, np.column_stack([j2, dk])

    def outside(self, z: Vector) -> str | None:
        return None if 0.0 <= z[1] <= 1.0 else "x range"


def _at_q(family: Callable[[float, float], Model], q: float, p: float) -> Model:
    return family(p, q)


def codim_one_curves(family: Family2, p: tuple[float, float], q: tuple[float, float]
                     ) -> tuple[CodimOneCurve, ...]:
    """Fold and pitchfork curves of ``family(p, q)`` in the box p x q (units of each).

    Seeds: the folds and pitchforks of one-parameter continuations in p at q[0] and q[1]; each
    is continued in the box from its edge inwards, and a seed at q[1] that a curve from q[0]
    already reached is skipped.

    Parameters
    ----------
    family : callable
        (p, q) -> Model.
    p, q : (float, float)
        The box's ranges, in the units of p and q.

    Returns
    -------
    tuple of CodimOneCurve
    """
    if p[0] == p[1] or q[0] == q[1]:
        raise MagfinError("range", [p, q], "two ranges of nonzero width")
    curves: list[CodimOneCurve] = []
    reached: list[tuple[str, float, float]] = []
    for side, qv in ((0.0, q[0]), (1.0, q[1])):
        res = continue_fixed_points(functools.partial(_at_q, family, qv), p[0], p[1])
        for bf in res.bifurcations:
            if bf.kind not in ("fold", "pitchfork"):
                continue
            kind = "fold" if bf.kind == "fold" else "branch"
            if any(k == kind and abs(pv - bf.value) <= 1e-6 * abs(p[1] - p[0])
                   and abs(qq - qv) <= 1e-9 * abs(q[1] - q[0]) for k, pv, qq in reached):
                continue
            tp = _TwoParameter(family, p, q, kind)
            z0 = np.array([bf.x / tp.length, (bf.value - p[0]) / tp.dp, side])
            cv = trace(tp.system, z0, np.array([0.0, 0.0, 1.0 - 2.0 * side]), bounded=2,
                       bounds=(0.0, 1.0), stop=tp.outside, ds=0.02, ds_max=0.05)
            pts = cv.points
            ps, qs = tp.p0 + tp.dp * pts[:, 1], tp.q0 + tp.dq * pts[:, 2]
            if cv.reason == "end":
                reached.append((kind, float(ps[-1]), float(qs[-1])))
            curves.append(CodimOneCurve("fold" if kind == "fold" else "pitchfork", ps, qs,
                                        tp.length * pts[:, 0], (cv.reason,)))
    return tuple(curves)


def stability_map(family: Family2, x: ArrayLike, y: ArrayLike, *, names: tuple[str, str] = (
        "x", "y"), curves: bool = True) -> StabilityMap:
    """Fixed-point regions of ``family(p, q)`` on the grid x (p values) by y (q values).

    Parameters
    ----------
    family : callable
        (p, q) -> Model, e.g. ``lambda p, q: model.replace(bias=p, c=(c, q))``.
    x, y : array_like
        Grid values (units of p and q), 1-d, at least two each.
    names : (str, str)
        Parameter names for the result.
    curves : bool
        Also trace the fold and pitchfork curves (:func:`codim_one_curves`) across the box.

    Returns
    -------
    StabilityMap
    """
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xs.ndim != 1 or ys.ndim != 1 or len(xs) < 2 or len(ys) < 2:
        raise MagfinError("grid", [xs.tolist(), ys.tolist()], "two 1-d grids of >= 2 values")
    map_work(len(xs), len(ys), x_option="x", y_option="y").check()
    labels: list[str] = []
    region = np.zeros((len(ys), len(xs)), dtype=np.int64)
    cells = _grid_labels([family(float(pv), float(qv)) for qv in ys for pv in xs])
    for n, lab in enumerate(cells):
        if lab not in labels:
            labels.append(lab)
        region[divmod(n, len(xs))] = labels.index(lab)
    found = codim_one_curves(family, (float(xs[0]), float(xs[-1])),
                             (float(ys[0]), float(ys[-1]))) if curves else ()
    return StabilityMap(names[0], names[1], xs, ys, tuple(labels), region, found)




def _grid_labels(models: list[Model]) -> list[str]:
    """:func:`region_label` of each model: on arrays where :func:`_certain_labels` settles it,
    by the full fixed-point search where it does not."""
    fast = _certain_labels(models)
    return [lab if lab is not None else region_label(m) for m, lab in zip(models, fast,
                                                                        strict=True)]


def _certain_labels(models: list[Model]) -> list[str | None]:
    """The labels of power-law models with every magnet attracting, all on arrays at once; None
    for a model outside that class or where a decision is not clear of rounding.

    With every effective constant c_i > 0, F''' = sum c_i (alpha)_3 |x - x_i|^-(alpha+3) > 0
    between the magnets next to the fin (:func:`magfin.physics.model.force_derivative`), and F'
    and F run to +inf and F from -inf to +inf at the two ends: F'' has one root r, F' its minimum
    there, and F is monotone on at most three pieces split by the roots of F' (none if F'(r) > 0).
    Each piece whose ends differ in sign holds one root; bisection (the pieces are monotone)
    places it to rounding and :func:`~magfin.dynamics.equilibria.classify` names it as
    :func:`~magfin.dynamics.equilibria.describe` does. Every sign decided (F'(r), F at the roots
    of F', each det against its degenerate bound) must clear :data:`_CERTAIN` times its rounding
    reference, or the model goes to :func:`region_label`; the full search's merging of roots and
    multiplicities (a double root) then never comes into play.
    """
    out: list[str | None] = [None] * len(models)
    groups: dict[int, list[int]] = {}
    for i, m in enumerate(models):
        cs = [law.c for _, law in m.terms if isinstance(law, PowerLaw)] if m.laws is None else []
        eff = m.effective_c
        if cs and min(cs) > 0 and eff[m.left_index] > 0 and eff[m.right_index] > 0:
            groups.setdefault(len(cs), []).append(i)
    for idx in groups.values():
        for i, lab in zip(idx, _labels_of([models[i] for i in idx]), strict=True):
            out[i] = lab
    return out


#: How far (in rounding references) a sign must lie from zero to count as decided on arrays.
_CERTAIN = 1e6


class _Batch:
    """F and its derivatives of M power-law models at once: x of shape (M, K)."""

    def __init__(self, models: list[Model]) -> None:
        self.pos = np.array([[p for p, _ in m.terms] for m in models])
        self.c = np.array([[law.c for _, law in m.terms if isinstance(law, PowerLaw)]
                           for m in models])
        self.alpha = np.array([m.alpha for m in models])[:, None]
        self.k = np.array([m.k for m in models])[:, None]
        self.gamma = np.array([m.gamma for m in models])
        dom = [search_domain(m) for m in models]
        self.lo = np.array([d[0] for d in dom])[:, None]
        self.hi = np.array([d[1] for d in dom])[:, None]

    def terms(self, x: Vector, order: int) -> NDArray[np.float64]:
        """Each magnet's term of d^order F at x, shape (M, K, T) (PowerLaw.force)."""
        d = x[:, :, None] - self.pos[:, None, :]
        a = self.alpha[:, :, None]
        rising = np.ones_like(a)
        for j in range(order):
            rising = rising * (a + j)
        coef = -self.c[:, None, :] * (-1) ** order * rising
        return np.asarray(coef * np.sign(d) ** (order + 1) * np.abs(d) ** -(a + order))

    def deriv(self, x: Vector, order: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """d^order F at x and the sum of its terms' magnitudes (force_magnitude)."""
        t = self.terms(x, order)
        val, mag = t.sum(axis=2), np.abs(t).sum(axis=2)
        if order == 0:
            val, mag = val - self.k * x, mag + self.k * np.abs(x)
        elif order == 1:
            val, mag = val - self.k, mag + self.k
        return val, mag

    def root(self, order: int, a: Vector, b: Vector) -> Vector:
        """Root of d^order F in each bracket [a, b] with a sign change (bisection to rounding)."""
        fa = np.sign(self.deriv(a, order)[0])
        a, b = a.copy(), b.copy()
        for _ in range(200):
            mid = 0.5 * (a + b)
            if not np.any((mid > a) & (mid < b)):
                break
            same = np.sign(self.deriv(mid, order)[0]) == fa
            a, b = np.where(same, mid, a), np.where(same, b, mid)
        return 0.5 * (a + b)


def _labels_of(models: list[Model]) -> list[str | None]:
    """:func:`_certain_labels` of models with the same number of attracting terms."""
    bt = _Batch(models)
    lo, hi = bt.lo, bt.hi
    r = bt.root(2, lo, hi)
    m1, s1 = bt.deriv(r, 1)
    # the roots of F' either side of r where F'(r) < 0; else F is monotone on (lo, hi): the
    # pieces (lo, lo), (lo, lo), (lo, hi)
    neg = m1 < 0
    a = np.where(neg, bt.root(1, lo, r), lo)
    b = np.where(neg, bt.root(1, r, hi), lo)
    fa, sa = bt.deriv(a, 0)
    fb, sa_b = bt.deriv(b, 0)
    ok = np.abs(m1) > _CERTAIN * _EPS * s1
    ok &= ~neg | ((np.abs(fa) > _CERTAIN * _EPS * sa) & (np.abs(fb) > _CERTAIN * _EPS * sa_b))
    ends = np.column_stack([lo[:, 0], a[:, 0], b[:, 0], hi[:, 0]])
    vals = np.column_stack([bt.deriv(lo, 0)[0][:, 0], fa[:, 0], fb[:, 0],
                            bt.deriv(hi, 0)[0][:, 0]])
    labels: list[str | None] = []
    change = np.sign(vals[:, :-1]) * np.sign(vals[:, 1:]) < 0
    brackets = bt.root(0, ends[:, :-1], ends[:, 1:])
    d1, s1r = bt.deriv(brackets, 1)
    for i in range(len(models)):
        if not ok[i, 0]:
            labels.append(None)
            continue
        kinds: list[str] = []
        sure = True
        for j in range(3):
            if not change[i, j]:
                continue
            det, tol = -float(d1[i, j]), DEGENERATE_RTOL * float(s1r[i, j])
            if abs(abs(det) - tol) <= 0.5 * tol or abs(det) <= _CERTAIN * _EPS * s1r[i, j]:
                sure = False
                break
            kinds.append(classify(-float(bt.gamma[i]), det, scale=float(s1r[i, j])))
        labels.append((", ".join(kinds) if kinds else "none") if sure else None)
    return labels
