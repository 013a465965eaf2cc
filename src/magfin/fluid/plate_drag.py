"""Drag of a plate oscillating normal to itself: C_d against the Keulegan–Carpenter number.

In oscillatory flow of small excursion a sharp-edged plate sheds its edge vortices into the
flow it meets again half a cycle later, and its drag coefficient is several times the steady
value. Graham (1980, J. Fluid Mech. 97, 331–346, "The forces on sharp-edged cylinders in
oscillatory flow at low Keulegan–Carpenter numbers") showed by a vortex-sheet similarity
argument that it grows like ``KC^(-1/3)`` as KC falls for a flat plate. The law magfin uses is
the fit of Luhar & Nepf (2016, J. Fluids Struct. 61, 20–41, "Wave-induced dynamics of flexible
blades", their Morison model of flexible plates in waves) to the flat-plate measurements of
Keulegan & Carpenter (1958, J. Res. Natl. Bur. Stand. 60(5), 423–440) and Sarpkaya & O'Keefe
(1996, J. Offshore Mech. Arct. Eng. 118, 1–6)::

    C_d(KC) = max(10 KC^(-1/3), C_d,steady)        KC = U_m T / w = 2 pi A / w

(Luhar & Nepf take C_d,steady = 1.95; magfin takes its steady plate value
:data:`magfin.fluid.hydrodynamics.FLAT_PLATE_DRAG`, 1.98, so that the law meets the steady drag
at KC = (10/1.98)^3 ≈ 129 and keeps it beyond: the large-KC limit is the steady plate).

Range and what magfin does outside it. The fit is for separated flow. magfin applies it for
KC >= :data:`KC_MIN` = 1 and holds C_d at its KC = 1 value (10) below: the ``KC^(-1/3)`` growth is
Graham's asymptotic result, and measurements on flexible sharp-edged beams at KC of order 0.1–1
(Bidkar et al. 2009, J. Fluid Mech. 634, 269–289) show a nonlinear damping that grows in
proportion to KC, i.e. a C_d that levels off rather than growing without bound. Strips below
KC_MIN are counted and flagged (:class:`StripDrag`), and so is a flow whose excursion is thinner
than the Stokes layer ``sqrt(2 nu/omega)``, where the flow stays attached and the drag is viscous
and linear, which this law does not describe. The fit has no Reynolds-number dependence of its
own; the Stokes-layer check is where Re (through the frequency parameter) enters.

No digitised data points of the two experiments were at hand when this was written: the test
checks the law as Luhar & Nepf state it (coefficient, exponent, the steady floor), its limits,
and the strip integral against an independent quadrature, not against the measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.structure.beamshape import deflection_shape

FloatArray = NDArray[np.floating[Any]]

#: Coefficient and exponent of the low-KC law C_d = a KC^b (Luhar & Nepf 2016, after Graham 1980).
KC_COEFFICIENT = 10.0
KC_EXPONENT = -1.0 / 3.0
#: Lowest KC (-) the law is applied at; below it C_d is held at C_d(KC_MIN) and flagged.
KC_MIN = 1.0

#: Gauss–Legendre nodes per panel and panels per piece of the strip quadrature (the integrand
#: has kinks where KC crosses KC_MIN and the steady crossover, and |phi|^(8/3) at the supports:
#: 8 x 256 resolves them to ~1e-9 relative, checked against scipy's adaptive quad in the tests).
_NODES, _PANELS = 8, 256
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(_NODES)


def plate_drag_coefficient(kc: ArrayLike, *, steady: float) -> FloatArray:
    """C_d (-) of a flat plate oscillating normal to itself at Keulegan–Carpenter number ``kc``.

    ``max(10 max(KC, 1)^(-1/3), steady)`` (Luhar & Nepf 2016; see the module docstring).

    Parameters
    ----------
    kc : array_like, -
        KC = 2 pi A/w (-), >= 0, any shape.
    steady : float, -
        The steady-flow C_d (-) the law tends to at large KC, >= 0.

    Returns
    -------
    ndarray, -
        C_d, the shape of ``kc``.
    """
    cd0 = check_finite("fluid.drag_coefficient", steady, nonnegative=True)
    k = np.asarray(kc, dtype=float)
    if np.any(~np.isfinite(k) | (k < 0)):
        raise MagfinError("keulegan_carpenter", k.tolist() if k.ndim else float(k),
                          "finite numbers >= 0")
    return np.asarray(np.maximum(KC_COEFFICIENT * np.maximum(k, KC_MIN) ** KC_EXPONENT, cd0))


@dataclass(frozen=True)
class StripDrag:
    """The strip-integrated quadratic drag of the fin and its thrust section at amplitude A (SI).

    Parameters
    ----------
    weight : float
        ``∫ C_d(KC(s)) |phi|^3 w(s) ds`` (m^2): the drag constant is ``beta = rho/2 * weight``.
    steady_weight : float, m^2
        The same with the steady C_d everywhere (m^2).
    effective_coefficient : float, -
        weight / steady_weight * C_d,steady (-): the one C_d that gives the same drag.
    kc_max : float, -
        The largest local KC on the fin or its section (-).
    below_fit_fraction : float, -
        Share (-) of the drag from strips with KC < KC_MIN (held at C_d(KC_MIN)).
    """

    weight: float
    steady_weight: float
    effective_coefficient: float
    kc_max: float
    below_fit_fraction: float

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain JSON data.

        Returns
        -------
        dict of str to float
            Each field in its unit.
        """
        return {f: getattr(self, f) for f in self.__dataclass_fields__}


def strip_quadrature(a: float, b: float) -> tuple[FloatArray, FloatArray]:
    """Composite Gauss–Legendre nodes and weights on [a, b] for the drag's strips
    (``_NODES`` nodes on each of ``_PANELS`` panels).

    Parameters
    ----------
    a, b : float, m
        The interval along the fin.

    Returns
    -------
    (ndarray, ndarray), shape (_NODES * _PANELS,) each
        Nodes (m) and weights (m).
    """
    x, w = _GAUSS_X, _GAUSS_W
    edges = np.linspace(a, b, _PANELS + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


#: Strip drags :func:`strip_drag` keeps: a design family (a continuation in the fin's thickness
#: or the magnets' gap) rebuilds thousands of designs whose fin outline, and so drag, is one.
_KEPT = 256


@lru_cache(_KEPT)
def strip_drag(length: float, magnet_position: float, width: float, amplitude: float, *,
               steady: float, extension: float = 0.0, chord: float = 0.0) -> StripDrag:
    """Quadratic drag of the fin strip by strip, each strip at its own KC, at magnet amplitude A.

    A strip at ``s`` moves with amplitude ``A |phi(s)|`` (the static shape,
    :func:`magfin.structure.beamshape.deflection_shape`), so its KC is ``2 pi A |phi|/w`` with
    ``w`` the local width (the fin's between the supports, the chord on the thrust section).
    Virtual work of the Morison strips gives the generalised force ``-beta |v| v`` at the magnet
    with ``beta = rho/2 ∫ C_d(KC(s)) w(s) |phi(s)|^3 ds``: a quadratic-drag constant that depends
    on the amplitude it was evaluated at.

    Parameters
    ----------
    length, magnet_position : float, m
        L and y of the beam (m), 0 < y < L.
    width : float, m
        The fin's width w (m), > 0.
    amplitude : float, m
        A at the magnet (m), > 0.
    steady : float, -
        Steady C_d (-), >= 0.
    extension, chord : float, m
        Thrust section beyond the second support: its length l_c (m, >= 0) and chord (m).

    Returns
    -------
    StripDrag
        The same (frozen) object for the same arguments: the last :data:`_KEPT` are kept.
    """
    a = check_finite("fluid.amplitude", amplitude, positive=True, unit="m")
    pieces = [(0.0, magnet_position, width), (magnet_position, length, width)]
    if extension > 0:
        pieces.append((length, length + extension, chord))
    weight = steady_w = below = 0.0
    kc_max = 0.0
    for lo, hi, wd in pieces:
        s, q = strip_quadrature(lo, hi)
        phi = np.abs(deflection_shape(s, length, magnet_position))
        kc = 2 * math.pi * a * phi / wd
        cd = plate_drag_coefficient(kc, steady=steady)
        part = wd * cd * phi**3 * q
        weight += float(np.sum(part))
        below += float(np.sum(part[kc < KC_MIN]))
        steady_w += float(np.sum(wd * steady * phi**3 * q))
        kc_max = max(kc_max, float(np.max(kc)))
    eff = steady * weight / steady_w if steady_w > 0 else 0.0
    return StripDrag(weight=weight, steady_weight=steady_w, effective_coefficient=eff,
                     kc_max=kc_max, below_fit_fraction=below / weight if weight > 0 else 0.0)


def stokes_layer(kinematic_viscosity: float, omega: float) -> float:
    """Thickness sqrt(2 nu/omega) (m) of the oscillating boundary layer (Stokes' second problem;
    Batchelor, *An Introduction to Fluid Dynamics*, 1967, sec. 4.3).

    Parameters
    ----------
    kinematic_viscosity : float, m^2/s
        nu, > 0.
    omega : float, rad/s
        Angular frequency, > 0.

    Returns
    -------
    float, m
    """
    nu = check_finite("kinematic viscosity", kinematic_viscosity, positive=True, unit="m^2/s")
    w = check_finite("omega", omega, positive=True, unit="rad/s")
    return math.sqrt(2 * nu / w)


def sampled_strip_drag(s: ArrayLike, phi: ArrayLike, width: ArrayLike, amplitude: float, *,
                       steady: float, kc: bool = True) -> StripDrag:
    """:func:`strip_drag` for a deflection shape given by samples (a flexible fin's mode).

    ``beta = rho/2 ∫ C_d(KC(s)) w(s) |phi(s)|^3 ds`` with ``KC = 2 pi A |phi|/w``, by the
    trapezoidal rule on the samples (second order: on the static shape at the 41 nodes of a
    40-element beam it is within 2e-4 of :func:`strip_drag`, tested).

    Parameters
    ----------
    s : array_like, m
        Positions along the fin (m), increasing, shape (p,).
    phi : array_like, -
        The shape there (-), 1 at the magnet, shape (p,).
    width : array_like, m
        The local width (m), > 0, shape (p,) or scalar.
    amplitude : float, m
        A at the magnet (m), > 0.
    steady : float, -
        Steady C_d (-), >= 0.
    kc : bool
        Each sample's C_d from its KC (:func:`plate_drag_coefficient`); False: ``steady``
        everywhere (``drag_model = "steady"``).

    Returns
    -------
    StripDrag
    """
    a = check_finite("fluid.amplitude", amplitude, positive=True, unit="m")
    x = np.asarray(s, dtype=float)
    p = np.abs(np.asarray(phi, dtype=float))
    w = np.broadcast_to(np.asarray(width, dtype=float), x.shape)
    if x.ndim != 1 or p.shape != x.shape or len(x) < 2 or np.any(np.diff(x) <= 0) \
            or np.any(~np.isfinite(p)) or np.any(~(w > 0)):
        raise MagfinError("shape samples", {"s": x.shape, "phi": p.shape},
                          "increasing positions (m) and finite shape values of one length >= 2, "
                          "widths > 0 (m)")
    k = 2 * math.pi * a * p / w
    cd = plate_drag_coefficient(k, steady=steady) if kc else np.full_like(p, steady)
    part = w * cd * p**3
    below = np.where(k < KC_MIN, part, 0.0) if kc else np.zeros_like(part)
    weight = float(np.trapezoid(part, x))
    steady_w = float(np.trapezoid(w * steady * p**3, x))
    eff = steady * weight / steady_w if steady_w > 0 else 0.0
    return StripDrag(weight=weight, steady_weight=steady_w, effective_coefficient=eff,
                     kc_max=float(np.max(k)),
                     below_fit_fraction=float(np.trapezoid(below, x)) / weight if weight > 0
                     else 0.0)
