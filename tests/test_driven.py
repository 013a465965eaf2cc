"""The closed loop through the coils: energy books, the ideal-force limit, the driver's limits."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from conftest import cli_error, run_cli
from magfin.control import DEFAULT_GAINS, PID, Reference, natural_reference, run_control
from magfin.control.driven import CoilDriven, DrivenRun, run_driven
from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.hardware.electrics import CoilCircuit
from magfin.physics.model import Model

A = 2e-3
Setup = tuple[Design, Model, Reference]

#: The soak (MAGFIN_SLOW=1) adds the CLI's voltage-driven run.
SLOW = os.environ.get("MAGFIN_SLOW") == "1"


@pytest.fixture(scope="module")
def setup(paper: Design) -> Setup:
    d = paper.replace(damping_ratio=0.1)
    m = d.model()
    ref = natural_reference(m, A, A, 0.0, contact_distance=d.contact)
    return d, m, ref


def _circuit(d: Design, **changes: float) -> CoilCircuit:
    return CoilCircuit.from_pair(d.coil_pair(d.coil.replace(**changes)))


@pytest.fixture(scope="module")
def roomy(setup: Setup) -> tuple[DrivenRun, CoilCircuit]:
    # a driver that never limits: 1 A, 1 kV
    d, m, ref = setup
    c = _circuit(d, current_limit=1.0, supply_voltage=1000.0)
    run = run_driven(m, PID(DEFAULT_GAINS, ref), ref, c, A, mass=d.mass, drive="current",
                     periods=3, contact_distance=d.contact)
    return run, c


def test_energy_books_balance(roomy: tuple[DrivenRun, CoilCircuit]) -> None:
    run, c = roomy
    b = run.books
    # the integrals are states of the one solve: the identity V i = R i^2 + F v + L i di/dt
    # holds pointwise, so the books close to the integrator's tolerance (rtol 1e-9)
    assert b.imbalance < 1e-6
    assert b.magnetic_energy_change == pytest.approx(
        0.5 * c.inductance * (run.current[-1] ** 2 - run.current[0] ** 2), rel=1e-12)
    # a second method: trapezoid of the sampled V i and R i^2 (400 samples a period; the
    # current's fast start-up transient of L/R ~ 0.1 ms is below the sampling, so 1e-2)
    t = run.run.t
    assert np.trapezoid(c.resistance * run.current**2, t) == pytest.approx(b.joule_energy,
                                                                          rel=1e-2)
    assert b.mean_power == pytest.approx(b.electrical_energy / t[-1], rel=1e-12)


def test_current_drive_is_the_ideal_force_when_the_driver_does_not_limit(
        setup: Setup, roomy: tuple[DrivenRun, CoilCircuit]) -> None:
    d, m, ref = setup
    run, c = roomy
    ideal = run_control(m, PID(DEFAULT_GAINS, ref), ref, A, mass=d.mass, periods=3,
                        contact_distance=d.contact)
    # the current loop (R + Kc)/L ~ 1e5 1/s lags the force by ~10 us of a 0.44 s period: the
    # orbits agree to well under 1e-4 A
    assert np.max(np.abs(run.run.x - ideal.x)) < 1e-4 * A
    # and the current is the force over k_f (quasi-static), after the start-up transient
    late = run.run.t > 0.1
    i_ideal = d.mass * ideal.F_c[late] / c.force_per_ampere(ideal.x[late])
    assert np.max(np.abs(run.current[late] - i_ideal)) < 1e-3 * np.max(np.abs(i_ideal))


def test_driver_limits_hold(setup: Setup) -> None:
    d, m, ref = setup
    c = _circuit(d)  # the design's 20 mA, 5 V
    # voltage drive only: a saturated current regulator is correct but slow (~20 s a period,
    # the regulator and the fold-back meeting at the limit), too slow for the default run
    for drive in ("voltage",):
        run = run_driven(m, PID(DEFAULT_GAINS, ref), ref, c, A, mass=d.mass, drive=drive,
                         periods=1, last_periods=1, rtol=1e-8, contact_distance=d.contact)
        # the fold-back bounds V by e + R I_lim: the current settles at the limit within L/R
        # and overshoots it by at most the integrator's error
        assert run.books.max_current <= 0.02 * (1 + 1e-6)
        assert run.books.max_voltage <= 5.0 * (1 + 1e-12)
        assert run.books.max_current > 0.019  # the demand (~0.3 A) saturates it
        assert run.books.imbalance < 1e-6


def test_voltage_drive_at_rest_charges_the_coil_at_v_over_l(setup: Setup) -> None:
    d, _, ref = setup
    c = _circuit(d, current_limit=1.0, supply_voltage=1000.0)
    law = PID(DEFAULT_GAINS, ref)
    drv = CoilDriven(law, c, d.mass, "voltage")
    z = drv.initial_state(1e-3, 0.0)
    # at rest with no current the voltage command is R i_ref (no back-EMF), so di/dt = V/L
    i_ref = d.mass * float(law.output(0.0, 1e-3, 0.0, z[1:2])) / float(c.force_per_ampere(1e-3))
    di = drv.state_derivative(0.0, 1e-3, 0.0, z)[0]
    assert di == pytest.approx(c.resistance * i_ref / c.inductance, rel=1e-12)
    with pytest.raises(MagfinError) as err:
        CoilDriven(law, c, d.mass, "torque")
    assert err.value.parameter == "drive"


@pytest.mark.skipif(not SLOW, reason="scipy's Radau over 3 periods, ~9 s; MAGFIN_SLOW=1 (the "
                    "driven run's energy books are tested in-process)")
def test_cli_voltage_drive_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "control", "--initial-position", "0.002", "--drive",
                           "voltage", "--t-end", "1.5", "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("max_current", "max_voltage", "electrical_energy", "joule_energy",
                "mechanical_work", "magnetic_energy_change", "efficiency", "mean_power"):
        assert math.isfinite(d[key])
    assert d["max_current"] <= 0.02 * (1 + 1e-6)
    assert abs(d["electrical_energy"] - d["joule_energy"] - d["mechanical_work"]
               - d["magnetic_energy_change"]) <= 1e-6 * d["electrical_energy"]


def test_cli_drive_refusal(capsys: pytest.CaptureFixture[str]) -> None:
    assert "--drive" in cli_error(capsys, "control", "--initial-position", "0.002", "--drive",
                                  "x")
