"""The designer's coil question (``magfin coil --supply-voltage V --current-limit I``): the
chosen winding by hand, the largest amplitude against a bang-bang integration of the equation
of motion, a harmonic hand calculation and a driven run through the circuit; pet_fin in water
and in air, the paper's design, and a lopsided design."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from conftest import cli_error, run_cli
from magfin.control.defaults import small_amplitude_omega
from magfin.design import Design
from magfin.design.files import load_design, paper_design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.orbit_loss import holding_accel
from magfin.hardware.thermal import WATER_HEAT_TRANSFER, steady_rise
from magfin.physics.model import acceleration
from magfin.studies.driver_coil import DriverCoil, awg_diameter, coil_for_driver

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PET = EXAMPLES / "pet_fin.toml"


def _lopsided(tmp: Path) -> Design:
    """pet_fin with its fixed magnets at -7 and +9.5 mm: the center and the orbit off-centre."""
    text = PET.read_text().replace("position = -0.008", "position = -0.007").replace(
        "position = 0.008", "position = 0.0095")
    path = tmp / "lopsided.toml"
    path.write_text(text)
    return load_design(path)


@pytest.fixture(scope="module")
def designs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Design]:
    pet = load_design(PET)
    # in air: no fluid, the mass from the parts alone; no damping is modelled in air, so a
    # damping ratio is given (without one any orbit is held: see the range test)
    air = dataclasses.replace(pet, fluid=None, mass=None).override(damping_ratio=0.02)
    return {"pet_water": pet, "pet_air": air,
            "paper": paper_design().override(damping_ratio=0.1),
            "lopsided": _lopsided(tmp_path_factory.mktemp("coil"))}


@pytest.fixture(scope="module")
def answers(designs: dict[str, Design]) -> dict[str, DriverCoil]:
    return {k: coil_for_driver(d, 5.0, 0.1) for k, d in designs.items()}


def test_pet_fin_in_water_winding_by_hand(answers: dict[str, DriverCoil]) -> None:
    r = answers["pet_water"]
    # AWG 35: 0.127 mm x 92^(1/39) = 0.14261 mm; turns floor(0.6 x 3 mm x 3 mm / (pi d^2/4))
    d = 0.127e-3 * 92 ** (1 / 39)
    area = math.pi * d * d / 4
    assert r.gauge == 35 and r.winding.wire_diameter == pytest.approx(d, rel=1e-12)
    assert r.winding.n == math.floor(0.6 * 9e-6 / area) == 338
    # the current is the 6 A/mm^2 rule's, J A = 95.85 mA, under the driver's 100 mA; the
    # thinner AWG 36-38 carry the same ampere-turns (J x copper area) and tie: the thicker wins
    at = r.at_max
    assert at is not None and at.limited_by == "current density"
    assert at.current == pytest.approx(6e6 * area, rel=1e-12)
    assert r.ratings.thermal.heat_transfer == WATER_HEAT_TRANSFER
    # resistance by hand: rho N 2 pi r_mean / area, two coils; the rise is the model's at I
    assert 2 * r.winding.resistance == pytest.approx(2 * 1.68e-8 * 338 * 2 * math.pi * 5e-3
                                                     / area, rel=1e-12)
    assert at.temperature_rise == pytest.approx(
        steady_rise(r.winding, at.current, r.ratings.thermal).peak_rise, rel=1e-12)
    assert at.temperature_rise < 40 and at.voltage_resistive < 5.0
    others = [c for c in r.candidates if c["gauge"] in (36, 37, 38)]
    assert all(c["max_amplitude"] == pytest.approx(r.max_amplitude, rel=0.005) for c in others)


def test_pet_fin_in_water_amplitude_by_a_harmonic_hand_calculation(
        designs: dict[str, Design], answers: dict[str, DriverCoil]) -> None:
    # a small orbit is harmonic at omega0 = sqrt(Det(x*)): the loss per cycle is
    # m (gamma pi omega A^2 + drag (8/3) omega^2 A^3) and the bang-bang work 2 N I k_f(0) 2A
    # (k_f varies by ~0.3 % over +-0.26 mm): A solves their balance. The anharmonicity (the
    # frequency falls 0.07 % at A) and k_f's rise away from 0 are measured at 0.13 %; 0.5 %
    d, r = designs["pet_water"], answers["pet_water"]
    m = d.model()
    w0 = small_amplitude_omega(m, 0.0)
    assert r.at_max is not None
    kf0 = float(d.coil_pair(r.winding).force_per_ampere(0.0))
    i = r.at_max.current

    def balance(a: float) -> float:
        return d.mass * (m.gamma * math.pi * w0 * a * a + m.drag * 8 / 3 * w0**2 * a**3) \
            - 4 * kf0 * i * a

    assert r.max_amplitude == pytest.approx(brentq(balance, 1e-6, 1e-2), rel=5e-3)


def _bang_bang_turning_points(design: Design, r: DriverCoil, start: float,
                              periods: int = 30) -> tuple[float, float]:
    """Integrate m x'' = m a(x, v) + k_f(x) I sign(v) (the chosen winding at the current it can
    push, sign smoothed over 0.1 % of the orbit's peak speed) from rest at x* + start, and
    return the last 5 periods' turning points (right - x*, x* - left) in m."""
    m = design.model()
    xc = analyse(m.replace(gamma=0.0)).center.x  # type: ignore[union-attr]
    need = r.need_at_max
    assert need is not None and r.at_max is not None
    pair = design.coil_pair(r.winding)
    kf = pair.interpolant(need.turning_left - 2 * start, need.turning_right + 2 * start)
    i = r.at_max.current
    t_period = 1 / need.frequency_hz
    v_smooth = 1e-3 * 2 * math.pi * need.frequency_hz * r.max_amplitude

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        x, v = y
        force = float(kf(x)) * i * math.tanh(v / v_smooth)
        return [v, float(acceleration(m, x, v)) + force / design.mass]

    sol = solve_ivp(rhs, (0.0, periods * t_period), [xc + start, 0.0], rtol=1e-9, atol=1e-13,
                    max_step=t_period / 100, dense_output=True)
    x = sol.sol(np.linspace((periods - 5) * t_period, periods * t_period, 5001))[0]
    return float(x.max() - xc), float(xc - x.min())


@pytest.mark.parametrize("name", ["pet_water", pytest.param("pet_air", marks=pytest.mark.skipif(
    os.environ.get("MAGFIN_SLOW") != "1", reason="a third design, ~2 s; MAGFIN_SLOW=1")),
    "paper", "lopsided"])
def test_bang_bang_steady_orbit_is_the_largest_amplitude(
        name: str, designs: dict[str, Design], answers: dict[str, DriverCoil]) -> None:
    # the coil pumping as hard as it can settles where its work per cycle meets the loss: the
    # answer's A. Integrating the equation of motion itself (no natural-orbit integrals) from
    # A and from 1.3 A, the orbit holds or decays to A; the answer assumes the natural orbit,
    # whose shape the coil's force (up to ~15 % of the restoring force) distorts: measured
    # within 0.8 % on these designs, 1.5 % asked
    d, r = designs[name], answers[name]
    assert 0 < r.max_amplitude < r.amplitude_bound and not r.limited_by_range
    need = r.need_at_max
    assert need is not None
    for start in (r.max_amplitude, 1.3 * r.max_amplitude):
        right, left = _bang_bang_turning_points(d, r, start)
        assert right == pytest.approx(r.max_amplitude, rel=0.015)
        center = need.turning_right - r.max_amplitude
        assert left == pytest.approx(center - need.turning_left, rel=0.015)
    if name == "lopsided":  # the center is off the magnets' midpoint, the swings unequal
        center = need.turning_right - r.max_amplitude
        assert abs(center) > 1e-4
        assert abs((center - need.turning_left) / r.max_amplitude - 1) > 0.01


def test_each_medium_binds_its_own_limit(answers: dict[str, DriverCoil]) -> None:
    # in air (7 W/m^2/K) the 40 K rise binds before the 6 A/mm^2 rule; in water (500) the rule
    at_air, at_water = answers["pet_air"].at_max, answers["pet_water"].at_max
    assert at_air is not None and at_water is not None
    assert at_air.limited_by == "temperature rise"
    assert at_air.temperature_rise == pytest.approx(40.0, rel=1e-9)
    assert at_air.current_density < 6e6
    assert at_water.limited_by == "current density" and at_water.temperature_rise < 40


def test_driven_run_through_the_circuit_reaches_the_answer(
        designs: dict[str, Design], answers: dict[str, DriverCoil]) -> None:
    # pet_fin in water, the chosen winding on a 5 V driver limited at the current it can push,
    # the energy law asking for 2 mm (out of reach) with the voltage drive (the circuit's L,
    # R and back-EMF integrated): the steady amplitude is the answer's. Measured 0.4 % (the
    # driven current is not a perfect square wave; the orbit is not the natural one); 1.5 %
    from magfin.control.controllers import run_controller
    from magfin.control.driven import run_driven
    from magfin.control.effort import orbit_metrics
    from magfin.hardware.electrics import CoilCircuit

    d, r = designs["pet_water"], answers["pet_water"]
    assert r.at_max is not None
    m = d.model()
    ideal = run_controller("energy", m, 2e-3, r.max_amplitude, mass=d.mass,
                           contact_distance=d.contact)
    w = r.winding.replace(current_limit=r.at_max.current, supply_voltage=5.0)
    circuit = CoilCircuit.from_pair(d.coil_pair(w))
    driven = run_driven(m, ideal.controller, ideal.reference, circuit, r.max_amplitude,
                        mass=d.mass, drive="voltage", contact_distance=d.contact, rtol=1e-7)
    got = orbit_metrics(driven.run, m.gamma, drag=m.drag).amplitude
    assert got == pytest.approx(r.max_amplitude, rel=0.015)
    assert driven.books.max_voltage <= 5.0 + 1e-9


def test_asked_amplitude_out_of_reach_says_so(designs: dict[str, Design]) -> None:
    d = designs["pet_water"]
    r = coil_for_driver(d, 5.0, 0.1, amplitude=2e-3)
    at = r.at_amplitude
    assert at is not None and not at.holds and r.amplitude == 2e-3
    # the need is the energy law's bang-bang bound m u_min on the natural orbit of 2 mm
    assert at.force_needed == pytest.approx(d.mass * holding_accel(d.model(), 2e-3), rel=1e-9)
    assert at.force_needed > 10 * at.force_available  # 78 mN needed, ~2.3 mN given


def test_low_supply_is_voltage_limited(designs: dict[str, Design]) -> None:
    # 0.5 V: the best wire's resistive drop binds; I (R(T) + (4/pi) omega L) + max|k_f v| = V
    d = designs["pet_water"]
    r = coil_for_driver(d, 0.5, 0.1)
    at, need = r.at_max, r.need_at_max
    assert at is not None and need is not None and at.limited_by == "supply voltage"
    rise = steady_rise(r.winding, at.current, r.ratings.thermal)
    omega = 2 * math.pi * need.frequency_hz
    total = at.current * (2 * rise.resistance + 4 / math.pi * omega * r.inductance) + at.back_emf
    assert total == pytest.approx(0.5, rel=1e-9)
    assert r.max_amplitude < coil_for_driver(d, 5.0, 0.1).max_amplitude


def test_undamped_design_is_bounded_by_its_range(designs: dict[str, Design]) -> None:
    # the paper's design as given (Q = 0, no drag): no loss, every orbit is held, and the
    # answer is the searched fraction of the design's bound
    r = coil_for_driver(paper_design(), 5.0, 0.02)
    assert r.limited_by_range and r.max_amplitude == pytest.approx(0.95 * r.amplitude_bound)
    assert r.searched_to == r.max_amplitude


def test_awg_series() -> None:
    # ASTM B258: AWG 36 is 0.127 mm by definition, AWG 0000 0.46 in, 39 steps per factor 92
    assert awg_diameter(36) == pytest.approx(0.127e-3, rel=1e-15)
    assert awg_diameter(-3) == pytest.approx(0.46 * 25.4e-3, rel=1e-12)
    assert awg_diameter(30) == pytest.approx(0.2546e-3, rel=1e-3)


def _strict(text: str) -> dict[str, object]:
    def refuse(c: str) -> None:
        raise ValueError(c)

    return json.loads(text, parse_constant=refuse)  # type: ignore[no-any-return]


def test_cli_answers_the_question_in_strict_json(capsys: pytest.CaptureFixture[str],
                                                  answers: dict[str, DriverCoil]) -> None:
    code, out, _ = run_cli(capsys, "coil", "--design", str(PET), "--supply-voltage", "5",
                           "--current-limit", "0.1", "--json")
    assert code == 0
    d = _strict(out)
    assert d["gauge"] == 35 and d["turns"] == 338
    assert d["max_amplitude"] == pytest.approx(answers["pet_water"].max_amplitude, rel=1e-12)
    assert d["assumptions"] and "objective" in d and d["ratings"]["thermal"]["medium"] == "water"
    code, out, _ = run_cli(capsys, "coil", "--design", str(PET), "--supply-voltage", "5",
                           "--current-limit", "0.1", "--amplitude", "0.002")
    assert code == 0 and "holds A asked" in out and "AWG 35" in out


def test_cli_without_driver_options_is_unchanged(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "coil", "--design", str(PET), "--json")
    assert code == 0 and set(_strict(out)) == {"turns", "resistance", "inductance", "points"}


@pytest.mark.parametrize("args, name", [
    (("--supply-voltage", "nan"), "--supply-voltage"),
    (("--supply-voltage", "-5"), "--supply-voltage"),
    (("--supply-voltage", "0"), "--supply-voltage"),
    (("--current-limit", "inf"), "--current-limit"),
    (("--current-limit", "0"), "--current-limit"),
    (("--amplitude", "-1e-3"), "--amplitude"),
    (("--supply-voltage", "5", "--amplitude", "0.01"), "--amplitude"),  # beyond the bound
    (("--max-current-density", "0"), "--max-current-density"),
    (("--max-temperature-rise", "nan"), "--max-temperature-rise"),
    (("--supply-voltage", "5", "--positions", "0"), "--positions"),
])
def test_cli_refuses_bad_driver_options(capsys: pytest.CaptureFixture[str],
                                        args: tuple[str, ...], name: str) -> None:
    line = cli_error(capsys, "coil", "--design", str(PET), *args)
    assert name in line


def test_sizing_reports_current_density_and_rise(capsys: pytest.CaptureFixture[str]) -> None:
    # issue 30's sizing: pet_fin (water) sized for 100 mA by the PID; the wire's current
    # density at the peak current and the steady RMS, and the rise, now flag it beside the
    # voltage. J by hand from the JSON's own peak current and wire; the RMS by hand from the
    # drive's steady Joule power, sqrt(P_mean / R)
    code, out, _ = run_cli(capsys, "solenoid", "--design", str(PET), "--current-limit", "0.1",
                           "--damping-ratios", "0", "--starts", "1", "--json")
    assert code == 0
    sized = _strict(out)["rows"][0]["sized"]  # type: ignore[index]
    area = math.pi * sized["wire_diameter"] ** 2 / 4
    assert sized["current_density_peak"] == pytest.approx(sized["peak_current"] / area,
                                                          rel=1e-12)
    rms = math.sqrt(sized["joule_power_mean"] / sized["resistance"])
    assert sized["current_rms"] == pytest.approx(rms, rel=1e-12)
    assert sized["current_density_rms_a_per_mm2"] == pytest.approx(1e-6 * rms / area, rel=1e-12)
    assert sized["ratings"]["thermal"]["medium"] == "water"
    reasons = " | ".join(sized["infeasible_reasons"])
    assert not sized["feasible"]
    assert "supply" in reasons and "A/mm^2" in reasons
    assert "thermal runaway" in reasons or "hot spot" in reasons
