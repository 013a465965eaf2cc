"""Data behind the paper's Fig. 2: the fixed-point polynomial and phase portraits for three c/k.

Phase portraits of the undamped system are drawn as level sets of the energy
H(x, v) = v^2/2 + V(x), which are its exact orbits; the level through the lowest bounding saddle is
the separatrix, the boundary of the region of closed orbits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.dynamics.equilibria import FixedPoint, analyse, fixed_points, fppoly3
from magfin.physics.energetics import potential
from magfin.physics.model import Model, critical_ratio, force, force_derivative

#: Fig. 2's three ratios, as multiples of the critical c/k = x0^5/8: the paper's design
#: (c/k = 6.64e-12 m^5 = 0.531 critical) is "below"; "at" is critical; "above" is 1.5x critical.
#: The paper does not give its values; these are magfin's choice.
FIG2_RATIO_FACTORS = (None, 1.0, 1.5)


@dataclass(frozen=True)
class PortraitPanel:
    """One ratio c/k of Fig. 2.

    Parameters
    ----------
    c_over_k : float, m^5
        The ratio (m^5).
    relative : float
        c/k over its critical value.
    x : ndarray, m
        Positions (m) of the polynomial curve and of the phase grid, shape (n,).
    poly : ndarray, m^9
        fppoly3(x)/k (m^9), shape (n,).
    fixed : tuple of FixedPoint
        The fixed points.
    v : ndarray
        Velocities of the phase grid (m/s), shape (m,).
    energy : ndarray
        H(x, v) on the grid (J/kg), shape (m, n).
    energy_well : ndarray, J/kg
        H(x, v) between the saddles bounding the center, NaN elsewhere (J/kg): its level sets
        below the separatrix are the closed orbits.
    separatrix : float or None, J/kg
        Energy of the separatrix (J/kg): the lowest saddle's, or None.
    levels : ndarray, J/kg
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
        """The panel as plain JSON data.

        Returns
        -------
        dict of str to Any
            c_over_k (m^(alpha+1)), relative_to_critical (-), fixed_points, separatrix_energy
            (J/kg).
        """
        return {"c_over_k": self.c_over_k, "relative_to_critical": self.relative,
                "fixed_points": [p.to_dict() for p in self.fixed],
                "separatrix_energy": self.separatrix}


@dataclass(frozen=True)
class Fig2Data:
    """Fig. 2: the polynomial and phase portrait for three ratios c/k at fixed k and x0.

    ``paper_form``: the design is symmetric with alpha = 4, and the curve is the paper's eq. (6)
    over k (m^9); otherwise it is the force balance F(x)/k (m), whose zeros are the roots of
    eq. (3), and c/k is the magnets' mean (their ratio kept). ``alpha`` sets the unit of c/k,
    m^(alpha+1). ``varied``: what moves the panels across the pitchfork: ``"c/k"`` under the
    dipole law, ``"magnet strength"`` under a law without a single constant (every magnet's
    force scaled together, :meth:`Model.scale_magnets`; c/k is then the dipole-equivalent one).

    Parameters
    ----------
    panels : tuple of PortraitPanel
        One panel per ratio.
    x0 : float, m
        Half the distance between the magnets next to the fin.
    critical : float, m^(alpha+1)
        The critical c/k.
    paper_form : bool
        Whether the curve is the paper's eq. (6).
    alpha : float
        Force-law exponent (-).
    varied : str
        "c/k" or "magnet strength".
    """

    panels: tuple[PortraitPanel, ...]
    x0: float
    critical: float
    paper_form: bool = True
    alpha: float = 4.0
    varied: str = "c/k"

    def to_dict(self) -> dict[str, Any]:
        """The figure's data as plain JSON data.

        Returns
        -------
        dict of str to Any
        """
        return {"x0": self.x0, "critical_c_over_k": self.critical, "paper_form": self.paper_form,
                "alpha": self.alpha, "varied": self.varied,
                "panels": [p.to_dict() for p in self.panels]}


def _critical_scale(model: Model) -> float | None:
    """Factor on all magnet constants (their ratio kept) at which the center disappears, or
    None if it does not within 1e4 (repelling or absent magnets)."""
    from magfin.studies.branches import annihilation

    def scaled(f: float) -> Model:
        return model.scale_magnets(f).replace(gamma=0.0)

    if model.is_symmetric:
        # the pitchfork at x = 0 exactly: F'(0) = s D - k = 0 with D the magnets' stiffness there
        # (linear in the scale s), so no bisection's residue splits the triple root
        d = float(force_derivative(model, 0.0, 1)) + model.k
        return model.k / d if d > 0 else None
    hi = 2.0
    while analyse(scaled(hi)).center is not None:
        hi *= 2
        if hi > 1e4:
            return None
    found = annihilation(scaled, 1e-6, hi)
    return None if found is None else found[0]


def fig2_data(model: Model, *, factors: tuple[float | None, ...] = FIG2_RATIO_FACTORS,
              n: int = 401) -> Fig2Data:
    """Build Fig. 2; ``None`` in ``factors`` means the model's own c/k.

    For a symmetric alpha = 4 model the curve is the paper's eq. (6) and critical is x0^5/8; for
    any other (asymmetric, other alpha) the magnets are scaled together (their ratio kept), the
    critical c/k is where the center disappears, and the curve is F(x)/k.

    Parameters
    ----------
    model : Model
        The design's model; k and the magnet positions are kept.
    factors : tuple of float or None
        c/k as multiples of the critical ratio.
    n : int
        Grid points per axis.

    Returns
    -------
    Fig2Data
    """
    paper_form = model.is_symmetric and model.alpha == 4 and model.is_power_law
    lo_x, hi_x = model.domain
    x0 = min(-lo_x, hi_x)
    mean_c = float(np.mean([model.c[model.left_index], model.c[model.right_index]]))
    base = mean_c / model.k
    if paper_form:
        crit = critical_ratio(x0, model.alpha)
    else:
        s_crit = _critical_scale(model)
        if s_crit is None:
            raise MagfinError("design", "magnets that hold no center when scaled up",
                              "magnets that attract the fin, for Fig. 2's c/k up to critical")
        crit = s_crit * base
    x = np.linspace(0.65 * lo_x, 0.65 * hi_x, n)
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
        # the magnets' force scaled, under every law (the exact and magpylib laws do not use
        # the dipole constants c: scaling those alone would draw one portrait three times)
        m = model.scale_magnets(ck / base).replace(gamma=0.0)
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
        curve = np.asarray(fppoly3(m, x) / m.k if paper_form else force(m, x) / m.k,
                           dtype=np.float64)
        panels.append(PortraitPanel(ck, ck / crit, x, curve, pts, v, h, well, sep, levels))
    return Fig2Data(tuple(panels), x0, crit, paper_form, model.alpha,
                    "c/k" if model.is_power_law else "magnet strength")
