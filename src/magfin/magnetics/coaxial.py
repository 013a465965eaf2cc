"""The exact axial force between two coaxial, axially magnetised cylinders, in closed form.

Charge model: a cylinder of remanence Br magnetised along its axis is two end discs of magnetic
surface charge +-Br/mu0 (the side carries none). Two coaxial discs of radii a, b and charges
sigma_1, sigma_2 (A/m) a distance z apart repel with

    F(z) = mu0 sigma_1 sigma_2 pi a b  int_0^inf J1(k a) J1(k b) e^{-k z} / k dk,

and the four face pairs of two cylinders combine into

    F(d) = -4 p (Br1 Br2 / mu0) pi R1 R2 int_0^inf J1(k R1) J1(k R2) sinh(k L1/2) sinh(k L2/2)
           e^{-k d} / k dk                                                         (d > (L1+L2)/2)

on the fin magnet at signed centre distance d (p = +1 for parallel magnetisations, which
attract). :func:`coaxial_force` evaluates it in closed form, each face pair by complete elliptic
integrals of the three kinds (Carlson's R_F, R_D, R_J: no cancellation as m -> 0), summed over
the four pairs; far away (and for thin magnets) that sum cancels to a small part of its terms,
so beyond ``_SERIES_FROM`` times the integrand's exponential type tau = R1 + R2 + (L1 + L2)/2 the
Laplace-transform series in 1/d^2 of the integral above is used instead (it converges for
|d| > tau; its first term is the point-dipole law ``3 mu0 m1 m2 / (2 pi d^4)``), point by point
whichever of the two amplifies rounding less.

The fast law built on it, interpolated once per shape, is
:class:`magfin.magnetics.cylinder.CylinderLaw`.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from magfin.core.constants import MU_0

FloatArray = NDArray[np.floating[Any]]

#: The far-field series is tried from this multiple of tau on; its terms there fall by at least
#: 1/1.21 per power of 1/d^2, so _SERIES_TERMS terms leave 1.21^-200 ~ 3e-17 of the sum.
_SERIES_FROM = 1.1
_SERIES_TERMS = 200


def dipole_constant(remanence: float, radius: float, length: float, remanence_fin: float,
                    radius_fin: float, length_fin: float) -> float:
    """The far-field constant C = 3 mu0 m1 m2 / (2 pi) (N m^4) with m = Br/mu0 pi R^2 L.

    The same as :func:`magfin.design.magnet_constant` (the paper's eq. Magconstant); here as the
    first term of the exact law's series.

    Parameters
    ----------
    remanence, radius, length : float
        Br (T), R (m), L (m) of the fixed magnet.
    remanence_fin, radius_fin, length_fin : float
        The same for the fin magnet.

    Returns
    -------
    float, N m^4
    """
    m1 = remanence / MU_0 * math.pi * radius**2 * length
    m2 = remanence_fin / MU_0 * math.pi * radius_fin**2 * length_fin
    return 3 * MU_0 / (2 * math.pi) * m1 * m2


def _pair_term(z: FloatArray, a: float, b: float) -> tuple[FloatArray, FloatArray]:
    """Face-pair function P(z) - 2 pi a b int J1(ka) J1(kb) e^{-kz}/k dk (m^2), P linear in z.

    The linear part cancels in the four-pair sum (its weights sum to zero with zero first
    moment). Odd in z; 0 at z = 0. Closed form (after Robertson's magcode, rewritten with
    Carlson's integrals so that K - E and K - Pi do not cancel):
    ``(z/a3) [(z^2 + delta^2) (K + (a+b)^2 T) - a3^2 E]`` with ``a3^2 = (a+b)^2 + z^2``,
    ``m = 4ab/a3^2``, ``delta = a - b`` and ``T = m R_J(0, 1-m, 1, 1 + m z^2/delta^2) /
    (3 delta^2)`` (``K/z^2`` for equal radii). Returns the value and the sum of the magnitudes
    of its two parts (the reference of its rounding error).
    """
    za = np.abs(z)
    safe = np.where(za == 0, 1.0, za)
    a3sq = (a + b) ** 2 + safe * safe
    m = 4 * a * b / a3sq
    y = ((a - b) ** 2 + safe * safe) / a3sq  # 1 - m without cancellation as the rims touch
    rf = special.elliprf(0.0, y, 1.0)
    e = rf - m / 3 * special.elliprd(0.0, y, 1.0)
    dl2 = (a - b) ** 2
    if dl2 == 0:
        t = rf / (safe * safe)
    else:
        t = m * special.elliprj(0.0, y, 1.0, 1 + m * safe * safe / dl2) / (3 * dl2)
    scale = safe / np.sqrt(a3sq)
    first = scale * (safe * safe + dl2) * (rf + (a + b) ** 2 * t)
    second = scale * a3sq * e
    value = np.where(za == 0, 0.0, np.sign(z) * (first - second))
    return np.asarray(value), np.asarray(np.where(za == 0, 0.0, first + second))


@lru_cache(maxsize=64)
def _series(r1: float, r2: float, l1: float, l2: float) -> tuple[NDArray[np.float64],
                                                                 NDArray[np.float64]]:
    """Coefficients s_j with g = sum_j s_j d^-2j, and the same with every sign made positive.

    Lengths in units of tau = r1 + r2 + (l1 + l2)/2 (so the series converges for d > 1). The
    integrand J1(k r1) J1(k r2) sinh(k l1/2) sinh(k l2/2)/k Laplace-transforms term by term,
    k^n -> n!/d^(n+1); products are taken of Borel coefficients a_n n! (a binomial convolution)
    so that no factorial overflows. The all-positive series (I1 for J1) bounds the rounding.
    """
    n = 2 * _SERIES_TERMS + 5
    nn = np.arange(n)
    binom = special.comb(nn[:, None], nn[None, :])

    def borel_odd(first: float, ratio: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros(n)
        out[1::2] = first * np.concatenate(([1.0], np.cumprod(ratio)))[: len(out[1::2])]
        return out

    jj = np.arange(n // 2 + 1)

    def bessel(r: float) -> NDArray[np.float64]:
        # (-1)^j (r/2)^(2j+1) (2j+1)!/(j!(j+1)!), term to term
        return borel_odd(r, -(r / 2) ** 2 * (2 * jj + 2) * (2 * jj + 3) / ((jj + 1) * (jj + 2)))

    def sinh(h: float) -> NDArray[np.float64]:
        return borel_odd(h, np.full(len(jj), h * h))

    def conv(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        # (xy)^_m = sum_j C(m, j) x^_j y^_(m-j)
        return np.array([np.dot(binom[m, : m + 1] * x[: m + 1], y[m::-1]) for m in range(n)])

    out = []
    for sign in (1.0, -1.0):
        b1, b2 = bessel(r1), bessel(r2)
        if sign < 0:
            b1, b2 = np.abs(b1), np.abs(b2)
        prod = conv(conv(conv(b1, b2), sinh(l1 / 2)), sinh(l2 / 2))
        i = np.arange(_SERIES_TERMS)
        s = prod[2 * i + 4] / (2 * i + 4)  # k^(2i+3) term: prod_(2i+4) (2i+3)! = P^/(2i+4)
        out.append(np.asarray(s / s[0], dtype=float))
    return out[0], out[1]


def shape_force(d: FloatArray, r1: float, r2: float, l1: float,
                 l2: float) -> tuple[FloatArray, FloatArray]:
    """g = F d^4/(-p C) for d >= (l1 + l2)/2 > 0, lengths in units of tau = r1 + r2 + (l1+l2)/2.

    Each point by whichever of the closed form and the series amplifies rounding less (the
    series only where it converges fast, d >= ``_SERIES_FROM``). Returns g and that
    amplification (its rounding error is about eps times it, relative).

    Parameters
    ----------
    d : ndarray, -
        Centre distances in units of tau, any shape; >= (l1 + l2)/2.
    r1, r2 : float, -
        Radii of the two cylinders in units of tau.
    l1, l2 : float, -
        Lengths of the two cylinders in units of tau.

    Returns
    -------
    g : ndarray, -
        The shape function, the shape of ``d`` (1 far away: the dipole law).
    amplification : ndarray, -
        Rounding amplification of each value, the shape of ``d``.
    """
    h, s = (l2 - l1) / 2, (l1 + l2) / 2
    z = np.stack([d + h, d - h, d + s, d - s])
    p, size = _pair_term(z, r1, r2)
    total = p[0] + p[1] - p[2] - p[3]
    # F = -p (Br1 Br2 / 2 mu0) total and C = 3/2 pi (Br1 Br2/mu0) r1^2 r2^2 l1 l2
    out = total * d**4 / (3 * math.pi * r1**2 * r2**2 * l1 * l2)
    with np.errstate(divide="ignore", invalid="ignore"):  # a sum cancelled to 0: inf
        cond = np.asarray(size.sum(axis=0) / np.abs(total))
    far = d >= _SERIES_FROM
    if np.any(far):
        coef, bound = _series(r1, r2, l1, l2)
        inv2 = 1 / d[far] ** 2
        series = np.polynomial.polynomial.polyval(inv2, coef)
        with np.errstate(divide="ignore", invalid="ignore"):  # a sum cancelled to 0: inf
            cond_series = np.polynomial.polynomial.polyval(inv2, bound) / np.abs(series)
        use = cond_series < cond[far]
        out[far] = np.where(use, series, out[far])
        cond[far] = np.where(use, cond_series, cond[far])
    return out, cond


def coaxial_force(d: ArrayLike, remanence: float, radius: float, length: float,
                  remanence_fin: float, radius_fin: float, length_fin: float,
                  polarity: int = 1) -> FloatArray:
    """Exact axial force (N) of a fixed cylinder magnet at 0 on a coaxial fin magnet at ``d``.

    Parameters
    ----------
    d : array_like, m
        Signed centre-to-centre distance (m), any shape, ``|d| >= (length + length_fin)/2`` (the
        magnets do not overlap).
    remanence, radius, length : float
        Br (T), R (m) and length along the axis (m) of the fixed magnet.
    remanence_fin, radius_fin, length_fin : float
        The same for the fin magnet.
    polarity : int
        +1 for parallel magnetisations (attracting), -1 for antiparallel (repelling).

    Returns
    -------
    ndarray
        Force on the fin magnet along +d (N): ``-polarity sign(d) |F|``, like the dipole law.
    """
    da = np.asarray(d, dtype=float)
    ad = np.abs(da).reshape(-1)
    c = dipole_constant(remanence, radius, length, remanence_fin, radius_fin, length_fin)
    unit = radius + radius_fin + (length + length_fin) / 2  # tau: g is scale-free
    g, _ = shape_force(ad / unit, radius / unit, radius_fin / unit, length / unit,
                        length_fin / unit)
    with np.errstate(divide="ignore"):
        out = -polarity * c * g / ad**4
    return np.asarray((np.sign(da).reshape(-1) * out).reshape(da.shape))
