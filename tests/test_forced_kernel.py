"""The forced response's compiled shooting (magfin.integrate.shooting) against scipy's path of
magfin.dynamics.forced (``compiled=False``: ``solve_ivp`` on the 8 unscaled components), against
finite differences of its own period map, against the linear phasor, and its turning-point
polish against brentq on scipy's dense output; on the paper's design, examples/pet_fin.toml
(water: damping and quadratic drag) and a lopsided design (the center off 0, an asymmetric
well)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from magfin.design import Design
from magfin.design.files import load_design, paper_design
from magfin.dynamics import forced
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.forced import Drive, frequency_response, linear_response, periodic_orbit
from magfin.dynamics.turning_points import quintic_extremum
from magfin.integrate import aot, closed_loop, closed_loop_kernel
from magfin.physics.model import Model, acceleration, force_derivative

PET = Path(__file__).resolve().parents[1] / "examples" / "pet_fin.toml"

DESIGNS = {
    "paper": lambda: paper_design(damping_ratio=0.05),
    "pet_fin": lambda: load_design(PET),
    # the right magnet at 11.5 mm instead of 10 and a bias: the center at -0.36 mm
    "lopsided": lambda: paper_design().override(x2=0.0115, damping_ratio=0.1, bias=2e-10),
}

# Both paths take DOP853's steps with one error norm (the kernel's velocity-like components
# and their tolerances are divided by omega, which leaves every component's error/scale ratio
# as it was), so they differ by rounding amplified over a period's ~50-150 steps while their
# step sequences agree; a step accepted by one and rejected by the other makes them two valid
# solutions, each within its global error of the truth, at most steps x rtol = 150 x 1e-10 of
# each component's scale (atol / rtol). 1e-7 of the scale bounds both cases.
PATH_TOL = 1e-7


@pytest.fixture(scope="module", params=list(DESIGNS))
def design(request: pytest.FixtureRequest) -> Design:
    return DESIGNS[request.param]()


def _drive(d: Design, fraction: float) -> tuple[Drive, float]:
    """A drive whose linear peak is ``fraction`` of the largest bounded amplitude, and the
    center's small-amplitude frequency (Hz)."""
    an = analyse(d.model())
    assert an.center is not None and an.max_amplitude
    w0 = math.sqrt(an.center.det)
    return Drive(fraction * an.max_amplitude * w0 * max(d.model().gamma, 0.05 * w0)), w0


def _states(sh: forced._Shooter) -> list[tuple[float, float, float]]:
    """Starts around the center (a third and two thirds of the reach, either sign of v) at 0.8,
    1 and 1.2 of the small-amplitude frequency."""
    out = []
    for q, p, r in ((0.3, 0.0, 0.8), (-0.6, 0.3, 1.0), (0.2, -0.5, 1.2), (0.6, 0.2, 0.95)):
        out.append((sh.center + q * sh.length, p * sh.length * sh.ws, r * sh.ws))
    return out


def test_compiled_period_map_is_scipys(design: Design) -> None:
    m = design.model()
    drive, _ = _drive(design, 0.3)
    kern = forced._shooter(m, drive, compiled=True)
    ref = forced._shooter(m, drive, compiled=False)
    assert kern.pack is not None and ref.pack is None
    for x0, v0, w in _states(kern):
        a = kern.period(x0, v0, w)[:, -1]
        b = ref.period(x0, v0, w)[:, -1]
        scale = kern._atol(w) / forced.RTOL
        assert np.all(np.abs(a - b) <= PATH_TOL * scale), (a - b) / scale


def test_columns_are_the_period_maps_derivatives(design: Design) -> None:
    m = design.model()
    drive, _ = _drive(design, 0.3)
    sh = forced._shooter(m, drive, compiled=True)
    for x0, v0, w in _states(sh)[:2]:
        end = sh.period(x0, v0, w)[:, -1]
        scale = sh._atol(w) / forced.RTOL
        # central differences with steps 1e-4 of each variable's scale: truncation ~1e-8
        # (the step squared times the map's third derivative in those scales, O(1) to O(10)
        # here), the integration's noise 2 x 1e-10 / 2e-4 = 1e-6 of the column's scale
        # (the step sequence changes with the start); 1e-5 bounds both
        steps = (1e-4 * sh.length, 1e-4 * sh.length * w, 1e-4 * w)
        for col, (h, rows) in enumerate(zip(steps, ((2, 3), (4, 5), (6, 7)), strict=True)):
            e = np.zeros(3)
            e[col] = h
            hi = sh.period(x0 + e[0], v0 + e[1], w + e[2])[:2, -1]
            lo = sh.period(x0 - e[0], v0 - e[1], w - e[2])[:2, -1]
            fd = (hi - lo) / (2 * h)
            assert np.abs(fd - end[list(rows)]) == pytest.approx(
                np.zeros(2), abs=1e-5 * float(np.max(scale[list(rows)]))), (col, fd, end)


def test_steady_orbits_agree_with_scipys(design: Design) -> None:
    m = design.model()
    drive, w0 = _drive(design, 0.3)
    for r in (0.85, 1.0, 1.1):
        f = r * w0 / (2 * math.pi)
        a = periodic_orbit(m, drive, f, compiled=True)
        b = periodic_orbit(m, drive, f, compiled=False)
        # Newton stops within 1e-9 of the well's size on either residual (forced._TOL), the
        # residuals differ by PATH_TOL at most: the orbits agree to a few 1e-9 of the reach
        reach = analyse(m).max_amplitude
        tol = 1e-8 * reach
        assert a.x0 == pytest.approx(b.x0, abs=tol)
        assert a.amplitude == pytest.approx(b.amplitude, abs=tol)
        assert a.first_harmonic == pytest.approx(b.first_harmonic, abs=tol)
        assert a.phase == pytest.approx(b.phase, abs=tol / a.first_harmonic)
        # the multipliers move with the orbit by about its shift over the reach
        assert np.array(a.multipliers) == pytest.approx(np.array(b.multipliers), abs=1e-6)
        assert a.stable == b.stable


def test_small_drive_is_the_linear_phasor(design: Design) -> None:
    m = design.model()
    an = analyse(m)
    assert an.center is not None
    drive, w0 = _drive(design, 1e-3)
    keff = an.center.det
    b2 = float(force_derivative(m, an.center.x, 2)) / 2
    b3 = float(force_derivative(m, an.center.x, 3)) / 6
    for r in (0.9, 1.0, 1.05):
        f = r * w0 / (2 * math.pi)
        o = periodic_orbit(m, drive, f)
        lin = float(linear_response(m, drive, f))
        w = 2 * math.pi * f
        # harmonic balance (Nayfeh & Mook, Nonlinear Oscillations, 4.1): F = -k x + b2 x^2 +
        # b3 x^3 shifts the stiffness by (3/4 b3 - 5/6 b2^2 / k) A^2, so the amplitude by
        # about that over |k - w^2 + i gamma w|. The drag's equivalent linearisation is exact
        # for the fundamental; its third harmonic ((8/15 pi) of |v| v against (8/3 pi) for
        # the fundamental) is driven off resonance, |k - 9 w^2| ~ 8 w^2, at share x gamma_eq /
        # (40 w) of the amplitude (share: the drag's part of gamma_eq). Three times the sum
        # bounds the error; the shooting's (1e-9) is far below.
        nl = (0.75 * abs(b3) + 5 / 6 * b2**2 / keff) * lin**2 / abs(keff - w**2 + 1j * m.gamma * w)
        g_eq = forced._equivalent_damping(m, keff, w, drive.amplitude)
        share = (g_eq - m.gamma) / g_eq
        tol = 3 * (nl + share * g_eq / (40 * w)) + 1e-8
        assert tol < 1e-3
        assert o.first_harmonic == pytest.approx(lin, rel=tol)
        # the quadratic term's mean shift, k dx = b2 <x^2> = b2 A^2 / 2, to the same order
        shift = b2 * lin**2 / (2 * keff)
        assert o.mean - an.center.x == pytest.approx(
            shift, abs=tol * lin**2 * (abs(b2) / keff + 1 / an.max_amplitude))
        assert o.stable


def _scipy_excursion(m: Model, u: float, f: float, x0: float, v0: float, scale: float) -> float:
    """Half the peak-to-peak x (m) over one period from (x0, v0): solve_ivp at rtol 1e-12 in
    real time, the turning points by brentq on its dense output of v (the shooting's former
    polish)."""
    w = 2 * math.pi * f
    sol = solve_ivp(lambda t, y: [y[1], float(acceleration(m, y[0], y[1])) + u * math.cos(w * t)],
                    (0.0, 1 / f), [x0, v0], method="DOP853", rtol=1e-12,
                    atol=[1e-12 * scale, 1e-12 * scale * w], dense_output=True)
    t = np.linspace(0.0, 1 / f, 2001)
    v = sol.sol(t)[1]

    def speed(s: float) -> float:
        return float(sol.sol(s)[1])

    xs = [float(sol.sol(brentq(speed, t[j], t[j + 1], xtol=1e-15))[0])
          for j in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]]
    assert len(xs) >= 2
    return 0.5 * (max(xs) - min(xs))


def test_turning_points_are_brentq_on_scipys_dense_output(design: Design) -> None:
    m = design.model()
    drive, w0 = _drive(design, 0.6)
    reach = analyse(m).max_amplitude
    for r in (0.9, 1.0):
        f = r * w0 / (2 * math.pi)
        o = periodic_orbit(m, drive, f)
        ref = _scipy_excursion(m, drive.amplitude, f, o.x0, o.v0, o.amplitude)
        # rtol 1e-12 here, the shooting's 1e-10 over a period and the Newton tolerance 1e-9
        # of the reach on the orbit's start
        assert o.amplitude == pytest.approx(ref, abs=1e-8 * reach)


def test_quintic_extremum() -> None:
    # exact for a quintic: p = 0.1 (t - 0.3)^5 - (t - 0.3)^2 turns at t = 0.3, p = 0, on [0, 1]
    def p(t: float, k: int) -> float:
        d = t - 0.3
        return [0.1 * d**5 - d**2, 0.5 * d**4 - 2 * d, 2 * d**3 - 2][k]

    ends = (0.0, 1.0)
    got = quintic_extremum(1.0, *([p(t, k) for t in ends] for k in range(3)))
    assert got == pytest.approx(0.0, abs=1e-15)
    # sin on a 256th of a period around its top: error below h^6 / 46080 (the module's bound)
    h = 2 * math.pi / 256
    t0 = math.pi / 2 - 0.3 * h
    vals = [[math.sin(t0), math.sin(t0 + h)], [math.cos(t0), math.cos(t0 + h)],
            [-math.sin(t0), -math.sin(t0 + h)]]
    assert abs(quintic_extremum(h, *vals) - 1.0) <= h**6 / 46080 + 1e-16


def test_shooting_needs_no_new_compile() -> None:
    # the install step's warm-up compiles the closed loop's one signature; the shooting calls
    # it with the same argument types, so no JIT happens on a user's path (where the install's
    # ahead-of-time module is missing; tests/test_aot.py runs it on that module)
    closed_loop.warm()
    before = list(closed_loop_kernel.solve.signatures)
    m = paper_design(damping_ratio=0.05).model()
    with aot.jit_only():
        periodic_orbit(m, _drive(paper_design(damping_ratio=0.05), 0.3)[0], 2.0)
    assert list(closed_loop_kernel.solve.signatures) == before
    assert len(before) == 1


@pytest.mark.parametrize(("name", "fraction"), [("pet_fin", 7.0), ("lopsided", 0.6)])
def test_response_curve_agrees_with_scipys(name: str, fraction: float) -> None:
    # far into the nonlinear range (the steady amplitude up to 0.67 of the reach): the drag
    # of the water, the lopsided well's asymmetry, on both paths from the same start
    d = DESIGNS[name]()
    m = d.model()
    drive, w0 = _drive(d, fraction)
    fa, fb = 0.6 * w0 / (2 * math.pi), 1.15 * w0 / (2 * math.pi)
    at = np.linspace(fa, fb, 5)[1:-1]
    a = frequency_response(m, drive, fa, fb, frequencies=at, ds_max=0.1, compiled=True)
    b = frequency_response(m, drive, fa, fb, frequencies=at, ds_max=0.1, compiled=False)
    assert a.end == b.end == "end"
    assert len(a.orbits) == len(b.orbits) and len(a.sampled) == len(b.sampled) == 3
    reach = analyse(m).max_amplitude
    assert max(o.amplitude for o in a.sampled) > 0.3 * reach
    # each orbit corrected to 1e-9 of the reach on residuals PATH_TOL apart (as above)
    for x, y in zip(a.orbits + a.folds + a.sampled, b.orbits + b.folds + b.sampled,
                    strict=True):
        assert x.frequency_hz == pytest.approx(y.frequency_hz, rel=1e-8)
        assert x.amplitude == pytest.approx(y.amplitude, abs=1e-8 * reach)
        assert x.stable == y.stable
