"""The flexible fin on n modes in time: its one-mode reduction is the one-coordinate Model, its
linear frequencies are the beam's, it conserves energy, and its frequency at A converges in n."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.design.files import load_design
from magfin.fluid.body_added_mass import magnet_added_mass
from magfin.fluid.hydrodynamics import ThrustSection
from magfin.physics.model import rhs
from magfin.physics.symmetric import symmetric_model
from magfin.structure.beamshape import deflection_shape
from magfin.structure.febeam import FEBeam, PointMass, PointSpring, Segment
from magfin.structure.flexible_fin import FinStructure, fin_structure, magnet_rotary_inertia
from magfin.structure.modal_reduction import modal_fin
from magfin.studies.fin_dynamics import design_modal_fin, one_coordinate, time_domain
from magfin.studies.fin_modes import flexible_fin
from magfin.studies.propulsion import design_with_mass

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _water() -> Design:
    return load_design(EXAMPLES / "fin_in_water.toml")


def _pet() -> Design:
    return load_design(EXAMPLES / "pet_fin.toml")


def _lopsided() -> Design:
    """The paper's fin in water with its magnet off-centre (13 of 30 mm), magnets at -10 and
    +12 mm and a 15 mm thrust section: nothing symmetric, a center at x_c = -0.54 mm (bounded
    range 3.0 mm)."""
    d = _water()
    mags = (dataclasses.replace(d.magnets[0], position=-0.010),
            dataclasses.replace(d.magnets[1], position=0.012))
    return d.replace(fin=dataclasses.replace(d.fin, magnet_position=0.013), magnets=mags,
                     thrust_section=ThrustSection(length=0.015))


DESIGNS = {"paper_in_water": _water, "pet": _pet, "lopsided": _lopsided}


def _strip(design: Design) -> Design:
    # strip added mass on both sides: the one-coordinate model's Rayleigh–Ritz strips and the
    # FE strips are then the same added mass (the panel method is a different model)
    assert design.fluid is not None
    return design.replace(fluid=dataclasses.replace(design.fluid, added_mass_model="strip"))


def _rotary_share(design: Design) -> float:
    # the FE magnet turns with the beam's slope (rotary inertia I phi'(y)^2); the one-coordinate
    # model has no such term: 0 where the magnet is at mid-span (phi'(y) = 0)
    fin, fm = design.fin, design.fin_magnet
    assert fin.length is not None and fin.magnet_position is not None
    assert fm.density is not None
    m_mag = math.pi * fm.radius**2 * fm.length * fm.density
    slope = float(deflection_shape(np.array([fin.magnet_position]), fin.length,
                                   fin.magnet_position, derivative=1)[0])
    return magnet_rotary_inertia(fm, m_mag) * slope**2


@pytest.mark.parametrize("name", list(DESIGNS))
@pytest.mark.parametrize("terms", ["conservative", "drag_and_damping"])
def test_one_static_mode_is_the_one_coordinate_model(name: str, terms: str) -> None:
    # one coordinate on the static shape is the Rayleigh–Ritz reduction the one-coordinate model
    # is (its K, its strip mass, its strip drag, eta K/omega_0): the two time histories, the
    # second integrated independently from magfin.physics.model.rhs, agree to the integrators'
    # tolerance (rtol 1e-11 and 1e-10: a few 1e-9 of A over three periods)
    d = _strip(DESIGNS[name]())
    mf = design_modal_fin(d, 1, basis="static", added_mass="strip")
    rigid = one_coordinate(d)
    # the FE node also carries the magnet's own added mass, which the one-coordinate model
    # leaves out: added by hand
    assert d.fluid is not None
    extra = _rotary_share(d) + magnet_added_mass(d.fin_magnet, d.fluid.density)
    rigid, model = design_with_mass(rigid, rigid.mass + extra)
    assert mf.stiffness[0, 0] == pytest.approx(d.K, rel=1e-9)
    assert mf.mass[0, 0] == pytest.approx(rigid.mass, rel=1e-9)
    keep = terms != "conservative"
    if not keep:
        model = model.conservative()
    else:  # the strip quadratures are the same rule (8 x 256 Gauss points a piece): rounding
        assert mf.strip_drag.sum() > 0
    a = 1e-3  # inside every design's bounded range (the lopsided one's is 3.0 mm)
    plain = model.conservative()
    x0 = mf.center + a
    t = np.linspace(0, 3 / mf.linear_frequencies()[0], 301)
    run = mf.simulate(x0, float(t[-1]), samples=len(t), drag=keep, damping=keep, rtol=1e-10)
    ref = solve_ivp(lambda tt, y: rhs(model, tt, y), (0, t[-1]), [x0, 0.0], method="DOP853",
                    t_eval=t, rtol=1e-11, atol=1e-15)
    assert np.max(np.abs(run.x - ref.y[0])) < 2e-8 * a
    assert plain.k == pytest.approx(rigid.K / rigid.mass)
    if keep:  # damping and drag did act (the check is not on a conservative run)
        assert abs(ref.y[0][-1] - x0) > 1e-2 * a


def _pinned_beam(elements: int = 40, clamp: bool = False) -> tuple[FinStructure, float, float]:
    """A uniform 30 x 10 x 0.5 mm LDPE beam, pinned-pinned (or a cantilever), no magnet."""
    e, L, w, t, rho = 0.2e9, 0.03, 0.01, 5e-4, 920.0
    ei, mu = e * w * t**3 / 12, rho * w * t
    supports = (0.0,) if clamp else (0.0, L)
    pos = L if clamp else 0.4 * L
    beam = FEBeam((Segment(L, ei, mu),), supports=supports, clamps=(0.0,) if clamp else (),
                  point_masses=(PointMass(pos, 0.0),), point_springs=(PointSpring(pos, 0.0),),
                  elements=elements)
    st = FinStructure(beam=beam, added_mass=None, basis=None, added_mass_error=0.0,
                      magnet_position=pos, tip=L)
    return st, ei, mu


@pytest.mark.parametrize("clamp", [False, True])
def test_magnets_off_frequencies_are_the_euler_bernoulli_beam(clamp: bool) -> None:
    # analytic Euler–Bernoulli roots: pinned-pinned beta L = i pi, cantilever 1.8751, 4.6941,
    # 7.8548, 10.9955 (Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1);
    # f = (beta L)^2/(2 pi L^2) sqrt(EI/mu). 40 Hermite elements converge like h^4: measured
    # 2e-8 (mode 1) to 2e-5 (mode 4), so 5e-5
    st, ei, mu = _pinned_beam(clamp=clamp)
    L = 0.03
    roots = ([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349] if clamp
             else [math.pi * i for i in (1, 2, 3, 4)])
    exact = np.array(roots) ** 2 / (2 * math.pi * L**2) * math.sqrt(ei / mu)
    # magnets too weak to matter (c = 1e-15 N m^4 on a 1 g model), switched off in the run
    mf = modal_fin(st, 4, model=symmetric_model(1e-12, 1.0, 0.01), force_mass=1e-3, fluid=None,
                   widths=lambda s: np.full(np.shape(s), 0.01), supports=(0.0, L),
                   basis="modes")
    assert mf.linear_frequencies(magnets=False) == pytest.approx(exact, rel=5e-5)
    # and in time: released in mode 1, the magnets off, it crosses zero at f_1 (rtol 1e-10
    # over 6 periods: the crossing times to ~1e-9 relative)
    run = mf.simulate(1e-4, 6 / exact[0], shape="mode", magnets=False, rtol=1e-10,
                      drag=False, damping=False)
    assert run.frequency_hz() == pytest.approx(exact[0], rel=5e-5)


@pytest.mark.parametrize("name", list(DESIGNS))
def test_small_amplitude_frequency_is_the_fe_eigenvalue(name: str) -> None:
    # at A = 10 um the magnets act as their linearisation at the center, so the crossing
    # frequency of the 3-mode time integration is the lowest eigenvalue of the full FE problem
    # (strip added mass on all dofs, the magnets' spring at the same center): the modes basis
    # holds that eigenvector exactly, and the amplitude's own shift is (A/gap)^2 ~ 1e-6
    d = _strip(DESIGNS[name]())
    mf = design_modal_fin(d, 3, added_mass="strip")
    st = fin_structure(d.fin, d.fin_magnet, fin_density=d.fin.density or 0.0,
                       magnet_density=d.fin_magnet.density or 0.0,
                       magnet_stiffness=mf.magnet_stiffness, fluid=d.fluid,
                       thrust_section=d.thrust_section, added_mass="strip",
                       magnet_added_mass=magnet_added_mass(d.fin_magnet, 998.0))
    k, _ = st.beam.matrices()
    lam, _, _ = st.solve(k, 1)
    f_fe = math.sqrt(lam[0]) / (2 * math.pi)
    # released in the first linearised mode (the static shape would add mode 3's wiggle to
    # the crossings)
    run = mf.simulate(mf.center + 1e-5, 6 / f_fe, shape="mode", drag=False, damping=False,
                      rtol=1e-11)
    # the basis (linearised at the one-coordinate center) and the FE problem (at this
    # structure's center) differ only for the lopsided design, where the centers differ by
    # the shape's change: 1e-4 covers it
    assert run.frequency_hz() == pytest.approx(f_fe, rel=1e-4)
    assert mf.linear_frequencies()[0] == pytest.approx(f_fe, rel=1e-4)


@pytest.mark.parametrize("name", list(DESIGNS))
def test_energy_is_conserved_without_drag_and_damping(name: str) -> None:
    # kinetic + strain + magnetic potential of the 3-mode fin released at 2 mm: constant to
    # the integration tolerance (rtol 1e-10 a step, ~1e3 steps: 1e-7 of the energy bounds it)
    d = DESIGNS[name]()
    mf = design_modal_fin(d, 3, added_mass="strip")
    x0 = mf.center + 2e-3
    f1 = mf.linear_frequencies()[0]
    run = mf.simulate(x0, 4 / f1, drag=False, damping=False, rtol=1e-10, samples=400)
    e = np.array([mf.energy(run.states[:, i]) for i in range(run.states.shape[1])])
    e_ref = mf.energy(mf.start(mf.center, "static"))  # the center's energy: the zero of motion
    swing = e[0] - e_ref
    assert swing > 0
    assert np.max(np.abs(e - e[0])) < 1e-7 * swing
    # with the drag on, the energy falls (the check can fail)
    run_d = mf.simulate(x0, 4 / f1, drag=True, damping=True, rtol=1e-10, samples=400)
    e_d = np.array([mf.energy(run_d.states[:, i]) for i in range(run_d.states.shape[1])])
    assert e_d[-1] - e_ref < 0.9 * swing


def test_frequency_at_amplitude_converges_with_modes() -> None:
    # the paper's fin in water (3-D panel added mass), A = 2 mm: measured 16.8061 (n = 1, 2;
    # mode 2 is antisymmetric and does not move the magnet), 16.8034 Hz (n = 3, 4). The linear
    # frequencies are Rayleigh–Ritz upper bounds that fall with n on nested bases (the static
    # shape, then modes), and the frequency at A settles to 1e-5 from 3 to 4 modes
    d = _water()
    f = [time_domain(d, n_modes=n, amplitude=2e-3).frequency_hz for n in (1, 2, 3, 4)]
    assert abs(f[3] - f[2]) < 1e-5 * f[3]
    assert abs(f[3] - f[2]) < 0.1 * abs(f[2] - f[0])
    lin = [design_modal_fin(d, n, basis="static", added_mass="strip").linear_frequencies()[0]
           for n in (1, 2, 3, 4)]
    assert all(b <= a * (1 + 1e-12) for a, b in itertools.pairwise(lin))


@pytest.mark.parametrize("name", ["pet", "lopsided"])
def test_other_designs_converge_and_report_their_trailing_edge(name: str) -> None:
    # beyond the paper's fin: the frequency at A converges from 3 to 4 modes to 1e-3, and with
    # a thrust section the trailing edge moves per magnet amplitude as harmonic balance on the
    # linear modes says (flexible_fin, an independent computation: the describing-function
    # spring and the eigenproblem) to 10 % (measured 1 %: the time history has the higher
    # harmonics that harmonic balance drops), and well beyond the rigid section's |phi(tip)|
    # (this section of the fin's own LDPE bends: rigid_ok is False)
    d = DESIGNS[name]()
    a = 1e-3
    r3 = time_domain(d, n_modes=3, amplitude=a, added_mass="strip")
    r4 = time_domain(d, n_modes=4, amplitude=a, added_mass="strip")
    assert r4.frequency_hz == pytest.approx(r3.frequency_hz, rel=1e-3)
    assert r4.magnet_amplitude == pytest.approx(a, rel=0.2)
    if d.thrust_section is not None:
        hb = flexible_fin(_strip(d), n_modes=4, amplitude=a, added_mass="strip")
        assert not hb.rigid_ok
        assert r4.trailing_edge_ratio == pytest.approx(hb.trailing_edge_amplitude / a, rel=0.1)
        assert r4.trailing_edge_amplitude > 1.3 * r4.one_coordinate_trailing_edge_amplitude
    else:
        assert r4.trailing_edge_amplitude == 0.0


@pytest.mark.parametrize("bad", [0, 13, True, 2.5])
def test_bad_mode_counts_are_refused(bad: Any) -> None:
    with pytest.raises(MagfinError, match="modes"):
        design_modal_fin(_water(), bad)


def test_input_force_drives_the_magnet_node() -> None:
    # a static force F at the magnet node, the magnets off, eta = 0 but the drag keeping it
    # quiet: the magnet settles at F/K (the beam's stiffness at the magnet, K = 3 EJ L/(a^2 b^2));
    # loss factor 0.5 is a damping ratio of 0.25 on every mode: the first mode's transient falls
    # exp(-2 pi 0.25) = 0.21 a period, below 1e-7 after 12 (the higher modes faster)
    d = _water()
    mf = design_modal_fin(d, 3, added_mass="strip", loss_factor=0.5)
    force = 1e-3
    run = mf.simulate(0.0, 12 / mf.linear_frequencies(magnets=False)[0], magnets=False,
                      force=lambda t: force)
    assert run.x[-1] == pytest.approx(force / d.K, rel=1e-3)


def test_magnet_added_mass_is_the_tabulated_coefficient() -> None:
    # DNV-RP-H103 (2011) Table A-2: a square prism along its axis, b/a = 2 -> C_A = 0.36 on
    # V_R = a^2 b; a circular cylinder broadside, b/2a = 2.5 -> 0.78 on pi a^2 b
    from magfin.parts.magnets import CylinderMagnet

    a = 2e-3
    prism_like = CylinderMagnet(remanence=1.2, radius=a / math.sqrt(math.pi), length=2 * a)
    assert magnet_added_mass(prism_like, 1000.0) == pytest.approx(0.36 * 1000 * a**2 * 2 * a,
                                                                  rel=1e-12)
    long = CylinderMagnet(remanence=1.2, radius=1e-3, length=5e-3)
    assert magnet_added_mass(long, 1000.0, "broadside") == pytest.approx(
        0.78 * 1000 * math.pi * 1e-6 * 5e-3, rel=1e-12)
    # the paper's magnet (R = 1.5 mm, l = 3 mm, b/a = 1.128): C_A = 0.68 - 0.128 x 0.32 = 0.639,
    # 13.5 mg, about 1 % of the fin's moving mass in water
    d = _water()
    m_a = magnet_added_mass(d.fin_magnet, 998.0)
    assert m_a == pytest.approx(0.6391 * 998 * math.pi * 2.25e-6 * 3e-3, rel=1e-3)
    assert 0.005 < m_a / d.mass < 0.02
    with pytest.raises(MagfinError, match="motion"):
        magnet_added_mass(d.fin_magnet, 998.0, "sideways")


def test_twelve_modes_on_the_panel_lattice() -> None:
    # the panel lattice is refined with the Ritz basis (it was indefinite, a LinAlgError, for
    # 10 and 12 modes): mode 1 stays where 2 modes put it, within the panel method's own
    # discretisation change (measured 4e-4; the extrapolation's error estimate is ~1e-3)
    d = _water()
    few = flexible_fin(d, n_modes=2)
    many = flexible_fin(d, n_modes=12)
    assert len(many.frequencies_hz) == 12
    assert many.frequencies_hz[0] == pytest.approx(few.frequencies_hz[0], rel=1e-3)
    assert all(np.diff(many.frequencies_hz) > 0)
