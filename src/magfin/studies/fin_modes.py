"""A design's fin as a flexible body: its modes and trailing-edge motion in its fluid.

The adapter from a :class:`magfin.design.Design` to
:func:`magfin.structure.flexible_fin.reduce_fin`: it finds the fin's center, linearises the
magnets there and gives their describing-function stiffness at an amplitude (the first harmonic
of the nonlinear force).
"""

from __future__ import annotations

from magfin.core.errors import MagfinError, check_finite
from magfin.design import Design
from magfin.dynamics.equilibria import EquilibriumAnalysis, analyse
from magfin.fluid.hydrodynamics import Fluid
from magfin.physics.force_parts import describing_stiffness
from magfin.structure.flexible_fin import FlexibleFin, reduce_fin

#: Points of the trapezoidal rule over one period (spectrally accurate for a smooth periodic
#: integrand: the force is analytic inside the bounded range).


def magnet_describing_stiffness(design: Design, amplitude: float, *,
                                analysis: EquilibriumAnalysis | None = None) -> float:
    """The magnets' first-harmonic stiffness (N/m) at the center for ``x = x_c + A cos th``.

    ``k_m(A) = -(m/(pi A)) ∫_0^{2 pi} f(x_c + A cos th) cos th dth`` with ``f`` the model's
    magnetic force per unit mass; at ``A = 0`` the derivative, ``-m (k - Det)``. Negative: the
    magnets pull the fin away from its center. Independent of the design's mass (``f`` scales as
    1/m).

    Parameters
    ----------
    design : Design
        The design (with a center).
    amplitude : float, m
        A, >= 0.
    analysis : EquilibriumAnalysis or None
        ``analyse`` of ``design.model().replace(gamma=0.0)`` to reuse (computed if None).

    Returns
    -------
    float, N/m
    """
    model = design.model().replace(gamma=0.0)
    an = analyse(model) if analysis is None else analysis
    if an.center is None:
        raise MagfinError("design", model.to_dict(), "a design whose fin has a center (Det > 0)")
    xc, m = an.center.x, design.mass
    a = check_finite("amplitude", amplitude, nonnegative=True, unit="m")
    if a == 0:
        return -m * (model.k - an.center.det)
    if an.max_amplitude is not None and a >= an.max_amplitude:
        raise MagfinError("amplitude", a, f"an amplitude inside the bounded range, "
                          f"< {an.max_amplitude} m")
    return m * describing_stiffness(model, xc, a)


def flexible_fin(design: Design, *, n_modes: int = 2, amplitude: float = 2e-3,
                 fin_density: float | None = None, magnet_density: float | None = None,
                 added_mass: str | None = None, elements: int = 40) -> FlexibleFin:
    """The design's fin as one flexible structure in its fluid (or in vacuum without one).

    Parameters
    ----------
    design : Design
        Its fin by geometry, fin magnet, magnets, ``fluid`` and ``thrust_section``.
    n_modes : int
        Modes reported (2 to :data:`magfin.structure.flexible_fin.MAX_MODES`).
    amplitude : float, m
        A at the magnet (m), > 0, inside the bounded range.
    fin_density, magnet_density : float or None
        kg/m^3; default the design's ``fin.density`` and ``fin_magnet.density``.
    added_mass : str or None
        "panel" (3-D potential flow), "strip" or "none"; default "strip" where the design's fluid
        says ``added_mass_model = "strip"``, else "panel".
    elements : int
        Finite elements (4 to 400).

    Returns
    -------
    FlexibleFin
    """
    rho_f = design.fin.density if fin_density is None else fin_density
    rho_m = design.fin_magnet.density if magnet_density is None else magnet_density
    if rho_f is None:
        raise MagfinError("fin.density", None, "the fin's density (kg/m^3) for its modes")
    if rho_m is None:
        raise MagfinError("fin_magnet.density", None, "the magnet's density (kg/m^3)")
    fluid: Fluid | None = design.fluid
    method = added_mass if added_mass is not None else (
        "strip" if fluid is not None and fluid.added_mass_model == "strip" else "panel")
    a = check_finite("amplitude", amplitude, positive=True, unit="m")
    an = analyse(design.model().replace(gamma=0.0))  # one analysis for k_m(0) and k_m(A)

    def k_m(x: float) -> float:
        return magnet_describing_stiffness(design, x, analysis=an)

    return reduce_fin(design.fin, design.fin_magnet, fin_density=rho_f, magnet_density=rho_m,
                      fluid=fluid, thrust_section=design.thrust_section, magnet_stiffness=k_m,
                      amplitude=a, n_modes=n_modes, added_mass=method, elements=elements)
