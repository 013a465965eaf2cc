"""Inductance of a thick winding and of the anti-parallel pair (uniform current density).

Both come from one Bessel representation of Maxwell's mutual inductance of coaxial loops,
``M(a, b, z) = mu0 pi a b int_0^inf J1(ka) J1(kb) exp(-k|z|) dk``, averaged over the two
cross-sections (N^2 times the mean over pairs of points), where the radial and axial averages
are closed forms::

    s(k)  = mean_a a J1(ka) = [F(k a2) - F(k a1)] / (k^2 w),  F(x) = int_0^x t J1(t) dt
          = int_0^x J0 - x J0(x)
    L     = mu0 pi N^2 int_0^inf s(k)^2 zeta(k) dk,  zeta = mean exp(-k|z1 - z2|) over one
            length = 2/(kh) - 2 (1 - exp(-kh))/(kh)^2
    M12   = mu0 pi N^2 int_0^inf s(k)^2 exp(-kD) (2 sinh(kh/2)/(kh))^2 dk   (centres D apart)

The self-inductance integrand decays as k^-4 with an oscillating part; it is integrated in
Gauss-Legendre panels of a quarter period of the outer radius to ``k_max`` and the rest added
from its mean asymptote ``2 (a1 + a2) / (pi w^2 h k^4)`` (relative truncation error ~1e-12 for the
defaults). This is exact for the uniform-current-density model; the enamel's gaps and the wire's
own field inside it (the 'internal inductance', ~mu0/(8 pi) per metre of wire, < 0.1 % here) are
not modelled. The fin magnet and the fixed magnets (NdFeB, mu_r ~ 1.05) are taken as air, so the
inductance does not move with the fin; the motion enters the circuit only as the back-EMF.

The pair is in series with its coils wound anti-parallel, so their mutual flux subtracts:
``L_pair = 2 L - 2 M12`` (M12 > 0 is the mutual inductance of two coils wound alike).
"""

from __future__ import annotations

import math
from functools import cache, lru_cache

import numpy as np
from numpy.typing import NDArray

from magfin.core.constants import MU_0
from magfin.core.errors import MagfinError, check_finite
from magfin.hardware.coil_pair import CoilPair
from magfin.hardware.winding import Winding

FloatArray = NDArray[np.float64]

_PANEL_NODES = 16


@cache
def _panel_rule() -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(_PANEL_NODES)
    return x, w


def radial_mean(winding: Winding, k: FloatArray) -> FloatArray:
    """s(k) = mean over the section's radii of a J1(ka) (m), k (1/m) > 0.

    Parameters
    ----------
    winding : Winding
        The coil, radii a1..a2 (m).
    k : ndarray, 1/m
        Wavenumbers, > 0, any shape.

    Returns
    -------
    ndarray, m
        The shape of ``k``.
    """
    return _radial_mean(winding.inner_radius, winding.outer_radius, k)


def _radial_mean(a1: float, a2: float, k: FloatArray) -> FloatArray:
    from scipy.special import itj0y0, j0  # here: a report served from its cache never loads it

    def big_f(x: FloatArray) -> FloatArray:
        # F(x) = int_0^x t J1 dt; its series x^3/6 - x^5/80 + x^7/2688 avoids the cancellation of
        # int J0 - x J0 at small x
        small = x < 1e-2
        series = x**3 / 6 - x**5 / 80 + x**7 / 2688
        return np.where(small, series, itj0y0(np.maximum(x, 1e-2))[0] - x * j0(x))

    return np.asarray((big_f(k * a2) - big_f(k * a1)) / (k * k * (a2 - a1)))


def _panels(upper: float, width: float) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights of Gauss-Legendre panels of ``width`` covering (0, upper)."""
    n = max(1, math.ceil(upper / width))
    edges = np.linspace(0.0, upper, n + 1)
    x, w = _panel_rule()
    mid = 0.5 * (edges[1:] + edges[:-1])
    half = 0.5 * (edges[1:] - edges[:-1])
    k = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    wk = (half[:, None] * w[None, :]).ravel()
    return k, wk


def self_inductance(winding: Winding, *, k_max: float | None = None) -> float:
    """Self-inductance of one coil (H), uniform current density over its section.

    Parameters
    ----------
    winding : Winding
        The coil (m, turns).
    k_max : float or None, 1/m
        Upper end of the panel quadrature (1/m); default ``400 / min(width, length)``,
        at least ``400 / outer_radius``, past which the k^-4 asymptote is added.

    Returns
    -------
    float, H
    """
    w, h, a1, a2 = winding.width, winding.length, winding.inner_radius, winding.outer_radius
    top = 400.0 / min(w, h, a2) if k_max is None else check_finite("k_max", k_max,
                                                                     positive=True, unit="1/m")
    return MU_0 * math.pi * winding.n**2 * _self_integral(a1, a2, h, top)


# The integrals depend on the section alone, not on the turns (L = N^2 times them): a coil sized
# by its turns (magfin.studies.solenoid tries one section with many) computes each once.
_SECTIONS_KEPT = 256


@lru_cache(_SECTIONS_KEPT)
def _self_integral(a1: float, a2: float, h: float, top: float) -> float:
    """int_0^inf s(k)^2 zeta(k) dk (m^3) of the section a1..a2 by h, to ``top`` and the tail."""
    w = a2 - a1
    k, wk = _panels(top, math.pi / (2 * a2))
    kh = k * h
    zeta = 2 / kh - 2 * (-np.expm1(-kh)) / kh**2
    body = float(np.sum(wk * _radial_mean(a1, a2, k) ** 2 * zeta))
    tail = 2 * (a1 + a2) / (3 * math.pi * w * w * h * top**3)
    return body + tail


def coaxial_mutual_inductance(winding: Winding, distance: float) -> float:
    """Mutual inductance (H) of two identical coils wound alike, centres ``distance`` (m) apart
    on one axis, without axial overlap (distance >= length).

    Parameters
    ----------
    winding : Winding
        Either coil's winding.
    distance : float, m
        Centre distance, >= the winding's length.

    Returns
    -------
    float, H
    """
    dist = check_finite("distance", distance, positive=True, unit="m")
    h = winding.length
    if dist < h:
        raise MagfinError("distance", dist, f"coils that do not overlap: >= {h} m")
    gap = dist - h
    # exp(-k gap) below 1e-17 past 40/gap; when the coils touch the integrand decays as k^-4
    # like the self-inductance's, and the same panels serve
    top = 40.0 / gap if gap > 0 else 400.0 / min(winding.width, h)
    top = min(top, 400.0 / min(winding.width, h, winding.outer_radius))
    return MU_0 * math.pi * winding.n**2 * _mutual_integral(
        winding.inner_radius, winding.outer_radius, h, gap, top)


@lru_cache(_SECTIONS_KEPT)
def _mutual_integral(a1: float, a2: float, h: float, gap: float, top: float) -> float:
    """int_0^top s(k)^2 exp(-kD) (2 sinh(kh/2)/(kh))^2 dk (m^3), D = h + gap."""
    k, wk = _panels(top, math.pi / (2 * a2))
    half = k * h / 2
    # exp(-kD) (2 sinh(kh/2)/(kh))^2 written without overflow: exp(-k gap) (1 - e^{-kh})^2/(kh)^2
    z12 = np.exp(-k * gap) * (-np.expm1(-2 * half)) ** 2 / (2 * half) ** 2
    return float(np.sum(wk * _radial_mean(a1, a2, k) ** 2 * z12))


def pair_inductance(pair: CoilPair) -> float:
    """L of the pair in series (H): 2 L - 2 M12, the anti-parallel coils' mutual flux
    subtracting.

    Parameters
    ----------
    pair : CoilPair
        The two coils, their winding and centres.

    Returns
    -------
    float, H
    """
    w = pair.winding
    dist = pair.centres[1] - pair.centres[0]
    return 2 * self_inductance(w) - 2 * coaxial_mutual_inductance(w, dist)


def wheeler_multilayer(winding: Winding) -> float:
    """Wheeler's (1928) multilayer formula (H), good to ~1 % when length, depth and mean radius
    are comparable: L = 0.8 a^2 N^2 / (6a + 9b + 10c) uH with a, b, c in inches (mean radius,
    length, depth).

    Parameters
    ----------
    winding : Winding
        The coil (mean radius, length, depth in m; turns).

    Returns
    -------
    float, H
    """
    inch = 0.0254
    a, b, c = winding.mean_radius / inch, winding.length / inch, winding.width / inch
    return 0.8e-6 * a * a * winding.n**2 / (6 * a + 9 * b + 10 * c)
