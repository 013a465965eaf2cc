"""A design's flexible fin integrated in time on n modes, against the one-coordinate model.

The adapter from a :class:`magfin.design.Design` to :func:`magfin.structure.modal_reduction.
modal_fin`: the FE structure of :func:`magfin.structure.flexible_fin.fin_structure` (the magnets
linearised at the center only to choose the modes and the material damping), the magnets' force
the design's own nonlinear law at the magnet node, the strips' drag at their own velocities.
:func:`time_domain` releases the fin from rest at ``x_c + A`` (the static shape) and measures
the frequency from the magnet's center crossings of the undamped motion, the quantity the
one-coordinate model gives by quadrature (:func:`magfin.dynamics.period.exact_period`), and the
trailing edge's amplitude on the same run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from magfin.core.errors import MagfinError, check_finite
from magfin.design import Design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.period import exact_period
from magfin.fluid.body_added_mass import magnet_added_mass
from magfin.fluid.hydrodynamics import fluid_terms
from magfin.structure.flexible_fin import EXTRA_BASIS, MAX_MODES, fin_structure
from magfin.structure.modal_dynamics import ModalFin
from magfin.structure.modal_reduction import modal_fin
from magfin.studies.fin_modes import magnet_describing_stiffness
from magfin.studies.propulsion import design_with_mass

#: Periods (of the linear first mode) each time-domain frequency is measured over.
CYCLES = 6
#: Output samples per period (the amplitudes are the samples' extremes: 1 - cos(pi/200) ~ 1e-4).
SAMPLES_PER_CYCLE = 200
#: DOP853's relative tolerance of the time-domain runs. Against 1e-12, 1e-8 moves the frequency
#: by < 1e-11 and the magnet's amplitude by < 2e-10 (relative) on the paper's fin and PET's in
#: water (3 modes, 4 periods), far below the sampling's 1e-4 of the amplitudes, with ~40 % fewer
#: steps than 1e-10.
TIME_RTOL = 1e-8


def _densities(design: Design, fin_density: float | None, magnet_density: float | None
               ) -> tuple[float, float]:
    rho_f = design.fin.density if fin_density is None else fin_density
    rho_m = design.fin_magnet.density if magnet_density is None else magnet_density
    if rho_f is None:
        raise MagfinError("fin.density", None, "the fin's density (kg/m^3) for its modes")
    if rho_m is None:
        raise MagfinError("fin_magnet.density", None, "the magnet's density (kg/m^3)")
    return rho_f, rho_m


def one_coordinate(design: Design, *, fin_density: float | None = None,
                   magnet_density: float | None = None) -> Design:
    """The rigid one-coordinate design with its mass from the parts (in its fluid, added mass
    included) and its stated damping removed (:func:`magfin.studies.propulsion.
    design_with_mass`): what ``magfin fluid`` estimates the frequency at A with.

    Parameters
    ----------
    design : Design
        Fin, fin magnet, magnets and ``fluid`` (None: vacuum).
    fin_density, magnet_density : float or None, kg/m^3
        The fin's and the magnet's densities; default the design's.

    Returns
    -------
    Design
        The design with the parts' mass (kg) and no stated damping.
    """
    rho_f, rho_m = _densities(design, fin_density, magnet_density)
    terms = fluid_terms(design.fin, design.fin_magnet, fin_density=rho_f, magnet_density=rho_m,
                        fluid=design.fluid, thrust_section=design.thrust_section)
    return design_with_mass(design, terms.mass.total)[0]


def design_modal_fin(design: Design, n_modes: int, *, basis: str = "modes",
                     added_mass: str | None = None, elements: int = 40,
                     fin_density: float | None = None, magnet_density: float | None = None,
                     loss_factor: float | None = None, magnet_fluid: bool = True,
                     wall: bool = False) -> ModalFin:
    """The design's fin on n modes (:func:`magfin.structure.modal_reduction.modal_fin`).

    Parameters
    ----------
    design : Design
        Fin by geometry, fin magnet, magnets, ``fluid`` (None: vacuum) and ``thrust_section``.
    n_modes : int
        n, 1 to :data:`MAX_MODES`.
    basis : str
        "modes" or "static" (the one-coordinate model's shape first).
    added_mass : str or None
        "panel", "strip" or "none"; default "strip" where the fluid says
        ``added_mass_model = "strip"``, else "panel" (3-D).
    elements : int
        Finite elements (4 to 400).
    fin_density, magnet_density : float or None, kg/m^3
        kg/m^3; default the design's.
    loss_factor : float or None
        eta (-); default the design's in use (:attr:`Design.loss_factor`).
    magnet_fluid : bool
        Put the fin magnet's own added mass (a cylinder moving along its axis,
        :func:`magfin.fluid.body_added_mass.magnet_added_mass`) at its node when there is a
        fluid (the one-coordinate model leaves it out).
    wall : bool
        The hull's wall at the first support confines the fluid (panel added mass by images,
        :func:`magfin.structure.flexible_fin.fin_structure`); off by default.

    Returns
    -------
    ModalFin
        The reduced fin, its magnets' force per the one-coordinate model's mass (kg).
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) \
            or not 1 <= n_modes <= MAX_MODES:
        raise MagfinError("modes", n_modes, f"an integer from 1 to {MAX_MODES}")
    if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) \
            or not 4 <= elements <= 400:
        raise MagfinError("elements", elements, "an integer from 4 to 400")
    rho_f, rho_m = _densities(design, fin_density, magnet_density)
    rigid = one_coordinate(design, fin_density=rho_f, magnet_density=rho_m)
    fluid = design.fluid
    method = added_mass if added_mass is not None else (
        "strip" if fluid is not None and fluid.added_mass_model == "strip" else "panel")
    st = fin_structure(design.fin, design.fin_magnet, fin_density=rho_f, magnet_density=rho_m,
                       magnet_stiffness=magnet_describing_stiffness(rigid, 0.0), fluid=fluid,
                       thrust_section=design.thrust_section, added_mass=method,
                       elements=elements, n_basis=max(8, n_modes + EXTRA_BASIS),
                       magnet_added_mass=magnet_added_mass(design.fin_magnet, fluid.density)
                       if fluid is not None and magnet_fluid else 0.0, wall=wall)
    fin, sec = design.fin, design.thrust_section
    assert fin.length is not None and fin.width is not None
    length, width = fin.length, fin.width
    chord = width if sec is None or sec.chord is None else sec.chord

    def widths(s: Any) -> Any:
        return np.where(np.asarray(s) <= length * (1 + 1e-12), width, chord)

    eta = design.loss_factor if loss_factor is None else loss_factor
    return modal_fin(st, int(n_modes), model=rigid.model(), force_mass=rigid.mass, fluid=fluid,
                     widths=widths, supports=(0.0, length), loss_factor=eta, basis=basis)


@dataclass(frozen=True)
class TimeDomainFin:
    """The n-mode fin's free motion from ``x_c + A`` against the one-coordinate model (SI).

    Parameters
    ----------
    n_modes : int
        n, the modal coordinates.
    basis, added_mass : str
        The reduction's basis and added-mass method.
    amplitude : float, m
        A (m): the release from the center.
    frequency_hz : float, Hz
        From the magnet's center crossings of the undamped n-mode motion (Hz).
    one_coordinate_frequency_hz : float, Hz
        The rigid one-coordinate model's at A (exact period by quadrature, Hz).
    frequency_difference : float
        frequency_hz / one_coordinate_frequency_hz - 1 (-).
    linear_frequencies_hz : tuple of float, Hz
        The n-mode system's small-amplitude frequencies (Hz), magnets linearised at its center.
    magnet_amplitude : float, m
        Half the magnet's peak-to-peak motion in the run (m): A, a check.
    trailing_edge_amplitude : float, m
        Half the trailing edge's peak-to-peak motion in the run (m); 0 without a thrust
        section.
    trailing_edge_ratio : float
        trailing_edge_amplitude / magnet_amplitude (-), against the static shape's |phi(tip)|.
    one_coordinate_trailing_edge_amplitude : float, m
        A |phi(tip)| of the static shape (m).
    center : float, m
        The magnet's equilibrium on the n-mode structure (m).
    cycles : int
        Periods integrated.
    """

    n_modes: int
    basis: str
    added_mass: str
    amplitude: float
    frequency_hz: float
    one_coordinate_frequency_hz: float
    frequency_difference: float
    linear_frequencies_hz: tuple[float, ...]
    magnet_amplitude: float
    trailing_edge_amplitude: float
    trailing_edge_ratio: float
    one_coordinate_trailing_edge_amplitude: float
    center: float
    cycles: int

    def to_dict(self) -> dict[str, Any]:
        """The comparison as plain JSON data.

        Returns
        -------
        dict of str to Any
            Each field in its unit.
        """
        d = {f: getattr(self, f) for f in self.__dataclass_fields__}
        d["linear_frequencies_hz"] = list(self.linear_frequencies_hz)
        return d


def time_domain(design: Design, *, n_modes: int, amplitude: float = 2e-3, basis: str = "modes",
                added_mass: str | None = None, elements: int = 40, cycles: int = CYCLES,
                shape: str = "amplitude", fin_density: float | None = None,
                magnet_density: float | None = None, wall: bool = False,
                modal: ModalFin | None = None, rtol: float = TIME_RTOL) -> TimeDomainFin:
    """Frequency and trailing-edge amplitude at A from the n-mode time integration.

    Parameters
    ----------
    design : Design
        As :func:`design_modal_fin`.
    n_modes : int
        n, as :func:`design_modal_fin`.
    basis, added_mass : str or None
        The reduction's basis and added-mass method, as :func:`design_modal_fin`.
    elements : int
        Finite elements, as :func:`design_modal_fin`.
    fin_density, magnet_density : float or None, kg/m^3
        The parts' densities; default the design's.
    wall : bool
        The hull's wall confines the fluid, as :func:`design_modal_fin`.
    amplitude : float, m
        A (m), > 0, inside the one-coordinate model's bounded range.
    cycles : int
        Periods of the linear first mode integrated (2 to 200).
    shape : str
        The release's shape (:meth:`ModalFin.start`): "amplitude" (default: the first mode with
        the magnets' describing-function spring at A, the harmonic-balance shape of the orbit;
        on the paper's fin with a 20 mm section the linearised mode instead puts the magnet's
        swing at 2.34 mm for A = 2 mm, this 2.24 mm), "mode" (the first linearised mode) or
        "static" (the beam's static shape, which also excites the higher symmetric modes).
    modal : ModalFin or None
        A :func:`design_modal_fin` of this design to reuse.
    rtol : float, -
        DOP853's relative tolerance (-), in (0, 1e-3] (:data:`TIME_RTOL` by default).

    Returns
    -------
    TimeDomainFin
        The n-mode and one-coordinate frequencies (Hz) and amplitudes (m) at A.
    """
    a = check_finite("amplitude", amplitude, positive=True, unit="m")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 2 <= cycles <= 200:
        raise MagfinError("cycles", cycles, "an integer from 2 to 200")
    tol = check_finite("rtol", rtol, positive=True, unit="-")
    if tol > 1e-3:
        raise MagfinError("rtol", rtol, "a relative tolerance in (0, 1e-3]")
    mf = modal if modal is not None else design_modal_fin(
        design, n_modes, basis=basis, added_mass=added_mass, elements=elements,
        fin_density=fin_density, magnet_density=magnet_density, wall=wall)
    rigid = one_coordinate(design, fin_density=fin_density, magnet_density=magnet_density)
    plain = rigid.model().conservative()
    an = analyse(plain)
    if an.center is None:
        raise MagfinError("design", plain.to_dict(), "a design whose fin has a center (Det > 0)")
    f1 = float(exact_period(plain, [a], analysis=an).frequency_hz[0])
    lin = mf.linear_frequencies()
    if not lin[0] > 0:
        raise MagfinError("design", float(lin[0]), "a fin stable about its center")
    run = mf.simulate(mf.center + a, cycles / float(lin[0]), shape=shape, drag=False,
                      damping=False, samples=cycles * SAMPLES_PER_CYCLE, rtol=tol)
    f = run.frequency_hz()
    amp, te = run.amplitudes()
    from magfin.structure.beamshape import deflection_shape

    fin, sec = design.fin, design.thrust_section
    assert fin.length is not None and fin.magnet_position is not None
    tip = fin.length + (0.0 if sec is None else sec.length)
    phi_tip = float(deflection_shape(np.array([tip]), fin.length, fin.magnet_position)[0])
    return TimeDomainFin(
        n_modes=mf.n_modes, basis=mf.basis,
        added_mass=added_mass or ("none" if design.fluid is None else (
            "strip" if design.fluid.added_mass_model == "strip" else "panel")),
        amplitude=a, frequency_hz=f, one_coordinate_frequency_hz=f1,
        frequency_difference=f / f1 - 1, linear_frequencies_hz=tuple(float(v) for v in lin),
        magnet_amplitude=amp, trailing_edge_amplitude=te if sec is not None else 0.0,
        trailing_edge_ratio=te / amp if sec is not None else 0.0,
        one_coordinate_trailing_edge_amplitude=abs(phi_tip) * a, center=mf.center,
        cycles=cycles)

