"""Continuation of the fixed points in one parameter, and their folds, pitchforks and Hopf points.

The fixed points are the curve F(x; p) = 0 in the (x, p) plane, F the conservative force per unit
mass (:func:`magfin.physics.model.force_derivative`) of the model ``family(p)``. Every fixed point
(:func:`magfin.dynamics.equilibria.fixed_points`) at the start value, at the end value and at a few
values between that no branch traced so far passes through seeds a branch, followed both ways by
pseudo-arclength continuation (:mod:`magfin.core.arclength`) through folds until it reaches either
end of the range, leaves :func:`magfin.dynamics.equilibria.search_domain` or the parameter's
allowed range. A center and a saddle joined by a fold are one branch. Branches that bifurcate from
a branch point and are not yet traced are switched onto and traced both ways. A closed branch (an
isola) that misses every probe value is not found.

Coordinates are scaled to order one: xi = x / L (L the half gap between the magnets next to the fin
at the start) and pi = (p - start) / (end - start); F is divided by k L.

Derivatives in x are analytic. The model is rebuilt (and validated) for each parameter value and
refuses complex numbers, so derivatives in p are central differences of step h = eps^(1/3) max(|p|,
|end - start|): truncation h^2 F_ppp / 6 and rounding eps |F| / h balance there, about eps^(2/3) =
4e-11 relative (and the truncation vanishes for bias, c, c1, c2, k, in which F is affine). Near a
parameter limit (gamma = 0, say) a one-sided second-order difference is used. These derivatives
enter only Jacobians: the located points solve the exact residuals.

Test functions between consecutive branch points: the p-component of the unit tangent changes sign
at a fold (F_x = 0, F_p != 0); det [J; t] changes sign at a branch point (F_x = F_p = 0). A fold is
located by Newton on (F, F_x) = 0, a branch point by Newton on (F_x, F_p) = 0 (whose Jacobian, the
Hessian of F in (x, p), is regular at a simple branch point where that of (F, F_x) is not); a
branch point with a branch tangent to x = const (F_xx = 0: the other branch turns there) is a
pitchfork, else transcritical. A Hopf point is where the Jacobian's trace -gamma crosses zero on a
branch with det > 0. :class:`~magfin.physics.model.Model` allows no negative damping, so this
happens only where gamma(p) reaches 0, and there the system is conservative: every center is
surrounded by closed orbits at once (the backbone), a degenerate ("vertical") Hopf point. It is
reported with ``degenerate: true``; a branch on which gamma is 0 throughout is neutral everywhere
and reports none.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.arclength import ConvergenceError, Curve, correct, newton, trace
from magfin.core.errors import MagfinError, check_finite
from magfin.core.jsonutil import clean, complex_pairs
from magfin.dynamics.equilibria import FixedPoint, fixed_points
from magfin.dynamics.equilibria import describe as describe_fixed_point
from magfin.studies.scaled_family import Family, ScaledFamily, Vector

#: Seeds and branch ends closer than this (scaled x) are the same fixed point.
_SAME_POINT = 1e-7
#: |F_xx| below this fraction of the Hessian's size makes a branch point a pitchfork.
_PITCHFORK_RTOL = 1e-6
#: Distance (scaled) along a new branch's tangent at which branch switching starts it.
_SWITCH_STEP = 1e-3


@dataclass(frozen=True)
class BranchPoint:
    """A fixed point on a branch.

    Parameters
    ----------
    value : float
        Parameter value (units of the parameter).
    x : float, m
        Position of the fixed point.
    kind : str
        Its kind, as :func:`magfin.dynamics.equilibria.describe` names it.
    eigenvalues : tuple of complex, s^-1
        The two eigenvalues of its Jacobian.
    """

    value: float
    x: float
    kind: str
    eigenvalues: tuple[complex, complex]

    def to_dict(self) -> dict[str, Any]:
        """The point as plain JSON data.

        Returns
        -------
        dict of str to Any
            The fields (SI), eigenvalues as [re, im] pairs, for the JSON.
        """
        return {"value": self.value, "x": self.x, "kind": self.kind,
                "eigenvalues": complex_pairs(self.eigenvalues)}


@dataclass(frozen=True)
class Branch:
    """One branch of fixed points in order of arclength.

    Parameters
    ----------
    points : tuple of BranchPoint
        The branch's points in order of arclength.
    ends : tuple of str
        Why each of its one or two traced halves ends ("from"/"to": at the start/end value,
        "domain": out of the search domain, "limit": the parameter's allowed range,
        "stalled", "max steps").
    """

    points: tuple[BranchPoint, ...]
    ends: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """The branch as plain JSON data.

        Returns
        -------
        dict of str to Any
            The points (each :meth:`BranchPoint.to_dict`) and the ends, for the JSON.
        """
        return {"points": [p.to_dict() for p in self.points], "ends": list(self.ends)}


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation.

    Parameters
    ----------
    kind : str
        "fold", "pitchfork", "transcritical" or "hopf".
    value : float
        Parameter value (units of the parameter).
    x : float, m
        Position of the fixed point there.
    eigenvalues : tuple of complex, s^-1
        The two eigenvalues of its Jacobian.
    branches : tuple of int
        Indices into ``ContinuationResult.branches`` of the branches through it.
    degenerate : bool
        The conservative (vertical) Hopf point at gamma = 0.
    """

    kind: str
    value: float
    x: float
    eigenvalues: tuple[complex, complex]
    branches: tuple[int, ...]
    degenerate: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The bifurcation as plain JSON data.

        Returns
        -------
        dict of str to Any
            The fields (SI), eigenvalues as [re, im] pairs, for the JSON.
        """
        return {"kind": self.kind, "value": self.value, "x": self.x,
                "eigenvalues": complex_pairs(self.eigenvalues),
                "branches": list(self.branches), "degenerate": self.degenerate}


@dataclass(frozen=True)
class ContinuationResult:
    """All fixed-point branches of a family between two parameter values, and their
    bifurcations.

    Parameters
    ----------
    parameter : str
        The family's parameter name (for the JSON).
    start, end : float
        The parameter range (units of the parameter).
    branches : tuple of Branch
        The traced branches.
    bifurcations : tuple of Bifurcation
        The located bifurcations, sorted by value.
    steps : int
        Continuation points computed in all (a cost; not compared, not in the JSON).
    """

    parameter: str
    start: float
    end: float
    branches: tuple[Branch, ...]
    bifurcations: tuple[Bifurcation, ...]
    steps: int = field(default=0, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The result as plain JSON data.

        Returns
        -------
        dict of str to Any
            Parameter, "from", "to", branches and bifurcations, cleaned for JSON.
        """
        return clean({"parameter": self.parameter, "from": self.start, "to": self.end,
                      "branches": [b.to_dict() for b in self.branches],
                      "bifurcations": [b.to_dict() for b in self.bifurcations]})


@dataclass
class _Found:
    """A located bifurcation while the branches are still being traced (scaled point z)."""

    kind: str
    z: Vector
    branches: set[int]
    degenerate: bool


def _check_range(family: Family, start: float, end: float) -> tuple[float, float]:
    start = check_finite("from", start)
    end = check_finite("to", end)
    if start == end:
        raise MagfinError("to", end, "a value different from --from")
    family(start)  # validates the start model (the end may lie beyond a parameter limit)
    return start, end


def continue_fixed_points(family: Family, start: float, end: float, *, name: str = "p",
                          probes: int = 5, ds: float = 0.02,
                          max_steps: int = 4000) -> ContinuationResult:
    """Continue every fixed-point branch of ``family`` from ``start`` to ``end``.

    Parameters
    ----------
    family : callable
        p -> Model; e.g. ``model_family(model, "bias")`` or a design-level one-liner.
    start, end : float
        Parameter range (units of the parameter); ``end < start`` runs downwards.
    name : str
        The parameter's name, for the result.
    probes : int
        Parameter values (evenly spaced, ends included, >= 2) whose fixed points seed branches
        when no branch traced so far passes through them: the ends catch branches born in a
        fold inside the range, the interior ones a pair born and annihilated inside it.
    ds : float
        First step in scaled arclength (the range of p counts 1).
    max_steps : int
        Most steps per branch half.

    Returns
    -------
    ContinuationResult
    """
    start, end = _check_range(family, start, end)
    m0 = family(start)
    lo, hi = m0.domain
    length = 0.5 * (hi - lo)
    sc = ScaledFamily(family, start, end - start, length, m0.k * length)
    curves: list[Curve] = []
    ends: list[tuple[str, ...]] = []
    found: list[_Found] = []
    done = 0
    for pi in np.linspace(0.0, 1.0, max(2, probes)):
        try:
            seeds = fixed_points(sc.model(float(pi)))
        except MagfinError:  # the end value may lie beyond a parameter limit
            continue
        for fp in seeds:
            z = np.array([fp.x / length, float(pi)])
            if _traced(sc, curves, z):
                continue
            halves = [None if (sgn < 0 and pi == 0.0) or (sgn > 0 and pi == 1.0) else
                      trace(sc.residual, z, np.array([0.0, sgn]), bounded=1, bounds=(0.0, 1.0),
                            stop=sc.outside, ds=ds, max_steps=max_steps)
                      for sgn in (-1.0, 1.0)]
            curves.append(_join(sc, halves[0], z, halves[1]))
            ends.append(tuple(_end_label(h) for h in halves if h is not None))
        # switch at the new branch points before the next probe value, so that the branches
        # through them are known as such (a new branch may hold new branch points)
        for _ in range(8):
            for b in range(done, len(curves)):
                _detect(sc, curves[b], b, found)
            done = len(curves)
            new = _switch(sc, curves, found, ds, max_steps)
            if not new:
                break
            for cv, why in new:
                curves.append(cv)
                ends.append(why)
    branches = tuple(_branch(sc, cv, why, [f for f in found if _on(f, b)])
                     for b, (cv, why) in enumerate(zip(curves, ends, strict=True)))
    bifs = sorted((_bifurcation(sc, f) for f in found),
                  key=lambda bf: (bf.value, bf.x))
    steps = sum(len(cv.points) for cv in curves)
    return ContinuationResult(name, start, end, branches, tuple(bifs), steps)


def _end_label(half: Curve) -> str:
    """Why a half-branch ended, with "end" split into the parameter end it reached."""
    if half.reason != "end":
        return half.reason
    return "from" if half.points[-1][1] == 0.0 else "to"


def _traced(sc: ScaledFamily, curves: list[Curve], z: Vector) -> bool:
    """Whether a traced curve passes through the fixed point z (scaled)."""
    for cv in curves:
        pts = cv.points
        if float(np.min(np.max(np.abs(pts - z), axis=1))) <= _SAME_POINT:
            return True
        a, b = pts[:-1, 1] - z[1], pts[1:, 1] - z[1]
        for k in np.nonzero((a * b <= 0) & (a != b))[0]:
            w = a[k] / (a[k] - b[k])
            xi = pts[k, 0] + w * (pts[k + 1, 0] - pts[k, 0])
            if abs(xi - z[0]) <= _SAME_POINT:
                return True  # e.g. at a branch point, where the corrector is singular
            if abs(xi - z[0]) > 0.05:
                continue
            try:
                zc = correct(sc.residual, np.array([xi, z[1]]), np.array([0.0, 1.0]),
                             float(z[1]))[0]
            except (ConvergenceError, np.linalg.LinAlgError, MagfinError):
                continue
            if abs(zc[0] - z[0]) <= _SAME_POINT:
                return True
    return False


def _on(found: _Found, branch: int) -> bool:
    return branch in found.branches and found.kind != "hopf"


def _sign(v: float) -> int:
    return 0 if v == 0 else (1 if v > 0 else -1)


def _detect(sc: ScaledFamily, cv: Curve, b: int, found: list[_Found]
            ) -> None:
    """Locate the bifurcations between consecutive points of one curve into ``found``."""
    pts, tans, dets = cv.points, cv.tangents, cv.dets
    for k in range(len(pts) - 1):
        z: Vector | None = None
        kind = ""
        if _sign(dets[k]) * _sign(dets[k + 1]) < 0:
            z, kind = _locate(sc.hessian, pts[k], pts[k + 1]), "branch"
        elif _sign(tans[k][1]) * _sign(tans[k + 1][1]) < 0:
            z, kind = _locate(sc.fold_system, pts[k], pts[k + 1]), "fold"
        if z is not None:
            if kind == "branch":
                kind = _branch_kind(sc, z)
            _add(found, kind, z, b, False)
    _hopf(sc, cv, b, found)


def _locate(system: Callable[[Vector], tuple[Vector, NDArray[np.float64]]], za: Vector,
            zb: Vector) -> Vector | None:
    """Newton on a bifurcation's defining system from the middle of a bracketing step."""
    try:
        z = newton(system, 0.5 * (za + zb))
    except (ConvergenceError, np.linalg.LinAlgError, MagfinError):
        return None
    span = float(np.max(np.abs(zb - za)))
    inside = bool(np.all(z >= np.minimum(za, zb) - span) and np.all(z <= np.maximum(za, zb) + span))
    return z if inside else None


def _tangent_pair(sc: ScaledFamily, z: Vector) -> tuple[Vector, Vector]:
    """The two branch directions at a simple branch point: the null cone of the Hessian."""
    h = sc.hessian(z)[1]
    a, b, c = h[0, 0], h[0, 1], h[1, 1]
    r = math.hypot(0.5 * (a - c), b)
    phi = math.atan2(b, 0.5 * (a - c))
    w = math.acos(max(-1.0, min(1.0, -0.5 * (a + c) / r))) if r > 0 else 0.0
    return tuple(np.array([math.cos(th), math.sin(th)])  # type: ignore[return-value]
                 for th in (0.5 * (phi + w), 0.5 * (phi - w)))


def _branch_kind(sc: ScaledFamily, z: Vector) -> str:
    h = sc.hessian(z)[1]
    return ("pitchfork" if abs(h[0, 0]) <= _PITCHFORK_RTOL * float(np.max(np.abs(h)))
            else "transcritical")


def _add(found: list[_Found], kind: str, z: Vector, b: int,
         degenerate: bool) -> None:
    for f in found:
        if f.kind == kind and float(np.max(np.abs(f.z - z))) <= 1e-8:
            f.branches.add(b)
            return
    found.append(_Found(kind, z, {b}, degenerate))


def _hopf(sc: ScaledFamily, cv: Curve, b: int, found: list[_Found]) -> None:
    """Points with det > 0 where the trace -gamma(p) is 0 and a neighbour's is not.

    :class:`~magfin.physics.model.Model` refuses gamma < 0, so the trace never changes sign along a
    branch: it can only reach 0, at the end of a range in gamma (or any family whose gamma
    reaches 0 at a branch point), and the system is conservative there (a degenerate Hopf point).
    """
    pts = cv.points
    tr = [-sc.model(float(z[1])).gamma for z in pts]
    for k, z in enumerate(pts):
        if -sc.g(float(z[0]), float(z[1]), 1) <= 0 or tr[k] != 0:
            continue
        if any(tr[j] != 0 for j in (k - 1, k + 1) if 0 <= j < len(pts)):
            _add(found, "hopf", z.copy(), b, True)


def _switch(sc: ScaledFamily, curves: list[Curve], found: list[_Found],
            ds: float, max_steps: int) -> list[tuple[Curve, tuple[str, ...]]]:
    """Trace the branches through located branch points that no traced branch follows."""
    new: list[tuple[Curve, tuple[str, ...]]] = []
    for f in found:
        if f.kind not in ("pitchfork", "transcritical"):
            continue
        zb = f.z
        secants = []
        for b in f.branches:
            pts = curves[b].points
            k = int(np.argmin(np.max(np.abs(pts - zb), axis=1)))
            nb = pts[min(k + 1, len(pts) - 1)] - pts[max(k - 1, 0)]
            secants.append(nb / np.linalg.norm(nb))
        for d in _tangent_pair(sc, zb):
            if any(abs(float(s @ d)) > math.cos(0.35) for s in secants):
                continue
            halves: list[Curve | None] = []
            for sgn in (-1.0, 1.0):
                zs = zb + sgn * _SWITCH_STEP * d
                try:
                    z1 = correct(sc.residual, zs, d, float(d @ zs))[0]
                except (ConvergenceError, np.linalg.LinAlgError, MagfinError):
                    halves.append(None)
                    continue
                halves.append(trace(sc.residual, z1, sgn * d, bounded=1, bounds=(0.0, 1.0),
                                    stop=sc.outside, ds=ds, max_steps=max_steps))
            cv = _join(sc, halves[0], zb, halves[1])
            f.branches.add(len(curves) + len(new))
            new.append((cv, tuple(_end_label(h) if h is not None else "stalled"
                                  for h in halves)))
    return new


def _join(sc: ScaledFamily, minus: Curve | None, zb: Vector, plus: Curve | None) -> Curve:
    """One curve from the two halves started at a branch point (``minus`` reversed first)."""
    jb = sc.residual(zb)[1]
    pts, tans, dets = [], [], []
    # a half traced from zb itself (a seed) starts with it: keep zb once
    skip = [0 if h is None or np.any(h.points[0] != zb) else 1 for h in (minus, plus)]
    if minus is not None:
        pts.append(minus.points[skip[0]:][::-1])
        tans.append(-minus.tangents[skip[0]:][::-1])
        dets.append(-minus.dets[skip[0]:][::-1])
    t0 = (plus.tangents[0] if plus is not None else -minus.tangents[0])  # type: ignore[union-attr]
    pts.append(zb[None, :])
    tans.append(t0[None, :])
    dets.append(np.array([float(np.linalg.det(np.vstack([jb, t0])))]))
    if plus is not None:
        pts.append(plus.points[skip[1]:])
        tans.append(plus.tangents[skip[1]:])
        dets.append(plus.dets[skip[1]:])
    return Curve(np.vstack(pts), np.vstack(tans), np.concatenate(dets), "switched",
                 sum(h.rejected for h in (minus, plus) if h is not None))


def _describe(sc: ScaledFamily, z: Vector) -> FixedPoint:
    return describe_fixed_point(sc.model(float(z[1])), sc.length * float(z[0]))


def _branch(sc: ScaledFamily, cv: Curve, ends: tuple[str, ...],
            bifs: list[_Found]) -> Branch:
    """Branch points in arclength order, with the located bifurcations on it inserted."""
    pts = [z for z in cv.points]
    for zb in (f.z for f in bifs):
        k = int(np.argmin(np.max(np.abs(np.array(pts) - zb), axis=1)))
        if float(np.max(np.abs(pts[k] - zb))) <= 1e-12:
            continue
        # insert beside the nearest point, on the side where the branch passes it
        before = k > 0 and (k + 1 == len(pts) or float(
            np.linalg.norm(pts[k - 1] - zb)) < float(np.linalg.norm(pts[k + 1] - zb)))
        pts.insert(k if before else k + 1, zb)
    out = []
    for z in pts:
        fp = _describe(sc, z)
        out.append(BranchPoint(sc.p(float(z[1])), fp.x, fp.kind, fp.eigenvalues))
    return Branch(tuple(out), ends)


def _bifurcation(sc: ScaledFamily, f: _Found) -> Bifurcation:
    fp = _describe(sc, f.z)
    return Bifurcation(f.kind, sc.p(float(f.z[1])), fp.x, fp.eigenvalues,
                       tuple(sorted(f.branches)), f.degenerate)


#: Steps at most when each rebuilds a force-law table (a part under the exact or magpylib law).
TABULATED_MAX_STEPS = 500  # ~20 ms a table: about 10 s of tables at most
