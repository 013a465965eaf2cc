"""Data behind the paper's Figs. 2 and 5: the fixed-point polynomial, phase portraits, and how the
center and saddles move when the symmetry is broken.

Phase portraits of the undamped system are drawn as level sets of the energy
H(x, v) = v^2/2 + V(x), which are its exact orbits; the level through the lowest bounding saddle is
the separatrix, the boundary of the region of closed orbits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.equilibria import FixedPoint, analyse, branches, fixed_points, fppoly3
from magfin.model import Model, critical_ratio, potential

#: Fig. 2's three ratios, as multiples of the critical c/k = x0^5/8: the paper's design
#: (c/k = 6.64e-12 m^5 = 0.531 critical) is "below"; "at" is critical; "above" is 1.5x critical.
#: The paper does not give its values; these are magfin's choice.
FIG2_RATIO_FACTORS = (None, 1.0, 1.5)


@dataclass(frozen=True)
class PortraitPanel:
    """One ratio c/k of Fig. 2.

    Attributes
    ----------
    c_over_k
        The ratio (m^5).
    relative
        c/k over its critical value.
    x
        Positions (m) of the polynomial curve and of the phase grid, shape (n,).
    poly
        fppoly3(x)/k (m^9), shape (n,).
    fixed
        The fixed points.
    v
        Velocities of the phase grid (m/s), shape (m,).
    energy
        H(x, v) on the grid (J/kg), shape (m, n).
    energy_well
        H(x, v) between the saddles bounding the center, NaN elsewhere (J/kg): its level sets
        below the separatrix are the closed orbits.
    separatrix
        Energy of the separatrix (J/kg): the lowest saddle's, or None.
    levels
        Energy levels of the closed orbits drawn (J/kg).
    """

    c_over_k: float
    relative: float
    x: NDArray[np.float64]
    poly: NDArray[np.float64]
    fixed: tuple[FixedPoint, ...]
    v: NDArray[np.float64]
    energy: NDArray[np.float64]
    energy_well: NDArray[np.float64]
    separatrix: float | None
    levels: NDArray[np.float64]

    def to_dict(self) -> dict[str, Any]:
        return {"c_over_k": self.c_over_k, "relative_to_critical": self.relative,
                "fixed_points": [p.to_dict() for p in self.fixed],
                "separatrix_energy": self.separatrix}


@dataclass(frozen=True)
class Fig2Data:
    """Fig. 2: the polynomial and phase portrait for three ratios c/k at fixed k and x0."""

    panels: tuple[PortraitPanel, ...]
    x0: float
    critical: float

    def to_dict(self) -> dict[str, Any]:
        return {"x0": self.x0, "critical_c_over_k": self.critical,
                "panels": [p.to_dict() for p in self.panels]}


def fig2_data(model: Model, *, factors: tuple[float | None, ...] = FIG2_RATIO_FACTORS,
              n: int = 401) -> Fig2Data:
    """Build Fig. 2 for a symmetric alpha = 4 model; ``None`` in ``factors`` means its own c/k.

    Parameters
    ----------
    model
        Symmetric model (two equal magnets at +-x0, alpha = 4); k and x0 are kept.
    factors
        c/k as multiples of the critical ratio.
    n
        Grid points per axis.
    """
    x0 = model.positions[1]
    crit = critical_ratio(x0, model.alpha)
    base = model.c[1] / model.k
    span = 0.65 * x0
    x = np.linspace(-span, span, n)
    panels = []
    ref = analyse(model)
    if ref.barrier:
        vmax = 1.5 * np.sqrt(2 * ref.barrier)
    else:  # no barrier (no center, or no saddles): the speed at the centre of the window's edges
        edge = float(min(potential(model, x[0]), potential(model, x[-1])))
        vmax = float(np.sqrt(2 * max(abs(edge - float(potential(model, 0.0))), 1e-12)))
    v = np.linspace(-vmax, vmax, n)
    for f in factors:
        ck = base if f is None else f * crit
        m = model.replace(c=(ck * model.k, ck * model.k), gamma=0.0)
        pts = fixed_points(m)
        an = analyse(m)
        vv = potential(m, x)
        h = 0.5 * v[:, None] ** 2 + vv[None, :]
        well = h.copy()
        if an.saddle_left is not None and an.saddle_right is not None:
            well[:, (x < an.saddle_left.x) | (x > an.saddle_right.x)] = np.nan
        sep: float | None
        if an.barrier is not None and an.center is not None:
            sep = an.center.energy + an.barrier
            levels = an.center.energy + an.barrier * np.array([0.05, 0.2, 0.4, 0.6, 0.8])
        elif an.center is not None:  # no saddles (repelling magnets): every orbit in view closes
            sep = None
            top = float(min(vv[0], vv[-1], np.max(h)))
            levels = an.center.energy + (top - an.center.energy) * np.array(
                [0.05, 0.2, 0.4, 0.6, 0.8])
        else:
            sep = max((p.energy for p in pts if p.kind in ("saddle", "degenerate")), default=None)
            levels = np.array([])
        panels.append(PortraitPanel(ck, ck / crit, x, fppoly3(m, x) / m.k, pts, v, h, well, sep,
                                    levels))
    return Fig2Data(tuple(panels), x0, crit)


def annihilation(make: Callable[[float], Model], lo: float, hi: float, *,
                 rtol: float = 1e-12) -> tuple[float, float] | None:
    """Parameter value (and position, m) where the center meets a saddle, between lo and hi.

    ``make(p)`` gives the model at parameter ``p``; the center exists at ``lo`` and not at ``hi``
    (else None). Bisection on the existence of the center, to ``rtol`` relative.
    """
    def has(p: float) -> bool:
        return analyse(make(p)).center is not None

    if not has(lo) or has(hi):
        return None
    a, b = lo, hi
    while abs(b - a) > rtol * max(abs(a), abs(b)):
        mid = 0.5 * (a + b)
        a, b = (mid, b) if has(mid) else (a, mid)
    c = analyse(make(a)).center
    assert c is not None
    return a, c.x


def _upper_bound(make: Callable[[float], Model], start: float) -> float:
    p = start
    for _ in range(200):
        if analyse(make(p)).center is None:
            return p
        p *= 1.5
    raise RuntimeError("no annihilation found")


@dataclass(frozen=True)
class Sweep:
    """Center and saddles along one symmetry-breaking parameter (Fig. 5 panel).

    Attributes
    ----------
    label
        "delta_c" (c2 - c1, both relative to c) or "bias" (b/c).
    values
        Swept values, relative to the magnets' c (dimensionless).
    centers, saddles_left, saddles_right
        Positions (m), NaN where absent.
    annihilation
        (value, position in m) of each annihilation of the center with a saddle.
    """

    label: str
    values: NDArray[np.float64]
    centers: NDArray[np.float64]
    saddles_left: NDArray[np.float64]
    saddles_right: NDArray[np.float64]
    annihilation: tuple[tuple[float, float], ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        def clean(a: NDArray[np.float64]) -> list[float | None]:
            return [float(v) if np.isfinite(v) else None for v in a]
        return {"label": self.label, "values": self.values.tolist(),
                "center": clean(self.centers), "saddle_left": clean(self.saddles_left),
                "saddle_right": clean(self.saddles_right),
                "annihilation": [list(a) for a in self.annihilation]}


@dataclass(frozen=True)
class Fig5Data:
    """Fig. 5: Delta c between the magnets, and a constant solenoid bias."""

    delta_c: Sweep
    bias: Sweep
    c: float

    def to_dict(self) -> dict[str, Any]:
        return {"c": self.c, "delta_c": self.delta_c.to_dict(), "bias": self.bias.to_dict()}


def _sweep(label: str, make: Callable[[float], Model], values: NDArray[np.float64],
           ann: tuple[tuple[float, float], ...]) -> Sweep:
    br = branches([make(p) for p in values], values)
    return Sweep(label, values, br.centers, br.saddles_left, br.saddles_right, ann)


def fig5_data(model: Model, *, n: int = 121, overshoot: float = 1.08) -> Fig5Data:
    """Sweep Delta c = c2 - c1 (c1 = c - Delta c/2, c2 = c + Delta c/2) and the bias b, both from 0
    to ``overshoot`` times the value where the center annihilates (Delta c also negative).

    Parameters
    ----------
    model
        A model with two magnets next to the fin; their mean c is kept.
    n
        Points per sweep.
    overshoot
        How far past the annihilation the sweep runs.
    """
    li, ri = model.left_index, model.right_index
    c = 0.5 * (model.c[li] + model.c[ri])

    def with_delta(d: float) -> Model:
        cs = list(model.c)
        cs[li], cs[ri] = c * (1 - d / 2), c * (1 + d / 2)
        return model.replace(c=tuple(cs), gamma=0.0)

    def with_bias(b: float) -> Model:
        return model.replace(bias=b * c, gamma=0.0)

    out = []
    for label, make in (("delta_c", with_delta), ("bias", with_bias)):
        hi = _upper_bound(make, 0.05)
        ann = annihilation(make, 0.0, hi)
        top = overshoot * (ann[0] if ann else hi)
        if label == "delta_c":
            values = np.linspace(-top, top, 2 * (n // 2) + 1)
            anns: tuple[tuple[float, float], ...] = () if ann is None else (
                (-ann[0], -ann[1]), ann)
        else:
            values = np.linspace(0.0, top, n)
            anns = () if ann is None else (ann,)
        # add the annihilation points themselves so the branches reach them
        extra = np.array([a[0] for a in anns])
        values = np.unique(np.concatenate([values, extra]))
        out.append(_sweep(label, make, values, anns))
    return Fig5Data(out[0], out[1], c)
