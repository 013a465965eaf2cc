"""The anti-parallel coil pair on the fin magnet: its force per ampere k_f(x) and a fast fit of it.

A :class:`CoilPair` is two identical :class:`magfin.hardware.winding.Winding` coils in series,
each coaxial with a fixed magnet next to the fin; with the sign convention of
:mod:`magfin.hardware.winding` their forces add, ``k_f(x) = k1(x - c_r) - k1(x - c_l)`` (N/A).
:class:`KfInterpolant` is k_f on an interval as a Chebyshev series, for right-hand sides.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.polynomial import chebyshev
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.hardware.winding import Winding, coil_force_per_ampere

if TYPE_CHECKING:
    from magfin.parts.magnets import CylinderMagnet

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CoilPair:
    """The anti-parallel pair of identical windings, each coaxial with a fixed magnet.

    Parameters
    ----------
    winding : Winding
        The coil (both coils).
    magnet : CylinderMagnet
        The fin magnet (T, m, m).
    centres : (float, float), m
        (c_l, c_r), the coils' centres on the axis (m), c_l < 0 < c_r.
    """

    winding: Winding
    magnet: CylinderMagnet
    centres: tuple[float, float]

    def __post_init__(self) -> None:
        cl, cr = (float(c) for c in self.centres)
        if not cl < 0 < cr:
            raise MagfinError("coil.offset", self.winding.offset,
                              f"coil centres on either side of the fin, got {cl}, {cr} m")
        object.__setattr__(self, "centres", (cl, cr))

    def force_per_ampere(self, x: ArrayLike) -> FloatArray:
        """k_f(x) (N/A): force on the fin magnet at x (m) per ampere of the pair's current.

        Parameters
        ----------
        x : array_like, m
            Fin magnet position(s), any shape.

        Returns
        -------
        ndarray, N/A
            The shape of ``x``.
        """
        xa = np.asarray(x, dtype=float)
        cl, cr = self.centres
        w, m = self.winding, self.magnet
        return np.asarray(coil_force_per_ampere(w, m, xa - cr)
                          - coil_force_per_ampere(w, m, xa - cl))

    @property
    def resistance(self) -> float:
        """Both coils in series (Ohm)."""
        return 2 * self.winding.resistance

    def interpolant(self, lo: float, hi: float, *, tol: float = 1e-10) -> KfInterpolant:
        """Chebyshev fit of k_f on [lo, hi] (m) for use inside integrators (see
        :class:`KfInterpolant`).

        Parameters
        ----------
        lo, hi : float, m
            The interval of positions, lo < hi.
        tol : float
            Tail coefficients' size relative to max|k_f| (-) at which the degree stops growing.

        Returns
        -------
        KfInterpolant
        """
        return KfInterpolant.fit(self, lo, hi, tol=tol)


@dataclass(frozen=True)
class KfInterpolant:
    """k_f(x) on [lo, hi] as a Chebyshev series: the fast path for right-hand sides.

    Parameters
    ----------
    lo, hi : float, m
        Interval (m).
    coef : ndarray, N/A
        Chebyshev coefficients in t = (2x - lo - hi)/(hi - lo) (N/A).
    max_rel_error : float
        Largest |fit - k_f| / max|k_f| measured on a grid of 4x the degree between the fit's
        nodes.
    """

    lo: float
    hi: float
    coef: FloatArray
    max_rel_error: float

    @classmethod
    def fit(cls, pair: CoilPair, lo: float, hi: float, *, tol: float = 1e-10) -> KfInterpolant:
        """Double the degree from 16 until the tail coefficients fall below ``tol`` max|k_f|.

        Parameters
        ----------
        pair : CoilPair
            The coils and the fin magnet.
        lo, hi : float, m
            The interval of positions, lo < hi.
        tol : float
            Relative size (-) of the last four coefficients to stop at; the degree stops at 1024.

        Returns
        -------
        KfInterpolant
        """
        lo = check_finite("lo", lo, unit="m")
        hi = check_finite("hi", hi, unit="m")
        if not lo < hi:
            raise MagfinError("hi", hi, f"greater than lo = {lo} m")
        w = pair.winding
        # k_f is N times the section mean of one loop's force (hardware.winding): the fit of one
        # turn, scaled, is the fit of N (every test in it is relative), so a sizing that winds
        # the same window with many turn counts fits it once
        coef, err = _unit_fit(w.inner_radius, w.outer_radius, w.length, pair.magnet,
                              pair.centres, lo, hi, tol)
        return cls(lo, hi, w.n * coef, err)

    @functools.cached_property
    def _scalar_coef(self) -> tuple[float, ...]:
        return tuple(float(c) for c in self.coef)

    @functools.cached_property
    def _last(self) -> list[float]:
        """The last scalar x asked for and its k_f (a one-entry memo; NaN: none yet)."""
        return [math.nan, math.nan]

    def __call__(self, x: ArrayLike, order: int = 0) -> FloatArray:
        """k_f (N/A) or its ``order``-th derivative (N/A/m^order) at x (m) inside [lo, hi].

        A scalar ``x`` (a float, as an integrator's right-hand side passes) takes a Clenshaw
        recurrence in plain floats, about ten times faster than numpy's ``chebval`` on one point
        and equal to it to rounding (tests/test_winding.py)."""
        if order == 0 and isinstance(x, float):
            last = self._last
            if last[0] == x:  # a right-hand side asks for k_f at one x several times
                return np.asarray(last[1])
            t0 = (2 * x - self.lo - self.hi) / (self.hi - self.lo)
            if not abs(t0) <= 1 + 1e-9:
                raise MagfinError("x", x, f"positions inside the fit's interval [{self.lo}, "
                                          f"{self.hi}] m")
            value = _clenshaw(t0, self._scalar_coef)
            last[0], last[1] = x, value
            return np.asarray(value)
        t = (2 * np.asarray(x, dtype=float) - self.lo - self.hi) / (self.hi - self.lo)
        if not np.all(np.abs(t) <= 1 + 1e-9):
            raise MagfinError("x", np.asarray(x).tolist(),
                              f"positions inside the fit's interval [{self.lo}, {self.hi}] m")
        c = self.coef if order == 0 else (chebyshev.chebder(self.coef, order)
                                          * (2 / (self.hi - self.lo)) ** order)
        return np.asarray(chebyshev.chebval(t, c))


def _clenshaw(t: float, coef: tuple[float, ...]) -> float:
    """sum_k coef[k] T_k(t) by Clenshaw's recurrence (Press et al., Numerical Recipes, 5.8)."""
    b1 = b2 = 0.0
    two_t = 2.0 * t
    for c in coef[:0:-1]:
        b1, b2 = c + two_t * b1 - b2, b1
    return coef[0] + t * b1 - b2


@functools.lru_cache(maxsize=64)
def _unit_fit(inner_radius: float, outer_radius: float, length: float, magnet: CylinderMagnet,
              centres: tuple[float, float], lo: float, hi: float, tol: float
              ) -> tuple[FloatArray, float]:
    """Chebyshev coefficients (N/A per turn) and relative error of one turn's k_f on [lo, hi]
    (:meth:`KfInterpolant.fit`); the array is read-only (it is shared between calls)."""
    one = Winding(inner_radius=inner_radius, outer_radius=outer_radius, length=length, turns=1.0,
                  wire_diameter=min(1e-4, outer_radius - inner_radius, length))
    pair = CoilPair(one, magnet, centres)
    n = 16
    while True:
        t = np.cos(np.pi * (np.arange(n + 1) + 0.5) / (n + 1))
        vals = pair.force_per_ampere(0.5 * (lo + hi) + 0.5 * (hi - lo) * t)
        coef = chebyshev.chebfit(t, vals, n)
        scale = float(np.max(np.abs(vals)))
        if np.max(np.abs(coef[-4:])) < tol * scale or n >= 1024:
            break
        n *= 2
    cut = int(np.nonzero(np.abs(coef) >= tol * scale * 1e-3)[0].max()) + 1
    coef = np.array(coef[:cut], dtype=np.float64)
    tt = np.linspace(-1, 1, 4 * cut + 1)
    exact = pair.force_per_ampere(0.5 * (lo + hi) + 0.5 * (hi - lo) * tt)
    err = float(np.max(np.abs(chebyshev.chebval(tt, coef) - exact)) / scale)
    coef.flags.writeable = False
    out: FloatArray = coef
    return out, err
