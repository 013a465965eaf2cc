"""Estimates for the fin in water: frequency, equivalent damping, thrust and power.

These are order-of-magnitude estimates, stated with the regimes they assume:

* the frequency comes from the model with the moving mass of
  :func:`magfin.fluid.hydrodynamics.fluid_terms`
  (the magnets' constants and the beam's K do not depend on the mass, so the saddles and the
  bounded amplitude do not change; only the time scale does);
* the damping is the quadratic drag's harmonic-balance equivalent (exact in energy per cycle for
  a sinusoid, rough where the orbit is far from one);
* the thrust is Lighthill's elongated-body result (Lighthill 1960, J. Fluid Mech. 9, 305; 1971,
  Proc. R. Soc. B 179, 125) at the trailing edge: mean thrust
  ``T = 1/2 m_te (<h_t^2> - U^2 <h_x^2>)`` and mean work rate ``P = m_te U <h_t W>``,
  ``W = h_t + U h_x``, with ``m_te = rho pi c^2/4`` the strip added mass per unit length at the
  trailing edge. The theory is for slender bodies (span small against length), small slopes and
  inviscid flow with the vorticity shed at the edge and convected away at U; at U = 0 (bollard)
  it still gives a thrust but no shed-energy power, and for a 10 mm x 30 mm plate it is a rough
  estimate at best (take a factor of 2). The Reynolds and Keulegan–Carpenter numbers are reported
  so the drag coefficient's regime can be judged.

The thrust section's length against the moving mass is :mod:`magfin.studies.thrust_length`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from magfin.core.constants import STANDARD_GRAVITY
from magfin.core.errors import MagfinError, check_finite
from magfin.design import Design
from magfin.dynamics.equilibria import analyse, travel_limits
from magfin.dynamics.period import exact_period
from magfin.fluid.hydrodynamics import Fluid, FluidTerms, drag_constant, drag_power
from magfin.fluid.plate_drag import stokes_layer, strip_drag
from magfin.fluid.validity import Validity, assess
from magfin.fluid.wake import (
    edge_added_mass,
    edge_forces,
    strouhal,
    swimming_speed,
    wake_damping,
    wake_stiffness,
)
from magfin.physics.contact import Contact
from magfin.physics.energetics import equivalent_gamma
from magfin.physics.model import Model


def design_with_mass(design: Design, mass: float) -> tuple[Design, Model]:
    """The design with its moving mass replaced and damping removed, and its model.

    Magnets given by geometry or by C keep their force constants (N m^4); the model's per-unit-mass
    constants follow the new mass.

    Parameters
    ----------
    design : Design
    mass : float, kg

    Returns
    -------
    design : Design
    model : Model
    """
    d = design.replace(mass=check_finite("mass", mass, positive=True, unit="kg"),
                       damping_ratio=None, gamma=None)
    return d, d.model()


def small_amplitude_frequency(model: Model) -> float:
    """sqrt(Det)/(2 pi) (Hz) at the model's center; MagfinError("design", ...) without a center.

    Parameters
    ----------
    model : Model

    Returns
    -------
    float, Hz
    """
    an = analyse(model.replace(gamma=0.0))
    if an.center is None:
        raise MagfinError("design", model.to_dict(), "a design whose fin has a center (Det > 0)")
    return math.sqrt(an.center.det) / (2 * math.pi)


@dataclass(frozen=True)
class Thrust:
    """Lighthill's mean thrust and work rate at the trailing edge for ``x = A cos(omega t)`` (SI).

    Parameters
    ----------
    bollard : float, N
        Mean thrust at zero forward speed (N).
    at_speed : float, N
        Mean thrust at the swimming speed ``speed`` (N); negative means net drag.
    speed : float, m/s
        U (m/s).
    work_rate : float, W
        Mean rate of work on the fluid at U, ``m_te U <h_t W>`` (W); 0 at U = 0.
    """

    bollard: float
    at_speed: float
    speed: float
    work_rate: float

    def to_dict(self) -> dict[str, Any]:
        """The thrust as plain JSON data.

        Returns
        -------
        dict of str to Any
            bollard and at_speed (N), speed (m/s), work_rate (W).
        """
        return {"bollard": self.bollard, "at_speed": self.at_speed, "speed": self.speed,
                "work_rate": self.work_rate}


def _edge(terms: FluidTerms, fluid: Fluid) -> tuple[float, float]:
    """(m_te in kg/m, chord in m) at the trailing edge."""
    chord = terms.section_chord if terms.shape.extension > 0 else terms.fin_width
    return edge_added_mass(fluid.density, chord), chord


def lighthill_thrust(terms: FluidTerms, fluid: Fluid, amplitude: float, omega: float, *,
                     speed: float = 0.0) -> Thrust:
    """Elongated-body mean thrust of the fin's trailing edge
    (:func:`magfin.fluid.wake.edge_forces`).

    The trailing edge is the end of the thrust section (or the second support without one, which
    does not move: no bollard thrust). Its displacement is ``h = tip x`` and its slope
    ``h_x = slope x``, in phase with x = A cos(omega t).

    Parameters
    ----------
    terms : FluidTerms
        The fin's fluid terms (shape, widths).
    fluid : Fluid
        The fluid (its density).
    amplitude : float, m
        A at the magnet (m).
    omega : float, rad/s
        Angular frequency (rad/s), > 0.
    speed : float, m/s
        Forward swimming speed U (m/s), >= 0.

    Returns
    -------
    Thrust
    """
    a = check_finite("amplitude", amplitude, unit="m")
    m_te, _ = _edge(terms, fluid)
    h, hs = terms.shape.tip * a, terms.shape.slope * a
    rest = edge_forces(m_te, h, hs, omega, 0.0)
    run = edge_forces(m_te, h, hs, omega, speed)
    return Thrust(bollard=rest.thrust, at_speed=run.thrust, speed=float(speed),
                  work_rate=run.work_rate)


@dataclass(frozen=True)
class FluidEstimate:
    """The fin in water at amplitude A and frequency f (SI); the CLI's ``magfin fluid`` JSON.

    Parameters
    ----------
    added_mass, body_mass, total_mass : float
        kg (:class:`magfin.fluid.MovingMass`).
    small_amplitude_frequency_hz : float, Hz
        sqrt(Det)/(2 pi) at the center with the total mass (Hz).
    frequency_hz : float, Hz
        f used below: as given, else the natural frequency of the orbit released at A (Hz).
    amplitude : float, m
        A at the magnet (m).
    drag_model, drag_coefficient_effective : str, float
        The fluid's drag model and the one C_d (-) that gives the strip-integrated drag at A.
    drag_constant : float, kg/m
        beta (kg/m) at A: the drag force at the magnet is ``-beta |v| v``.
    equivalent_gamma : float, s^-1
        Harmonic-balance linear damping of the drag at A and f (s^-1).
    structural_gamma, wake_gamma : float, s^-1
        The fin's material damping eta k/omega_0 and the wake's U m_te tip^2/m at ``speed``
        (s^-1).
    total_gamma : float, s^-1
        Their sum with equivalent_gamma (s^-1).
    damping_ratio_paper : float, -
        total_gamma/(2 sqrt(k)), k = K/m: the paper's Q (-).
    damping_ratio : float, -
        total_gamma/(2 omega), omega = 2 pi f: the damping ratio of the oscillation at A (-).
    max_amplitude : float or None, m
        Largest safe amplitude (m): bounded and clear of the magnets
        (:func:`magfin.dynamics.equilibria.travel_limits`); mass-independent.
    reynolds : float, -
        rho V c/mu at the fastest strip, V its peak speed, c its width (-).
    keulegan_carpenter : float, -
        V T/c = 2 pi A phi_max/c at that strip (-).
    mean_thrust_bollard, mean_thrust : float, N
        Lighthill's mean thrust at U = 0 and at ``speed`` (N).
    speed : float, m/s
        U (m/s): as given, else the body's ``speed`` if > 0, else the swimming speed, else 0.
    swimming_speed : float or None, m/s
        U (m/s) where the mean thrust equals the body's drag (None without ``[body] drag_area``
        or without thrust).
    strouhal, froude_efficiency : float or None, -
        f 2|h_te|/U and T U/P at ``speed`` (-); None at U = 0.
    body_drag : float or None, N
        1/2 rho C_d A U^2 at ``speed`` (N); None without a drag area.
    cost_of_transport : float or None, -
        hydrodynamic_power/(M g U) (-) at ``speed``: the mechanical power the fin gives the water
        (the electrical cost is higher); None without ``[body] mass`` or at U = 0.
    wake_stiffness : float, N/m
        The wake's reactive stiffness at ``speed`` (N/m, negative softens), not in the model.
    drag_power, lighthill_power, hydrodynamic_power : float, W
        Mean power of the quadratic drag, Lighthill's work rate at U, and their sum (W).
    validity : Validity
        :class:`magfin.fluid.validity.Validity`: what is outside its theory, and why.
    """

    added_mass: float
    body_mass: float
    total_mass: float
    small_amplitude_frequency_hz: float
    frequency_hz: float
    amplitude: float
    drag_model: str
    drag_coefficient_effective: float
    drag_constant: float
    equivalent_gamma: float
    structural_gamma: float
    wake_gamma: float
    total_gamma: float
    damping_ratio_paper: float
    damping_ratio: float
    max_amplitude: float | None
    reynolds: float
    keulegan_carpenter: float
    mean_thrust_bollard: float
    mean_thrust: float
    speed: float
    swimming_speed: float | None
    strouhal: float | None
    froude_efficiency: float | None
    body_drag: float | None
    cost_of_transport: float | None
    wake_stiffness: float
    drag_power: float
    lighthill_power: float
    hydrodynamic_power: float
    validity: Validity

    @property
    def equivalent_damping_ratio(self) -> float:
        """Old name of :attr:`damping_ratio_paper` (gamma/(2 sqrt(k))), kept for callers."""
        return self.damping_ratio_paper

    def to_dict(self) -> dict[str, Any]:
        """The estimate as plain JSON data (the ``magfin fluid`` JSON).

        Returns
        -------
        dict of str to Any
            Each field in its unit (class docstring); validity as its own ``to_dict``.
        """
        out = {f: getattr(self, f) for f in self.__dataclass_fields__}
        out["validity"] = self.validity.to_dict()
        return out


def _safe_amplitude(model: Model, contact: Contact, separatrix: float | None) -> float | None:
    """The largest amplitude (m) neither escaping nor touching a magnet (travel_limits)."""
    tl = travel_limits(model, contact)
    return separatrix if tl is None else tl.max_amplitude


def fluid_estimate(design: Design, terms: FluidTerms, fluid: Fluid, amplitude: float, *,
                   frequency: float | None = None, speed: float | None = None) -> FluidEstimate:
    """Mass, frequency, damping, thrust, swimming speed and power of a design's fin in a fluid.

    Parameters
    ----------
    design : Design
        The design (its magnets and beam, its fin's loss factor and its ``body``; its own
        ``mass`` and stated damping are replaced).
    terms : FluidTerms
        :func:`magfin.fluid.hydrodynamics.fluid_terms` of the design's fin in ``fluid``.
    fluid : Fluid
        The fluid.
    amplitude : float, m
        A, displacement of the magnet from the center (m), inside the bounded range.
    frequency : float or None, Hz
        f (Hz), > 0; default the natural frequency of the orbit released at rest from A.
    speed : float or None, m/s
        Forward speed U (m/s) for the thrust at speed, the wake and the cost of transport;
        default the body's ``speed`` if > 0, else the swimming speed, else 0.

    Returns
    -------
    FluidEstimate
    """
    a = check_finite("amplitude", amplitude, unit="m")
    d, model = design_with_mass(design, terms.mass.total)
    an = analyse(model.conservative())
    if an.center is None:
        raise MagfinError("design", model.to_dict(), "a design whose fin has a center (Det > 0)")
    f0 = math.sqrt(an.center.det) / (2 * math.pi)
    if frequency is None:
        f = float(exact_period(model.conservative(), [a], analysis=an).frequency_hz[0])
    else:
        f = check_finite("frequency", frequency, positive=True, unit="Hz")
    omega = 2 * math.pi * f
    fin, sec, sh = design.fin, design.thrust_section, terms.shape
    beta = drag_constant(fin, fluid, sec, amplitude=abs(a)) if a != 0 else terms.drag
    g_eq = float(equivalent_gamma(beta / terms.mass.total, a, omega))
    assert fin.length is not None and fin.magnet_position is not None
    sd = strip_drag(fin.length, fin.magnet_position, terms.fin_width, max(abs(a), 1e-300),
                    steady=fluid.drag_coefficient, extension=sh.extension,
                    chord=terms.section_chord)
    if abs(sh.tip) > sh.span_maximum:
        phi_max, width = abs(sh.tip), terms.section_chord
    else:
        phi_max, width = sh.span_maximum, terms.fin_width
    v_max = omega * abs(a) * phi_max
    m_te, chord = _edge(terms, fluid)
    h, hs = sh.tip * a, sh.slope * a
    body = design.body
    u_swim = None
    if body is not None and body.drag_area is not None:
        u_swim = swimming_speed(m_te, h, hs, omega, density=fluid.density,
                                drag_area=body.drag_area)
    if speed is not None:
        u = check_finite("speed", speed, nonnegative=True, unit="m/s")
    elif body is not None and body.speed > 0:
        u = body.speed
    else:
        u = 0.0 if u_swim is None else u_swim
    rest, run = edge_forces(m_te, h, hs, omega, 0.0), edge_forces(m_te, h, hs, omega, u)
    g_s = d.structural_gamma
    g_w = wake_damping(fluid.density, chord, sh.tip, u) / terms.mass.total if sh.extension else 0.0
    total = g_eq + g_s + g_w
    p_drag = float(drag_power(beta, a, omega))
    p_hydro = p_drag + run.work_rate
    cot = (p_hydro / (body.mass * STANDARD_GRAVITY * u)
           if body is not None and body.mass is not None and u > 0 else None)
    validity = assess(drag_model=fluid.drag_model, kc_max=sd.kc_max,
                      below_fit_fraction=sd.below_fit_fraction, excursion=abs(a) * phi_max,
                      stokes_layer=stokes_layer(fluid.viscosity / fluid.density, omega),
                      speed=u, section_length=None if sec is None else sec.length,
                      section_chord=None if sec is None else chord,
                      edge_kc=None if sec is None else 2 * math.pi * abs(h) / chord)
    return FluidEstimate(
        added_mass=terms.mass.added, body_mass=terms.mass.body, total_mass=terms.mass.total,
        small_amplitude_frequency_hz=f0, frequency_hz=f, amplitude=a,
        drag_model=fluid.drag_model,
        drag_coefficient_effective=(sd.effective_coefficient if fluid.drag_model == "kc"
                                    else fluid.drag_coefficient),
        drag_constant=beta, equivalent_gamma=g_eq, structural_gamma=g_s, wake_gamma=g_w,
        total_gamma=total, damping_ratio_paper=total / (2 * math.sqrt(d.k)),
        damping_ratio=total / (2 * omega),
        max_amplitude=_safe_amplitude(model, d.contact, an.max_amplitude),
        reynolds=fluid.density * v_max * width / fluid.viscosity,
        keulegan_carpenter=2 * math.pi * abs(a) * phi_max / width,
        mean_thrust_bollard=rest.thrust, mean_thrust=run.thrust, speed=u,
        swimming_speed=u_swim, strouhal=strouhal(f, h, u),
        froude_efficiency=run.froude_efficiency,
        body_drag=(0.5 * fluid.density * body.drag_area * u * u
                   if body is not None and body.drag_area is not None else None),
        cost_of_transport=cot,
        wake_stiffness=wake_stiffness(fluid.density, fin.length, fin.magnet_position,
                                      terms.fin_width, u),
        drag_power=p_drag, lighthill_power=run.work_rate, hydrodynamic_power=p_hydro,
        validity=validity)


@dataclass(frozen=True)
class PropulsiveCost:
    """Electrical cost of thrust (SI); None where it needs what was not given.

    Parameters
    ----------
    power_per_thrust : float or None, W/N
        P_el/T (W/N).
    energy_per_distance : float or None, J/m
        P_el/U (J/m), for U > 0.
    cost_of_transport : float or None, -
        P_el/(M g U) (-), for U > 0 and a vehicle mass M.
    """

    power_per_thrust: float | None
    energy_per_distance: float | None
    cost_of_transport: float | None

    def to_dict(self) -> dict[str, Any]:
        """The cost as plain JSON data.

        Returns
        -------
        dict of str to Any
            power_per_thrust (W/N), energy_per_distance (J/m), cost_of_transport (-); None where
            not computed.
        """
        return {"power_per_thrust": self.power_per_thrust,
                "energy_per_distance": self.energy_per_distance,
                "cost_of_transport": self.cost_of_transport}


def propulsive_cost(electrical_power: float, thrust: float, *, speed: float = 0.0,
                    vehicle_mass: float | None = None) -> PropulsiveCost:
    """Electrical power per newton, energy per metre and cost of transport.

    Parameters
    ----------
    electrical_power : float, W
        Mean electrical power of the coils (W), >= 0 (e.g.
        :attr:`magfin.studies.solenoid.CoilDrive.electrical_power_mean` of a run in water).
    thrust : float, N
        Mean thrust (N); power per thrust is None for thrust <= 0.
    speed : float, m/s
        Swimming speed U (m/s), >= 0.
    vehicle_mass : float or None, kg
        The robot's mass M (kg), > 0, for the dimensionless cost of transport.

    Returns
    -------
    PropulsiveCost
    """
    p = check_finite("electrical_power", electrical_power, nonnegative=True, unit="W")
    t = check_finite("thrust", thrust, unit="N")
    u = check_finite("speed", speed, nonnegative=True, unit="m/s")
    mv = None if vehicle_mass is None else check_finite("vehicle_mass", vehicle_mass,
                                                        positive=True, unit="kg")
    return PropulsiveCost(power_per_thrust=p / t if t > 0 else None,
                          energy_per_distance=p / u if u > 0 else None,
                          cost_of_transport=p / (mv * STANDARD_GRAVITY * u)
                          if u > 0 and mv is not None else None)
