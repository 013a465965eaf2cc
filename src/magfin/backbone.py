"""The backbone: natural frequency of the undamped fin as a function of its amplitude.

The conservative orbit (gamma = 0; a constant solenoid bias allowed) released at rest from
``x* + A``, with ``x*`` the center, has the period::

    T = 2 ∫ dx / sqrt(2 (E - V(x)))     between its two turning points,

which :func:`exact_period` evaluates by Gauss-Legendre quadrature, vectorised over amplitudes.
The integral is split at the center; on each side, with ``a`` the signed turning point measured
from ``x*``, the substitution ``s = a cos(phi)`` turns the inverse-square-root endpoint singularity
into a smooth integrand::

    T = sqrt(2) sum_sides ∫_0^{pi/2} |a| sin(phi) / sqrt(W(a) - W(a cos phi)) dphi

where ``W(s) = V(x* + s) - V(x*)`` (J/kg). Two things keep the error at rounding level:

* No cancellation in ``W(a) - W(s)``. The spring gives ``k a^2 sin^2(phi)/2`` exactly; each magnet
  term is written with its tangent at the center removed, ``phi_p(u) = (1+u)^p - 1 - p u`` with
  ``p = 1 - alpha``, and the difference ``phi_p(u + h) - phi_p(u)`` is rearranged into two terms of
  one sign (:func:`_phi_increment`), evaluated by a power series for small arguments and by
  ``expm1``/``log1p`` otherwise. The result has full relative accuracy for amplitudes down to the
  underflow limit and at nodes next to the turning point.
* The separatrix. Close to a saddle the integrand has a near singularity just beyond the turning
  point (at ``phi ≈ i eps`` with ``eps ~ sqrt(distance to the saddle / amplitude)``), which is where
  the period's logarithmic growth comes from. The nodes are mapped by ``phi = eps sinh(tau)``,
  which resolves that scale with a number of nodes growing only like ``log(1/eps)``.

:func:`natural_frequency` is the reciprocal of the period in Hz.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.equilibria import EquilibriumAnalysis, analyse
from magfin.errors import MagfinError
from magfin.model import Model

FloatArray = NDArray[np.float64]

#: Gauss-Legendre nodes per side of the center. Measured (tests/test_backbone.py): relative error
#: below 1e-13 for |A| up to 0.99 of the separatrix and below 1e-11 at 1 - 1e-9 of it.
NODES = 48
#: Below this |t| the remainder (1+t)^p - 1 - p t is summed as a series: there the closed form
#: loses ~ 2/(alpha |t|) ulps to cancellation, and 24 terms reach 1e-16 for alpha up to ~12.
_SERIES_BELOW = 0.05
_SERIES_TERMS = 24
#: Largest scale of the sinh node map: beyond it the map is close to linear and gains nothing.
_EPS_MAX = 1.0


@dataclass(frozen=True)
class Backbone:
    """Periods of conservative orbits released at rest.

    Attributes
    ----------
    amplitude
        Release displacement A from the center (m), signed, in the order given; shape (n,).
    period
        Period T (s).
    frequency_hz
        1/T (Hz).
    turning_left, turning_right
        Absolute positions of the two turning points (m), left < right.
    energy
        Energy per unit mass of each orbit measured from the center, V(x* + A) - V(x*) (J/kg).
    center
        Position of the center x* (m).
    """

    amplitude: FloatArray
    period: FloatArray
    frequency_hz: FloatArray
    turning_left: FloatArray
    turning_right: FloatArray
    energy: FloatArray
    center: float

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view: one point per amplitude, in the order given."""
        return {"center": self.center, "points": [
            {"amplitude": float(a), "period": float(t), "frequency_hz": float(f),
             "turning_left": float(tl), "turning_right": float(tr), "energy": float(e)}
            for a, t, f, tl, tr, e in zip(self.amplitude, self.period, self.frequency_hz,
                                          self.turning_left, self.turning_right, self.energy,
                                          strict=True)]}


@functools.lru_cache(maxsize=8)
def _gauss_legendre(n: int) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1) / 2, w / 2


@functools.lru_cache(maxsize=8)
def _series_coefficients(p: float) -> FloatArray:
    """binom(p, j) for j = 2 .. _SERIES_TERMS + 1, highest first (for Horner)."""
    b = [1.0, p]
    for j in range(2, _SERIES_TERMS + 2):
        b.append(b[-1] * (p - j + 1) / j)
    return np.array(b[2:][::-1])


def _remainder(p: float, t: FloatArray) -> FloatArray:
    """(1 + t)^p - 1 - p t to full relative accuracy, for t > -1 (any shape)."""
    out = np.empty_like(t)
    small = np.abs(t) < _SERIES_BELOW
    ts = t[small]
    acc = np.zeros_like(ts)
    for b in _series_coefficients(p):
        acc = acc * ts + b
    out[small] = acc * ts * ts
    tl = t[~small]
    out[~small] = np.expm1(p * np.log1p(tl)) - p * tl
    return out


def _phi_increment(p: float, u: FloatArray, h: FloatArray) -> FloatArray:
    """phi_p(u + h) - phi_p(u) for phi_p(u) = (1+u)^p - 1 - p u, without cancellation.

    ``(1+u)^p phi_p(h/(1+u)) + p h ((1+u)^(p-1) - 1)``: for p < 0 and h of the sign of u both terms
    have one sign, so nothing cancels.
    """
    lu = np.log1p(u)
    return np.exp(p * lu) * _remainder(p, h / (1 + u)) + p * h * np.expm1((p - 1) * lu)


@dataclass(frozen=True)
class _Well:
    """The potential about the center, W(s) = V(x* + s) - V(x*), in cancellation-free form."""

    center: float
    k: float
    p: float
    dist: tuple[float, ...]   # x* - x_i (m), signed
    coef: tuple[float, ...]   # c_i |x* - x_i|^p / (alpha - 1)
    alpha: float
    c: tuple[float, ...]

    @classmethod
    def of(cls, model: Model, center: float) -> _Well:
        a = model.alpha
        dist = tuple(center - xi for xi in model.positions)
        coef = tuple(ci * abs(d) ** (1 - a) / (a - 1)
                     for ci, d in zip(model.effective_c, dist, strict=True))
        return cls(center, model.k, 1 - a, dist, coef, a, model.effective_c)

    def difference(self, a: FloatArray, cos_phi: FloatArray, sin_phi: FloatArray,
                   vers_phi: FloatArray) -> FloatArray:
        """W(a) - W(a cos phi) (J/kg); ``vers_phi`` = 1 - cos phi, computed as 2 sin^2(phi/2)."""
        out = 0.5 * self.k * (a * sin_phi) ** 2
        for d, cf in zip(self.dist, self.coef, strict=True):
            if cf == 0:
                continue
            out = out - cf * _phi_increment(self.p, a * cos_phi / d, a * vers_phi / d)
        return out

    def value(self, s: FloatArray) -> FloatArray:
        """W(s) (J/kg)."""
        out = 0.5 * self.k * s * s
        for d, cf in zip(self.dist, self.coef, strict=True):
            if cf != 0:
                out = out - cf * _remainder(self.p, s / d)
        return out

    def slope(self, s: FloatArray) -> FloatArray:
        """W'(s) = -F(x* + s) (m s^-2), with the (zero) force at the center removed."""
        out = self.k * s
        for d, cf in zip(self.dist, self.coef, strict=True):
            if cf != 0:
                out = out - cf * self.p / d * np.expm1((self.p - 1) * np.log1p(s / d))
        return out

    def curvature(self, s: FloatArray) -> FloatArray:
        """W''(s) = Det(x* + s) (s^-2)."""
        out = np.full_like(s, self.k)
        for d, ci in zip(self.dist, self.c, strict=True):
            out = out - self.alpha * ci * np.abs(d + s) ** (-self.alpha - 1)
        return out


def _limits(model: Model, an: EquilibriumAnalysis) -> tuple[float, float]:
    if an.center is None:
        raise MagfinError("amplitude", None, "a design with a center: this one has none, so there "
                          "is no bounded oscillation (c/k too large, or bias too strong)")
    if an.amplitude_limits is not None:
        return an.amplitude_limits
    lo, hi = model.domain
    return lo - an.center.x, hi - an.center.x


def _check_amplitudes(amplitudes: ArrayLike, an: EquilibriumAnalysis,
                      limits: tuple[float, float]) -> FloatArray:
    try:
        amp = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    except (TypeError, ValueError):
        raise MagfinError("amplitude", amplitudes, "finite numbers (m)") from None
    if amp.ndim != 1:
        raise MagfinError("amplitude", amplitudes, "a number or a 1-d sequence of numbers (m)")
    lo, hi = limits
    assert an.center is not None
    xc = an.center.x
    for a in amp:
        if not math.isfinite(a) or not lo < a < hi:
            where = []
            for name, s in (("left", an.saddle_left), ("right", an.saddle_right)):
                if s is not None:
                    where.append(f"{name} saddle at x = {s.x:.6g} m")
            raise MagfinError("amplitude", float(a),
                              f"a displacement from the center (x* = {xc:.6g} m) strictly between "
                              f"{lo:.6g} and {hi:.6g} m, the turning points of the separatrix "
                              f"({', '.join(where) or 'magnets at the domain edges'}); beyond "
                              "them the orbit is not bounded")
    return amp


def _other_turning_point(well: _Well, amp: FloatArray, limits: tuple[float, float]) -> FloatArray:
    """The turning point on the other side of the center: W(b) = W(A), sign(b) = -sign(A).

    Newton's method kept inside a bracket (bisection when a step leaves it): W is monotone on each
    side between the center and the separatrix, where W reaches the barrier >= W(A). Iteration
    stops once W(b) - W(A) is at the rounding level of W(A): near a saddle, where W' -> 0, that
    noise moves Newton's b by a few ulps forever.
    """
    e = well.value(amp)
    far = np.where(amp > 0, limits[0], limits[1])
    near = np.zeros_like(amp)
    b = np.clip(-amp, np.minimum(far, near), np.maximum(far, near))
    tiny = 8 * np.finfo(float).eps
    act = np.arange(amp.size)
    for _ in range(200):
        bb, ee = b[act], e[act]
        g = well.value(bb) - ee
        conv = np.abs(g) <= tiny * ee
        inside = g < 0
        near[act] = np.where(inside, bb, near[act])
        far[act] = np.where(inside, far[act], bb)
        with np.errstate(divide="ignore", invalid="ignore"):
            nb = bb - g / well.slope(bb)
        lo, hi = np.minimum(near[act], far[act]), np.maximum(near[act], far[act])
        bad = ~np.isfinite(nb) | (nb < lo) | (nb > hi)
        nb = np.where(conv, bb, np.where(bad, 0.5 * (near[act] + far[act]), nb))
        b[act] = nb
        act = act[~(conv | (np.abs(nb - bb) <= 2 * tiny * np.abs(bb)))]
        if act.size == 0:
            break
    return b


def _side_period(well: _Well, a: FloatArray, n: int) -> FloatArray:
    """sqrt(2) ∫_0^{pi/2} |a| sin phi / sqrt(W(a) - W(a cos phi)) dphi for each a (s)."""
    # W has a double root just beyond a turning point close to a saddle, at distance delta from it
    # along s, i.e. at phi ≈ i sqrt(2 delta/|a|); the sinh map puts nodes on that scale.
    w1 = np.abs(well.slope(a))
    w2 = well.curvature(a)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(w2 < 0, 2 * w1 / -w2, np.inf)
        eps = np.minimum(np.sqrt(2 * delta / np.abs(a)), _EPS_MAX)
    tau_max = np.arcsinh(np.pi / 2 / eps)
    z, wz = _gauss_legendre(n)
    tau = tau_max[:, None] * z[None, :]
    phi = eps[:, None] * np.sinh(tau)
    jac = (eps * tau_max)[:, None] * np.cosh(tau) * wz[None, :]
    sin_phi = np.sin(phi)
    vers = 2 * np.sin(phi / 2) ** 2
    aa = a[:, None]
    gap = well.difference(aa, np.cos(phi), sin_phi, vers)
    integrand = np.abs(aa) * sin_phi / np.sqrt(gap)
    return np.asarray(math.sqrt(2) * np.sum(integrand * jac, axis=1))


def exact_period(model: Model, amplitudes: ArrayLike, *, nodes: int = NODES,
                 analysis: EquilibriumAnalysis | None = None) -> Backbone:
    """Period of the conservative orbit released at rest from ``x* + A``, by quadrature.

    Parameters
    ----------
    model
        Model constants; damping is ignored (gamma = 0), the bias is kept.
    amplitudes
        Release displacements A from the center (m), a number or 1-d sequence; may be negative,
        must lie strictly inside ``analyse(model).amplitude_limits``. A = 0 gives the
        small-amplitude period 2 pi/sqrt(Det(x*)).
    nodes
        Gauss-Legendre nodes per side of the center.
    analysis
        ``analyse(model)``, if already at hand (saves the fixed-point search).

    Returns
    -------
    Backbone
        In the order given.

    Raises
    ------
    MagfinError
        (parameter "amplitude") for an amplitude at or beyond the separatrix, saying where it is,
        or for a model without a center.
    """
    an = analyse(model.replace(gamma=0.0)) if analysis is None else analysis
    limits = _limits(model, an)
    amp = _check_amplitudes(amplitudes, an, limits)
    assert an.center is not None
    xc = an.center.x
    well = _Well.of(model, xc)
    nz = amp != 0
    b = np.zeros_like(amp)
    period = np.full_like(amp, 2 * np.pi / math.sqrt(an.center.det))
    if np.any(nz):
        b[nz] = _other_turning_point(well, amp[nz], limits)
        period[nz] = _side_period(well, amp[nz], nodes) + _side_period(well, b[nz], nodes)
    energy = well.value(amp)
    return Backbone(amplitude=amp, period=period, frequency_hz=1 / period,
                    turning_left=xc + np.minimum(amp, b), turning_right=xc + np.maximum(amp, b),
                    energy=energy, center=xc)


def natural_frequency(model: Model, amplitude: float) -> float:
    """Natural frequency (Hz) of the undamped orbit released at rest from ``x* + amplitude`` (m).

    Relative accuracy 1e-10 or better up to 0.99 of the separatrix (see :data:`NODES`).
    """
    return float(exact_period(model, [amplitude]).frequency_hz[0])
