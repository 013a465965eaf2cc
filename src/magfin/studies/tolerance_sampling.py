"""Manufacturing spreads of a design and the samples drawn from them.

A spread ``NAME=SIGMA`` names a design parameter the sweeps and families know
(:data:`magfin.design.families.DESIGN_PARAMETERS`, plus ``magnets.position``) and its standard
deviation: a fraction of the nominal value for every parameter except positions
(:data:`POSITION_PARAMETERS`), whose SIGMA is in metres. Parameters of "the magnets next to the
fin" (``magnets.*``, ``c``, ``x0``, ``magnets.position``) expand into one independent dimension per
magnet, ``left`` and ``right``: two magnets from one batch do not share their error.

Samples are drawn as unit-interval points (pseudo-random, or scrambled Sobol/Halton as
:mod:`scipy.stats.qmc` draws them; Sobol's by :mod:`magfin.studies.sobol_points`) and mapped to
each dimension's distribution: ``normal`` (the inverse normal CDF) or ``uniform`` on
``nominal +- SIGMA sqrt(3)`` (the same standard deviation). For the Sobol indices the points have
twice the dimensions: the first half is the Saltelli matrix A, the second B (:func:`draw`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.design.families import DESIGN_PARAMETERS
from magfin.studies.sobol_points import MAX_DIMS, sobol_points

FloatArray = NDArray[np.float64]

#: Parameters whose SIGMA is an absolute length (m): positions, not sizes.
POSITION_PARAMETERS = ("x0", "x1", "x2", "magnets.position", "fin.magnet_position")

#: Parameters a spread may not name: they leave the fixed points and frequencies unchanged
#: (damping) or have no nominal value to be a fraction of (bias, the law's exponent).
_EXCLUDED = ("alpha", "gamma", "damping_ratio", "bias")

#: Every name ``--spread`` accepts, with its unit (that of SIGMA: "1" for a fraction).
SPREAD_PARAMETERS: dict[str, str] = {
    **{n: ("m" if n in POSITION_PARAMETERS else "1") for n in DESIGN_PARAMETERS
       if n not in _EXCLUDED},
    "magnets.position": "m"}

#: Spread name -> the per-magnet dimensions it expands into (the magnets next to the fin).
PER_MAGNET = {"c": ("c1", "c2"), "x0": ("x1", "x2"), "magnets.position": ("x1", "x2"),
              "magnets.remanence": ("magnets.remanence.left", "magnets.remanence.right"),
              "magnets.radius": ("magnets.radius.left", "magnets.radius.right"),
              "magnets.length": ("magnets.length.left", "magnets.length.right")}

#: Model constants that replace the parts they are made from: a spread of one with a spread of
#: those parts would apply the same error twice (or undo it), so the pair is refused.
_CONFLICTS = {"k": ("fin.", "mass"), "c": ("magnets.remanence", "magnets.radius",
                                           "magnets.length", "fin_magnet.", "mass"),
              "c1": ("magnets.", "fin_magnet.", "mass"),
              "c2": ("magnets.", "fin_magnet.", "mass")}

DISTRIBUTIONS = ("normal", "uniform")
SAMPLINGS = ("random", "sobol", "halton")


@dataclass(frozen=True)
class Spread:
    """One ``--spread``: a parameter and its standard deviation.

    Parameters
    ----------
    name : str
        A key of :data:`SPREAD_PARAMETERS`.
    sigma : float
        Standard deviation: a fraction of the nominal value, or metres for a position.
    """

    name: str
    sigma: float

    @property
    def relative(self) -> bool:
        """True when ``sigma`` is a fraction of the nominal value (every non-position)."""
        return self.name not in POSITION_PARAMETERS

    @property
    def dimensions(self) -> tuple[str, ...]:
        """The independent sample dimensions: one per magnet next to the fin, or the name."""
        return PER_MAGNET.get(self.name, (self.name,))

    def to_dict(self) -> dict[str, Any]:
        """The spread as plain JSON data.

        Returns
        -------
        dict of str to Any
            name, sigma, its unit and the dimensions it applies to.
        """
        return {"name": self.name, "sigma": self.sigma,
                "unit": "m" if not self.relative else "1 (fraction of the nominal value)",
                "dimensions": list(self.dimensions)}


def _allowed() -> str:
    return ("NAME=SIGMA with NAME one of " + ", ".join(SPREAD_PARAMETERS)
            + " and SIGMA a finite number >= 0 (a fraction; metres for "
            + ", ".join(POSITION_PARAMETERS) + ")")


def parse_spread(spec: str, *, option: str = "--spread") -> Spread:
    """``NAME=SIGMA`` -> :class:`Spread`, refusing unknown names and bad sigmas in one line.

    Parameters
    ----------
    spec : str
        ``NAME=SIGMA``.
    option : str
        The option that named it, for messages.

    Returns
    -------
    Spread
    """
    name, sep, rest = str(spec).partition("=")
    name, rest = name.strip(), rest.strip()
    if not sep or not name or not rest:
        raise MagfinError(option, spec, _allowed())
    if name not in SPREAD_PARAMETERS:
        raise MagfinError(option, spec, _allowed())
    try:
        sigma = float(rest)
    except ValueError:
        raise MagfinError(option, spec, _allowed()) from None
    unit = "m" if name in POSITION_PARAMETERS else "a fraction of the nominal value"
    if not math.isfinite(sigma) or sigma < 0:
        raise MagfinError(option, spec, f"a standard deviation of {name} that is a finite "
                          f"number >= 0 ({unit})")
    if name not in POSITION_PARAMETERS and sigma >= 1:
        raise MagfinError(option, spec, f"a relative standard deviation of {name} below 1 "
                          "(it is a fraction of the nominal value: 0.05 is 5 %)")
    return Spread(name, sigma)


def parse_spreads(specs: Sequence[str], *, option: str = "--spread") -> tuple[Spread, ...]:
    """Every ``--spread`` (:func:`parse_spread`); a name twice, or two that would apply one
    error twice (``k`` with ``fin.*``, ``c`` with ``magnets.*``, ...), are refused.

    Parameters
    ----------
    specs : sequence of str
        The ``--spread`` values.
    option : str
        The option that named them, for messages.

    Returns
    -------
    tuple of Spread
    """
    if not specs:
        raise MagfinError(option, None, "at least one " + _allowed())
    out: list[Spread] = []
    for spec in specs:
        s = parse_spread(spec, option=option)
        if any(o.name == s.name for o in out):
            raise MagfinError(option, spec, f"each NAME once: {s.name} is given twice")
        taken = {d for o in out for d in o.dimensions}
        if taken & set(s.dimensions):
            raise MagfinError(option, spec, f"spreads of different magnets' parameters: "
                              f"{s.name} moves {', '.join(sorted(taken & set(s.dimensions)))} "
                              "already spread")
        out.append(s)
    for a in out:
        for b in out:
            if any(b.name.startswith(p) for p in _CONFLICTS.get(a.name, ())):
                raise MagfinError(option, f"{a.name} and {b.name}",
                                  f"spreads of either the model constant {a.name} or the parts "
                                  f"it is made from ({b.name}), not both")
    return tuple(out)


def _unit_points(n: int, dims: int, sampling: str, seed: int) -> FloatArray:
    """``n`` points in the open unit cube of ``dims`` dimensions, shape (n, dims)."""
    if sampling == "random":
        return np.random.default_rng(seed).random((n, dims))
    # a power of two keeps the net's balance (and scipy's warning away); the first n are kept
    m = max(1, math.ceil(math.log2(n)))
    if sampling == "sobol" and dims <= MAX_DIMS:  # scipy's points without importing scipy.stats
        return sobol_points(dims, m, seed)[:n]
    from scipy.stats import qmc

    pts: Any
    if sampling == "sobol":
        pts = qmc.Sobol(dims, scramble=True, seed=seed).random_base2(m)[:n]
    elif sampling == "halton":
        pts = qmc.Halton(dims, scramble=True, seed=seed).random(n)
    else:
        raise MagfinError("--sampling", sampling, "one of " + ", ".join(SAMPLINGS))
    return np.asarray(pts, dtype=float)


def to_deviates(u: FloatArray, distribution: str) -> FloatArray:
    """Unit-interval points -> deviates of zero mean and unit standard deviation.

    ``normal``: the inverse normal CDF; ``uniform``: ``sqrt(3) (2u - 1)``, on +-sqrt(3).

    Parameters
    ----------
    u : ndarray
        Points in (0, 1), any shape.
    distribution : str
        "normal" or "uniform".

    Returns
    -------
    ndarray, -
        The shape of ``u``.
    """
    if distribution == "normal":
        from scipy.special import ndtri

        # scrambled nets never return exactly 0 or 1, random() may return 0: keep it inside
        tiny = np.finfo(float).tiny
        return np.asarray(ndtri(np.clip(u, tiny, 1 - np.finfo(float).epsneg)))
    if distribution == "uniform":
        return np.asarray(math.sqrt(3) * (2 * u - 1))
    raise MagfinError("--distribution", distribution, "one of " + ", ".join(DISTRIBUTIONS))


def draw(n: int, dims: int, *, sampling: str = "random", distribution: str = "normal",
         seed: int = 0, pairs: bool = True) -> tuple[FloatArray, FloatArray | None]:
    """Standardised deviates for ``n`` builds: the matrix A and, with ``pairs``, B.

    Parameters
    ----------
    n : int
        Rows (builds), >= 2.
    dims : int
        Sample dimensions.
    sampling, distribution : str
        As in :data:`SAMPLINGS` and :data:`DISTRIBUTIONS`.
    seed : int
        The seed of the generator or of the nets' scrambling.
    pairs : bool
        Also draw B (the second half of one 2 ``dims``-dimensional point set), for the Sobol
        indices.

    Returns
    -------
    (A, B)
        Arrays of shape (n, dims) of zero mean and unit variance; B is None without ``pairs``.
    """
    u = _unit_points(n, 2 * dims if pairs else dims, sampling, seed)
    z = to_deviates(u, distribution)
    return (z[:, :dims], z[:, dims:]) if pairs else (z, None)


QUANTILES = (0.05, 0.5, 0.95)


def quantile_path(values: FloatArray, sizes: Sequence[int]) -> dict[str, FloatArray]:
    """Running quantiles of ``values`` over its first n entries, for each n of ``sizes``
    (finite entries only): the convergence of the quantiles with the sample size.

    Parameters
    ----------
    values : ndarray, shape (n,)
        Samples of a quantity, in its unit.
    sizes : sequence of int
        Sample sizes to evaluate at.

    Returns
    -------
    dict of str to ndarray
        Quantile level ("0.05", ...) -> its value at each size, shape (len(sizes),).
    """
    out = {f"{p:g}": np.full(len(sizes), np.nan) for p in QUANTILES}
    for i, n in enumerate(sizes):
        v = values[:n]
        v = v[np.isfinite(v)]
        if v.size:
            for p in QUANTILES:
                out[f"{p:g}"][i] = np.quantile(v, p)
    return out
