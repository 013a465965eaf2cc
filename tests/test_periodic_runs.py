"""magfin.integrate.periodic_runs: long runs of a conservative model through about two periods,
against full runs, a tight scipy reference and the period as a quadrature of the energy."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad, solve_ivp
from scipy.optimize import brentq

from magfin.dynamics.equilibria import analyse
from magfin.integrate.batch import integrate_batch
from magfin.physics.energetics import potential
from magfin.physics.model import Model, rhs


def _designs(model: Model) -> dict[str, Model]:
    """Conservative designs: the paper's, lopsided with a bias, and a softer exponent."""
    return {"paper": model,
            "lopsided": Model(k=model.k, c=(model.c[0], 0.8 * model.c[1]),
                              positions=(-0.010, 0.011), bias=2e-11),
            "alpha3": Model(k=model.k, c=(2e-7, 2e-7), positions=(-0.01, 0.01), alpha=3.0)}


def _starts(m: Model, n: int) -> np.ndarray:
    """Starts at rest over 0.999 of the bounded range, the ends 0.1 % from the separatrix."""
    an = analyse(m)
    assert an.center is not None and an.amplitude_limits is not None
    lo, hi = an.amplitude_limits
    return an.center.x + np.linspace(0.999 * lo, 0.999 * hi, n)


def _quadrature_period(m: Model, x0: float) -> float:
    """T = 2 int_a^b dx / sqrt(2 (E - V(x))) between the turning points a, b of the orbit at
    rest at x0 (energy conservation; no integration of the equation of motion), with
    x = (a + b)/2 + (b - a)/2 sin(theta), which takes the inverse square roots at a and b away:
    T = 2 int_{-pi/2}^{pi/2} (b - a)/2 cos(theta) / sqrt(2 (E - V(x))) dtheta."""
    an = analyse(m)
    assert an.center is not None and an.saddle_left and an.saddle_right
    c = an.center.x
    e = float(potential(m, x0))

    def gap(x: float) -> float:
        return e - float(potential(m, x))
    other = (brentq(gap, c, an.saddle_right.x, xtol=1e-16, rtol=9e-16) if x0 < c
             else brentq(gap, an.saddle_left.x, c, xtol=1e-16, rtol=9e-16))
    mid, half = 0.5 * (x0 + other), 0.5 * abs(other - x0)

    def g(theta: float) -> float:
        return half * math.cos(theta) / math.sqrt(max(2 * gap(mid + half * math.sin(theta)),
                                                      1e-300))
    with warnings.catch_warnings():
        # on an orbit of a few um, E - V(x) loses digits to cancellation and quad says so; its
        # result is then good to ~1e-5 relative, inside the period tolerance at that amplitude
        warnings.simplefilter("ignore", IntegrationWarning)
        val, _ = quad(g, -0.5 * math.pi, 0.5 * math.pi, epsabs=0, epsrel=1e-13, limit=400)
    return 2 * val


@pytest.mark.parametrize("name", ["paper", "lopsided", "alpha3"])
def test_against_a_tight_reference(model: Model, name: str) -> None:
    m = _designs(model)[name]
    x0 = _starts(m, 8)
    tol = 1e-8
    r = integrate_batch(m, x0, 0.0, 10.0, tolerance=tol)
    full = integrate_batch(m, x0, 0.0, 10.0, tolerance=tol, periodic=False)
    assert r.tolerance_met is not None and r.x_final_error is not None
    assert np.all(r.status == 0)
    # as the full run: the starts 0.1 % from the separatrix may be marked unmet (x0 -> x(10 s)
    # there amplifies a 1e-14 step error past 1e-8), all others meet it
    assert np.all(r.tolerance_met[1:-1])
    assert np.sum(r.tolerance_met) >= np.sum(full.tolerance_met)
    # the point: about two periods of steps against 50-100 (plus the error estimate's runs)
    assert np.sum(r.steps) < 0.2 * np.sum(full.steps)
    omega = math.sqrt(m.k)
    for j in (0, 3, 4, 7):  # both ends 0.1 % from the separatrix, and two inside
        sol = solve_ivp(lambda t, y: rhs(m, t, y), (0.0, 10.0), [x0[j], 0.0],
                        method="DOP853", rtol=2.3e-14, atol=1e-18)
        # the reference's own error: 1e-10 m at 0.999 of the separatrix (test_batch), a
        # hundredth of the tolerance, so the tolerance itself is the bound to hold
        err = abs(r.x_final[j] - sol.y[0, -1])
        if r.tolerance_met[j]:
            assert err <= tol
            assert abs(r.v_final[j] - sol.y[1, -1]) / omega <= tol
        # the estimate (difference of two runs 16x apart) bounds the error, met or not; its
        # margin is DOP853's ~16^(8/9) ratio of the two runs' errors: a half is generous
        assert r.x_final_error[j] >= 0.5 * err


@pytest.mark.parametrize("name", ["paper", "lopsided", "alpha3"])
def test_period_and_extremes_from_energy(model: Model, name: str) -> None:
    m = _designs(model)[name]
    x0 = _starts(m, 6)  # an even count: no start at the center itself
    r = integrate_batch(m, x0, 0.0, 10.0, tolerance=1e-9)
    full = integrate_batch(m, x0, 0.0, 10.0, tolerance=1e-9, periodic=False)
    np.testing.assert_array_equal(r.crossings, full.crossings)
    for j in range(x0.size):
        t_q = _quadrature_period(m, float(x0[j]))
        # the period error allowed: omega A period_error <= tolerance (the batch's definition)
        amp = 0.5 * (r.x_max[j] - r.x_min[j])
        assert abs(r.period[j] - t_q) <= 1e-9 / (math.sqrt(m.k) * amp)
        # the start at rest is a turning point: one extreme is x0 itself, to the tolerance
        assert min(abs(r.x_min[j] - x0[j]), abs(r.x_max[j] - x0[j])) <= 1e-9


def test_runs_that_are_not_periodic_are_full_runs(model: Model) -> None:
    # starts beyond the separatrix reach the magnets' contact; a run shorter than two periods
    # never reaches its second crossing; a damped model is not conservative: all step for step
    # the full run, bit for bit
    xs = np.array([3.6e-3, -3.7e-3, 1e-3])
    cases = ((model, xs[:2], 10.0), (model, xs, 0.4), (model.replace(gamma=0.5), xs, 10.0))
    for m, x0, t_end in cases:
        a = integrate_batch(m, x0, 0.0, t_end, tolerance=1e-8)
        b = integrate_batch(m, x0, 0.0, t_end, tolerance=1e-8, periodic=False)
        for name in ("x_final", "v_final", "t_final", "status", "contact_time", "steps"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    a = integrate_batch(model, xs, 0.0, 10.0, tolerance=1e-8)
    assert list(a.status) == [1, 1, 0]


def test_moving_starts_and_no_orbit_summaries(model: Model) -> None:
    # starts with speed (the start is no turning point) and orbit=False: the same answers as the
    # full run within the tolerance both meet; no extremes or period reported
    x0 = np.array([-2e-3, 0.5e-3, 2.5e-3])
    v0 = np.array([0.02, -0.03, 0.01])
    tol = 1e-8
    r = integrate_batch(model, x0, v0, 10.0, tolerance=tol, orbit=False)
    full = integrate_batch(model, x0, v0, 10.0, tolerance=tol, orbit=False, periodic=False)
    assert r.tolerance_met is not None and full.tolerance_met is not None
    assert np.all(r.tolerance_met) and np.all(full.tolerance_met)
    # each within tol of the truth, so within 2 tol of each other
    assert np.all(np.abs(r.x_final - full.x_final) <= 2 * tol)
    assert np.all(np.isnan(r.period)) and np.all(r.crossings == 0)
    assert np.all(np.isnan(r.x_min))
