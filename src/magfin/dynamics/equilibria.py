"""Fixed points of the actuator, their linear stability, and their branches in a parameter.

Fixed points are the roots of F(x) = sum_i f_i(x) - k x between the magnets next to the fin (v = 0),
found by :func:`magfin.dynamics.roots.force_roots`: none is missed, each is polished in extended
precision, and a multiple root (the triple root at the pitchfork, the double root at a fold) is one
fixed point with its multiplicity, whatever the rounding of the platform (see that module for how).
"""

from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from magfin.core.jsonutil import clean, complex_pairs
from magfin.dynamics.roots import XTOL, brentq, derivative_scale, force_roots
from magfin.physics.contact import Contact, contact_positions, contact_sides
from magfin.physics.energetics import potential, potential_magnitude
from magfin.physics.model import Model, critical_ratio, determinant

#: Relative size of |Det| below which a fixed point is degenerate (scale: k plus the sum of the
#: magnitudes of the magnetic stiffness terms); well above rounding (1e-16), below any real design.
DEGENERATE_RTOL = 1e-12


@dataclass(frozen=True)
class FixedPoint:
    """One fixed point (x*, 0).

    Parameters
    ----------
    x : float, m
        Position (m).
    kind : str
        "center", "saddle", "stable focus", "unstable focus", "stable node", "unstable node" or
        "degenerate".
    trace, det : float
        Trace (s^-1) and determinant (s^-2) of the Jacobian.
    eigenvalues : (complex, complex)
        The two eigenvalues (s^-1), complex.
    energy : float, J/kg
        Potential energy per unit mass V(x*) (J/kg), V(0) = 0.
    multiplicity : int
        Multiplicity of x* as a root of F: 1 for a simple root, 2 at a fold (saddle-node), 3 at
        the pitchfork; a multiple root is always ``"degenerate"``.
    """

    x: float
    kind: str
    trace: float
    det: float
    eigenvalues: tuple[complex, complex]
    energy: float
    multiplicity: int = 1

    def to_dict(self) -> dict[str, Any]:
        """The fixed point as plain JSON data.

        Returns
        -------
        dict of str to Any
            x (m), kind, trace (s^-1), det (s^-2), eigenvalues as [re, im] (s^-1), energy (J/kg),
            multiplicity.
        """
        return {"x": self.x, "kind": self.kind, "trace": self.trace, "det": self.det,
                "eigenvalues": complex_pairs(self.eigenvalues),
                "energy": self.energy, "multiplicity": self.multiplicity}


@dataclass(frozen=True)
class EquilibriumAnalysis:
    """All fixed points of a model, sorted by x, with the well around the center.

    Parameters
    ----------
    points : tuple of FixedPoint
        The fixed points, sorted by position.
    center : FixedPoint or None
        The stable point (center/focus/node) closest to the fin's rest position, or None.
    saddle_left, saddle_right : FixedPoint or None
        The saddles bounding the center's well on each side (None where the fin can fall onto the
        magnet without crossing a saddle, which cannot happen for attracting magnets).
    barrier : float or None, J/kg
        Energy per unit mass (J/kg) of the lower bounding saddle above the center, or None.
    max_amplitude : float or None, m
        Largest amplitude (m) of bounded orbits around the center: the larger distance from the
        center to a turning point of the separatrix (the orbit at the lower saddle's energy), or
        None.
    amplitude_limits : (float, float) or None, m
        (negative, positive) displacements from the center (m) of the separatrix's two turning
        points: a release at rest at ``center + A`` stays bounded for ``limits[0] < A <
        limits[1]``. For a symmetric design both are the saddles' distance.
    """

    points: tuple[FixedPoint, ...]
    center: FixedPoint | None
    saddle_left: FixedPoint | None
    saddle_right: FixedPoint | None
    barrier: float | None
    max_amplitude: float | None
    amplitude_limits: tuple[float, float] | None = None

    @property
    def has_center(self) -> bool:
        return self.center is not None

    def to_dict(self) -> dict[str, Any]:
        """The analysis as plain JSON data.

        Returns
        -------
        dict of str to Any
            The fixed points, the center's and saddles' x (m), the barrier (J/kg) and the amplitude
            limits (m).
        """
        return {"equilibria": [p.to_dict() for p in self.points],
                "center": None if self.center is None else self.center.x,
                "saddle_left": None if self.saddle_left is None else self.saddle_left.x,
                "saddle_right": None if self.saddle_right is None else self.saddle_right.x,
                "barrier": self.barrier, "max_amplitude": self.max_amplitude,
                "amplitude_limits": None if self.amplitude_limits is None
                else list(self.amplitude_limits)}


def classify(trace: float, det: float, *, scale: float = 1.0) -> str:
    """Name a planar fixed point from the trace (s^-1) and determinant (s^-2) of its Jacobian.

    Parameters
    ----------
    trace : float, s^-1
        Trace of the Jacobian.
    det : float, s^-2
        Its determinant.
    scale : float, s^-2
        Size of det's rounding reference: |det| <= DEGENERATE_RTOL * scale is degenerate.

    Returns
    -------
    str
        "saddle", "center", "stable focus", "unstable node", ..., or "degenerate".
    """
    tol = DEGENERATE_RTOL * scale
    if abs(det) <= tol:
        return "degenerate"
    if det < 0:
        return "saddle"
    disc = trace * trace - 4 * det
    if abs(trace) <= math.sqrt(tol):
        return "center"
    stab = "stable" if trace < 0 else "unstable"
    return f"{stab} focus" if disc < 0 else f"{stab} node"


#: Fixed points are sought between the magnets next to the fin, less this fraction of the gap at
#: each end (30 pm for the paper's design): a root closer to a magnet's center than that would lie
#: inside the magnet's body for any real magnet, where the point-dipole model means nothing.
SEARCH_MARGIN = 1e-9


def search_domain(model: Model) -> tuple[float, float]:
    """The interval (m) in which :func:`fixed_points` finds every fixed point.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.

    Returns
    -------
    (float, float), m
    """
    lo, hi = model.domain
    width = hi - lo
    return lo + SEARCH_MARGIN * width, hi - SEARCH_MARGIN * width


def fixed_points(model: Model) -> tuple[FixedPoint, ...]:
    """All fixed points between the magnets next to the fin, sorted by x.

    Every root in :func:`search_domain` is found (see :mod:`magfin.dynamics.roots`), and each
    reported point has a residual |F(x*)| below :data:`~magfin.dynamics.roots.RESIDUAL_RTOL` of
    the size of F's terms there.

    Parameters
    ----------
    model : Model
        Model constants (gamma only enters the classification, not the positions).

    Returns
    -------
    tuple of FixedPoint
    """
    lo, hi = search_domain(model)
    return tuple(describe(model, x, multiplicity=m) for x, m in force_roots(model, lo, hi))


def describe(model: Model, x: float, *, multiplicity: int = 1) -> FixedPoint:
    """The fixed point at ``x`` (m): its stability, Jacobian trace, determinant and energy.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.
    x : float, m
        A root of F.
    multiplicity : int
        Its multiplicity as a root of F, >= 1; a multiple root is degenerate.

    Returns
    -------
    FixedPoint
    """
    det = float(determinant(model, x))
    trace = 0.0 - model.gamma
    scale = derivative_scale(model, [x], 1)[0]
    kind = "degenerate" if multiplicity > 1 else classify(trace, det, scale=scale)
    sq = cmath.sqrt(trace * trace - 4 * det)
    eig = ((trace - sq) / 2, (trace + sq) / 2)
    return FixedPoint(x=float(x), kind=kind, trace=trace, det=det, eigenvalues=eig,
                      energy=float(potential(model, x)), multiplicity=multiplicity)


@functools.lru_cache(maxsize=256)
def analyse(model: Model) -> EquilibriumAnalysis:
    """Fixed points plus the center nearest the rest position, its bounding saddles and barrier.

    Computed once per model (models are frozen and hashable; the result is immutable), so the
    figures, runs and tables of one design share one fixed-point search.

    Examples
    --------
    The paper's design: a center at the origin between saddles at +-3.484 mm (roots of eq. 6):

    >>> from magfin.design.files import paper_design
    >>> an = analyse(paper_design().model())
    >>> an.center.kind, round(1e3 * an.saddle_right.x, 3)
    ('center', 3.484)
    """
    pts = fixed_points(model)
    stable = [p for p in pts if p.det > 0 and p.kind != "degenerate"]
    if not stable:
        return EquilibriumAnalysis(pts, None, None, None, None, None)
    center = min(stable, key=lambda p: abs(p.x))
    left = [p for p in pts if p.x < center.x and p.kind in ("saddle", "degenerate")]
    right = [p for p in pts if p.x > center.x and p.kind in ("saddle", "degenerate")]
    sl = max(left, key=lambda p: p.x) if left else None
    sr = min(right, key=lambda p: p.x) if right else None
    bounds = [s for s in (sl, sr) if s is not None]
    if not bounds:
        return EquilibriumAnalysis(pts, center, sl, sr, None, None)
    low = min(bounds, key=lambda s: s.energy)
    barrier = low.energy - center.energy
    limits = _separatrix_limits(model, center.x, low, sl, sr)
    return EquilibriumAnalysis(pts, center, sl, sr, barrier, max(abs(limits[0]), limits[1]),
                               limits)


def _separatrix_limits(model: Model, xc: float, low: FixedPoint, sl: FixedPoint | None,
                       sr: FixedPoint | None) -> tuple[float, float]:
    """Turning points of the separatrix through the lower saddle, relative to the center."""
    e = low.energy
    lo, hi = search_domain(model)
    out = []

    def g(x: float) -> float:
        return float(potential(model, x)) - e

    for s, edge in ((sl, lo), (sr, hi)):
        # a saddle level with the lower one to rounding (symmetric designs) is itself the limit:
        # root-finding V = E there would only resolve x to the square root of rounding
        level = s is not None and abs(s.energy - e) <= 64 * np.finfo(float).eps * (
            abs(e) + _potential_scale(model, s.x))
        if s is low or level:
            assert s is not None
            out.append(s.x - xc)
            continue
        far = edge if s is None else s.x
        if g(far) < 0:  # energy never reaches the separatrix's on this side before `far`
            out.append(far - xc)
            continue
        if g(xc) >= 0:  # barrier at rounding level: center and saddle about to merge
            out.append(0.0)
            continue
        root = brentq(g, xc, far, xtol=XTOL, rtol=4 * np.finfo(float).eps, maxiter=500)
        out.append(root - xc)
    return out[0], out[1]


@dataclass(frozen=True)
class TravelLimits:
    """How far the fin can swing about its center without escaping or touching a magnet.

    Parameters
    ----------
    limits : (float, float), m
        (negative, positive) displacements (m) from the center of the turning points of the
        largest orbit that neither crosses the separatrix nor reaches a contact point: a release
        at rest at ``center + A`` is safe for ``limits[0] <= A <= limits[1]``.
    max_amplitude : float, m
        The larger of the two magnitudes (m).
    limited_by : str
        ``"separatrix"`` (the well's saddle comes first) or ``"contact"`` (the fin magnet touches
        a fixed magnet before the orbit reaches the separatrix).
    separatrix_amplitude : float or None, m
        The separatrix's own reach (:attr:`EquilibriumAnalysis.max_amplitude`, m), or None.
    contact_distance : (float, float), m
        The center-to-center contact distances used (m), (left, right).
    """

    limits: tuple[float, float]
    max_amplitude: float
    limited_by: str
    separatrix_amplitude: float | None
    contact_distance: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """The limits as JSON data: the fields (m, and ``limited_by``), tuples as lists.

        Returns
        -------
        dict of str to Any
        """
        return {"limits": list(self.limits), "max_amplitude": self.max_amplitude,
                "limited_by": self.limited_by, "separatrix_amplitude": self.separatrix_amplitude,
                "contact_distance": list(self.contact_distance)}


def travel_limits(model: Model, contact_distance: Contact) -> TravelLimits | None:
    """The largest safe oscillation about the center: bounded *and* clear of the magnets.

    The orbit's energy is capped by the lowest of the potential at the bounding saddles and at
    the two contact points (the fin magnet's center ``contact_distance`` (m) from the magnets
    next to the fin) that lie inside the well; its turning points at that energy are the limits.
    None without a center.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).

    Returns
    -------
    TravelLimits or None
    """
    an = analyse(model)
    if an.center is None:
        return None
    xc = an.center.x
    cl, cr = contact_positions(model, contact_distance)
    sep = an.max_amplitude
    if not cl < xc < cr:  # the center itself is in contact
        return TravelLimits((0.0, 0.0), 0.0, "contact", sep, contact_sides(contact_distance))
    sides = []
    for saddle, contact in ((an.saddle_left, cl), (an.saddle_right, cr)):
        if saddle is None or (contact > saddle.x if contact < xc else contact < saddle.x):
            sides.append((contact, "contact"))
        else:
            sides.append((saddle.x, "separatrix"))
    energies = [float(potential(model, b)) for b, _ in sides]
    cap = min(energies)
    binding = sides[energies.index(cap)][1]
    out = []
    for (bound, _), e in zip(sides, energies, strict=True):
        # level with the cap to rounding (symmetric designs): the bound itself is the limit
        if e - cap <= 64 * np.finfo(float).eps * (abs(cap) + _potential_scale(model, bound)):
            out.append(bound - xc)
            continue

        def g(x: float) -> float:
            return float(potential(model, x)) - cap
        out.append(brentq(g, min(xc, bound), max(xc, bound), xtol=XTOL,
                           rtol=4 * np.finfo(float).eps, maxiter=500) - xc)
    limits = (out[0], out[1])
    return TravelLimits(limits, max(abs(limits[0]), abs(limits[1])), binding, sep,
                        contact_sides(contact_distance))


def _potential_scale(model: Model, x: float) -> float:
    """Sum of magnitudes of the terms of V(x) (J/kg): the reference of its rounding error."""
    return float(potential_magnitude(model, x))


def fppoly3(model: Model, x: np.ndarray) -> np.ndarray:
    """The symmetric fixed-point polynomial, paper eq. (fppoly3), for alpha = 4 (m^9 s^-2).

    ``x [8 c x0 (x^2 + x0^2) - k (x^2 - x0^2)^4]``; its roots are the fixed points.

    Parameters
    ----------
    model : Model
        A symmetric model with alpha = 4.
    x : ndarray, m
        Positions, any shape.

    Returns
    -------
    ndarray, m^9 s^-2
        The shape of ``x``.
    """
    if not model.is_symmetric or model.alpha != 4:
        raise ValueError("fppoly3 holds for the symmetric design with alpha = 4")
    c, x0 = model.c[1], model.positions[1]
    xa = np.asarray(x, dtype=float)
    return np.asarray(xa * (8 * c * x0 * (xa**2 + x0**2) - model.k * (xa**2 - x0**2) ** 4))


def symmetric_summary(model: Model) -> dict[str, float] | None:
    """Det at the origin (eq. tradeoff) and the critical ratio, for a symmetric design.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.

    Returns
    -------
    dict of str to float or None
        ``c_over_k``, ``critical_c_over_k`` (m^(alpha+1)), ``det_origin`` (s^-2); None: asymmetric.
    """
    if not model.is_symmetric:
        return None
    x0 = model.positions[1]
    return {"c_over_k": model.c[1] / model.k,
            "critical_c_over_k": critical_ratio(x0, model.alpha),
            "det_origin": model.k - 2 * model.alpha * model.c[1] / x0 ** (model.alpha + 1)}


@dataclass(frozen=True)
class Branches:
    """Fixed points along a parameter sweep (paper Fig. 5).

    Parameters
    ----------
    parameter : ndarray
        Swept values (units of the parameter).
    centers, saddles_left, saddles_right : ndarray, m
        Position (m) of the center and of its bounding saddles at each value; NaN where absent.
        Where the center is gone, the saddles left on either side of its last position.
    annihilation : float or None
        First swept value at which the center is gone (it met a saddle), or None.
    """

    parameter: np.ndarray
    centers: np.ndarray
    saddles_left: np.ndarray
    saddles_right: np.ndarray
    annihilation: float | None

    def to_dict(self) -> dict[str, Any]:
        """As JSON data: parameter, center, saddle_left, saddle_right (m, NaN: None), annihilation.

        Returns
        -------
        dict of str to Any
        """
        return {"parameter": [float(p) for p in self.parameter], "center": clean(self.centers),
                "saddle_left": clean(self.saddles_left),
                "saddle_right": clean(self.saddles_right), "annihilation": self.annihilation}


def branches(models: list[Model], parameter: np.ndarray) -> Branches:
    """Track the center and its saddles over a list of models (one per parameter value).

    Parameters
    ----------
    models : list of Model
        One model per parameter value.
    parameter : ndarray, shape (n,)
        The parameter values, in their unit.

    Returns
    -------
    Branches
    """
    n = len(models)
    cen, sl, sr = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    ann = None
    last_center = 0.0
    for i, m in enumerate(models):
        an = analyse(m)
        if an.center is None:
            if ann is None and i > 0:
                ann = float(parameter[i])
            # the saddles that outlive the center, on either side of where it was
            left = [p.x for p in an.points if p.kind == "saddle" and p.x < last_center]
            right = [p.x for p in an.points if p.kind == "saddle" and p.x > last_center]
            sl[i] = max(left) if left else np.nan
            sr[i] = min(right) if right else np.nan
            continue
        cen[i] = last_center = an.center.x
        sl[i] = an.saddle_left.x if an.saddle_left else np.nan
        sr[i] = an.saddle_right.x if an.saddle_right else np.nan
    return Branches(np.asarray(parameter, dtype=float), cen, sl, sr, ann)
