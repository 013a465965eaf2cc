"""The batched adaptive DOP853 (magfin.integrate.batch) against scipy, simulate() and exact
invariants."""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from magfin.core.errors import MagfinError
from magfin.dynamics.simulate import simulate
from magfin.integrate.batch import grid_bytes, integrate_batch
from magfin.physics.energetics import energy
from magfin.physics.model import Model, force, rhs
from magfin.studies.sweep import sweep


def _reference(model: Model, x0: np.ndarray, v0: np.ndarray, t_end: float,
               t_eval: np.ndarray | None = None) -> list[np.ndarray]:
    def fun(t: float, y: np.ndarray) -> list[float]:
        return [y[1], float(force(model, y[0])) - model.gamma * y[1]]
    te = np.array([t_end]) if t_eval is None else t_eval
    return [solve_ivp(fun, (0, t_end), [a, b], method="DOP853", rtol=1e-12, atol=1e-16,
                      t_eval=te).y for a, b in zip(x0, v0, strict=True)]


def _inner_starts(model: Model, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random starts with at most half the barrier energy: bounded orbits away from the
    separatrix, where errors add up along the orbit instead of being amplified by it."""
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-2.5e-3, 2.5e-3, 4 * n)
    v0 = rng.uniform(-0.02, 0.02, 4 * n)
    keep = energy(model, x0, v0) < 0.5 * 6.988e-4  # barrier of the paper's design, J/kg
    return x0[keep][:n], v0[keep][:n]


def test_accuracy_against_tight_dop853(model: Model) -> None:
    x0, v0 = _inner_starts(model, 8, seed=3)
    tol = 1e-10
    r = integrate_batch(model, x0, v0, 10.0, step_tolerance=tol)
    ref = np.array([y[:, -1] for y in _reference(model, x0, v0, 10.0)])
    assert np.all(r.status == 0)
    # Each accepted step keeps its RMS local error estimate (x in tol, v in tol*sqrt(k)) below
    # 1, so each component's local error is below sqrt(2) tol; on a bounded, non-chaotic orbit
    # they add up at most linearly: |error| <= sqrt(2) n_steps tol, with 2 for the estimate's
    # own error. The reference's error (rtol 1e-12 on |x| <= 3.5e-3) is ~1e-13, negligible.
    assert np.all(np.abs(r.x_final - ref[:, 0]) <= 2 * r.steps * tol)
    # and the step count is what the tolerance asks for, not a fixed step's worth
    assert np.all(r.steps < 400)


def test_same_scheme_as_scipy_dop853(model: Model) -> None:
    # The kernel is scipy's DOP853 (tableau, error norm, controller, initial step); with scipy's
    # tolerances set alike (its smallest rtol, 2.3e-14 * |x| ~ 1e-16 m, far below atol) the
    # step sequences coincide, so the results agree far below the tolerance and the force
    # evaluations (excluding the kernel's dense-output stages, 3 per dense step) match. The
    # kernel caps steps at a quarter of 2 pi/sqrt(k) (sqrt(k) > sqrt(Det) here): so does scipy.
    x0, v0 = _inner_starts(model, 3, seed=5)
    tol = 1e-9
    w = np.sqrt(model.k)

    def fun(t: float, y: np.ndarray) -> list[float]:
        return [y[1], float(force(model, y[0]))]
    r = integrate_batch(model, x0, v0, 5.0, step_tolerance=tol)
    for j in range(x0.size):
        sol = solve_ivp(fun, (0, 5.0), [x0[j], v0[j]], method="DOP853", rtol=2.3e-14,
                        atol=[tol, tol * w], max_step=0.5 * np.pi / w)
        assert abs(sol.y[0, -1] - r.x_final[j]) < 1e-3 * tol
        assert sol.nfev <= r.nfev[j] <= sol.nfev + 3 * r.steps[j]
        assert r.steps[j] == sol.t.size - 1


def test_contact_time_matches_simulate(model: Model) -> None:
    starts = [(4.0e-3, 0.0), (-5.0e-3, 0.05), (3.0e-3, 0.08)]
    r = integrate_batch(model, [s[0] for s in starts], [s[1] for s in starts], 2.0,
                        step_tolerance=1e-11)
    lo, hi = model.domain
    for j, (a, b) in enumerate(starts):
        ev = simulate(model, a, b, 2.0).contact
        assert ev is not None
        assert r.status[j] == 1
        # both locate the touching on a DOP853 dense output; simulate runs at rtol 1e-12, the
        # batch at 1e-11 m per step over a few dozen steps: agreement to 1e-9 s is ~ both errors
        # divided by the speed at contact (> 0.05 m/s)
        assert r.contact_time[j] == pytest.approx(ev.t, abs=1e-9)
        assert r.contact_x[j] == pytest.approx(ev.x, abs=1e-15)
        assert r.t_final[j] == r.contact_time[j]
        assert r.contact_x[j] in (lo + 3e-3, hi - 3e-3)


def test_escape_recorded_at_the_saddle(model: Model) -> None:
    # Starting just inside the right saddle with outward speed: the escape time is where the
    # reference's dense solution crosses the saddle position.
    xs = 3.483941874946652e-3  # right saddle of the paper's design (magfin.dynamics.equilibria)
    r = integrate_batch(model, [3.0e-3], [0.05], 1.0, step_tolerance=1e-12)
    te = np.linspace(0, 0.05, 50001)
    y = _reference(model, np.array([3.0e-3]), np.array([0.05]), 0.05, te)[0]
    cross = np.flatnonzero((y[0, :-1] < xs) & (y[0, 1:] >= xs))[0]
    t_ref = te[cross]
    assert r.escape_time[0] == pytest.approx(t_ref, abs=te[1] - te[0])


def test_undamped_energy_drift_tracks_tolerance(model: Model) -> None:
    x0, v0 = _inner_starts(model, 6, seed=7)
    drifts = [np.max(np.abs(integrate_batch(model, x0, v0, 10.0, step_tolerance=tol).energy_drift))
              for tol in (1e-9, 1e-11)]
    # energy error ~ |v| * |v error| + |F| * |x error| ~ omega * x * (n tol) with x ~ 2.5e-3 m,
    # omega ~ 21 s^-1: a few 1e-8 J/kg at 1e-9, and it must fall with the tolerance (DOP853's
    # error ~ tol^(8/8): 100x smaller tolerance, at least 10x smaller drift)
    assert drifts[0] < 1e-7
    assert drifts[1] < drifts[0] / 10


def test_damped_final_state_and_grid(paper_damped: Model) -> None:
    x0 = np.array([1e-3, -2e-3])
    v0 = np.array([0.0, 0.01])
    te = np.linspace(0, 2.0, 11)
    r = integrate_batch(paper_damped, x0, v0, 2.0, step_tolerance=1e-11, t_grid=te)
    for j, y in enumerate(_reference(paper_damped, x0, v0, 2.0, te)):
        # the dense output is 7th order: at 1e-11 m per step its error is of the same size
        assert np.max(np.abs(r.grid_x[j] - y[0])) < 1e-8
        assert np.max(np.abs(r.grid_v[j] - y[1])) < 1e-8 * np.sqrt(paper_damped.k)


@pytest.fixture(scope="module")
def paper_damped(model: Model) -> Model:
    return model.replace(gamma=5.0)


def test_batch_equals_single_runs(model: Model) -> None:
    x0, v0 = _inner_starts(model, 5, seed=11)
    r = integrate_batch(model, x0, v0, 3.0, step_tolerance=1e-10)
    for j in range(x0.size):
        one = integrate_batch(model, x0[j], v0[j], 3.0, step_tolerance=1e-10)
        # each trajectory has its own steps: batching must change nothing, bit for bit
        assert one.x_final[0] == r.x_final[j]
        assert one.steps[0] == r.steps[j]


def test_numpy_backend_gives_the_same_numbers(model: Model) -> None:
    x0, v0 = _inner_starts(model, 4, seed=13)
    x0 = np.append(x0, 4e-3)  # and a contact
    v0 = np.append(v0, 0.0)
    te = np.linspace(0, 3.0, 7)
    a = integrate_batch(model, x0, v0, 3.0, step_tolerance=1e-10, t_grid=te)
    b = integrate_batch(model, x0, v0, 3.0, step_tolerance=1e-10, t_grid=te, backend="numpy")
    # same step functions; only the force differs in rounding (1/(d^2)^2 against |d|**-4),
    # ~1e-16 relative, which the orbit carries to ~1e-13 m over 3 s at most
    assert a.backend == "numba" and b.backend == "numpy"
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_allclose(b.x_final, a.x_final, rtol=0, atol=1e-13)
    np.testing.assert_allclose(b.grid_x, a.grid_x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(b.contact_time, a.contact_time, rtol=1e-12)
    np.testing.assert_allclose(b.period, a.period, rtol=1e-12)


def test_period_amplitude_small_orbit(model: Model) -> None:
    # A small orbit is the linearised center: period 2 pi / sqrt(Det), Det = 205.86 s^-2
    # (magfin.dynamics.equilibria). Amplitude 1e-5 m shifts the period by ~(x/x_s)^2 ~ 1e-5
    # relative.
    r = integrate_batch(model, 1e-5, 0.0, 10.0, step_tolerance=1e-15)
    assert r.period[0] == pytest.approx(2 * np.pi / np.sqrt(205.86046304197203), rel=1e-4)
    assert r.amplitude[0] == pytest.approx(1e-5, rel=1e-9)


def test_memory_budget_refusal(model: Model) -> None:
    te = np.linspace(0, 1.0, 1001)
    n = 10_000
    assert grid_bytes(n, te.size) == 16 * n * te.size
    with pytest.raises(MagfinError, match="t_grid") as info:
        integrate_batch(model, np.zeros(n), 0.0, 1.0, t_grid=te, memory_budget=1e6)
    assert "memory_budget" in str(info.value)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"tolerance": 0.0}, "tolerance"), ({"backend": "gpu"}, "backend"),
    ({"t_grid": [0.5, 0.2]}, "t_grid"), ({"max_steps": 0}, "max_steps"),
    ({"x0": 8e-3}, "initial position"),
])
def test_bad_arguments(model: Model, kwargs: dict, name: str) -> None:
    args = {"x0": 1e-3, **kwargs}
    with pytest.raises(MagfinError, match=name):
        integrate_batch(model, t_end=1.0, **args)


@pytest.mark.parametrize("alpha", [4.0, 3.5])
def test_bias_and_exponent_compiled_in(model: Model, alpha: float) -> None:
    # An asymmetric, biased, damped model; the reference right-hand side is written from the
    # model's definition (magfin.physics.model docstring), not from force(): bias b adds
    # b/|x - x_l|^alpha + b/|x - x_r|^alpha, i.e. it pushes towards +x.
    b = 4e-10
    m = Model(k=400.0, c=(2.5e-9, 3.2e-9), positions=(-0.010, 0.011), alpha=alpha, gamma=1.5,
              bias=b)
    c = [2.5e-9, 3.2e-9]
    p = [-0.010, 0.011]

    def fun(t: float, y: np.ndarray) -> list[float]:
        x, v = y
        a = -m.k * x - m.gamma * v
        for ci, pi in zip(c, p, strict=True):
            a -= ci * np.sign(x - pi) / abs(x - pi) ** alpha
        a += b / abs(x - p[0]) ** alpha + b / abs(x - p[1]) ** alpha
        return [v, a]
    x0 = np.array([-1.5e-3, 0.5e-3, 2e-3])
    r = integrate_batch(m, x0, 0.0, 3.0, step_tolerance=1e-12)
    for j, xj in enumerate(x0):
        ref = solve_ivp(fun, (0, 3.0), [xj, 0.0], method="DOP853", rtol=1e-12, atol=1e-16)
        if r.status[j] == 0:
            # bound of test_accuracy_against_tight_dop853: 2 n_steps tol
            assert abs(r.x_final[j] - ref.y[0, -1]) <= 2 * r.steps[j] * 1e-12
    assert np.all(r.status == 0)


def test_hundred_thousand_endpoints_bounded_memory(model: Model) -> None:
    # the memory is the summaries', whatever the run's length: 1 s of each orbit (two
    # periods) keeps the test cheap (17 CPU-s at 10 s)
    tracemalloc.start()
    ds = sweep(model, np.linspace(-3.2e-3, 3.2e-3, 100_000), 0.0, 1.0, tolerance=1e-11)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # summaries only: 17 float64 per trajectory in the kernel (13.6 MB) plus the Dataset's
    # copies (~11 MB); the ceiling is 200 MB
    assert peak < 200e6
    assert ds["x_final"].size == 100_000


def test_loose_tolerance_still_sees_every_crossing(model: Model) -> None:
    # At 1e-6 m DOP853 alone would take steps of about half a period; the step cap (a quarter
    # of 2 pi/sqrt(k)) keeps one crossing per step at most. A small orbit from (x0 > 0, v = 0)
    # is nearly harmonic, T = 2 pi/sqrt(Det) = 0.4379 s: it first crosses 0 upward at 3T/4,
    # then every T, so 10 s hold floor((10 - 3T/4)/T) + 1 upward crossings.
    period = 2 * np.pi / np.sqrt(205.86046304197203)
    r = integrate_batch(model, 1e-4, 0.0, 10.0, step_tolerance=1e-6)
    assert r.crossings[0] == int((10.0 - 0.75 * period) / period) + 1
    # amplitude 1e-4 m shifts the period by ~(x/x_saddle)^2 ~ 1e-3 relative
    assert r.period[0] == pytest.approx(period, rel=1e-3)


def test_to_dict_is_plain_json(model: Model) -> None:
    r = integrate_batch(model, [1e-3, 4e-3], 0.0, 0.5, t_grid=[0.0, 0.25])
    d = json.loads(json.dumps(r.to_dict()))
    assert d["contact_time"][0] is None and d["contact_time"][1] == r.contact_time[1]
    assert len(d["grid_x"]) == 2 and len(d["grid_x"][0]) == 2
    assert d["amplitude"][0] == pytest.approx(1e-3, rel=1e-6)


def _answer_cases(model: Model) -> dict[str, tuple[Model, float]]:
    """Designs where a per-step tolerance misleads: the paper's, with drag, lopsided with a
    bias, and one whose starts reach contact (model, contact distance m)."""
    return {"paper": (model, 3e-3),
            "drag": (model.replace(drag=50.0, gamma=0.3), 3e-3),
            "lopsided": (Model(k=model.k, c=(model.c[0], 0.8 * model.c[1]),
                               positions=(-0.010, 0.011), bias=2e-11), 3e-3),
            "contact": (model, 6.8e-3)}  # contact at +-3.2 mm, inside the separatrix


@pytest.mark.parametrize("case", ["paper", "drag", "lopsided", "contact"])
@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_tolerance_bounds_the_answer_error(model: Model, case: str, tol: float) -> None:
    # issue 26: --tolerance 1e-8 was a per-step error: the state after 10 s from -3.2 mm was
    # 2.5e-4 m off. Now every trajectory marked tolerance_met is within tol of a tight
    # reference, over starts spanning the whole bounded range (to 0.999 of the separatrix).
    from magfin.dynamics.equilibria import analyse
    m, contact = _answer_cases(model)[case]
    an = analyse(m)
    assert an.center is not None and an.amplitude_limits is not None
    lo, hi = an.amplitude_limits
    xs = an.center.x + np.linspace(0.999 * lo, 0.999 * hi, 120)
    lo_x, hi_x = m.domain
    xs = xs[(xs > lo_x + contact) & (xs < hi_x - contact)]
    # the contact case starts with 25 mm/s, enough for some orbits to reach +-3.2 mm
    v0 = 0.025 if case == "contact" else 0.0
    r = integrate_batch(m, xs, v0, 10.0, tolerance=tol, contact_distance=contact)
    # the reference: the same scheme at a 1e-16 m step tolerance, itself checked against scipy's
    # DOP853 at its tightest rtol on the three hardest starts (the nearest the separatrix)
    ref = integrate_batch(m, xs, v0, 10.0, step_tolerance=1e-16, contact_distance=contact)
    for j in np.argsort(np.abs(xs - an.center.x))[-3:]:
        if ref.status[j] == 0:
            sol = solve_ivp(lambda t, y: rhs(m, t, y), (0.0, 10.0), [xs[j], v0],
                            method="DOP853", rtol=2.3e-14, atol=1e-18)
            # measured: 1e-10 m at 0.999 of the separatrix; a tenth of the smaller tolerance
            assert ref.x_final[j] == pytest.approx(sol.y[0, -1], abs=1e-9)
    met = r.tolerance_met
    assert met is not None and r.x_final_error is not None and r.v_final_error is not None
    assert np.mean(met) > 0.95  # nearly all meet it; the rest are marked, not wrong
    assert np.all(r.status[met] == ref.status[met])
    err_x = np.abs(r.x_final - ref.x_final)
    err_v = np.abs(r.v_final - ref.v_final) / np.sqrt(m.k)
    assert np.all(err_x[met] <= tol)
    assert np.all(err_v[met] <= tol)
    assert np.all(r.x_final_error[met] <= tol)
    if case == "contact":
        assert np.any(r.status == 1)  # the case does what it says


def test_an_unmeetable_tolerance_is_marked(model: Model) -> None:
    # no refinement allowed, a tolerance the first pair cannot reach near the separatrix
    from magfin.dynamics.equilibria import analyse
    saddle = analyse(model).saddle_right
    assert saddle is not None
    xs = np.array([0.999 * saddle.x, 1e-3])
    r = integrate_batch(model, xs, 0.0, 10.0, tolerance=1e-12, max_refinements=0)
    assert r.tolerance_met is not None and r.x_final_error is not None
    assert not r.tolerance_met[0] and r.x_final_error[0] > 1e-12
    # a step tolerance alone gives no estimate
    s = integrate_batch(model, xs, 0.0, 1.0, step_tolerance=1e-10)
    assert s.tolerance_met is None and "x_final_error" not in s.to_dict()

