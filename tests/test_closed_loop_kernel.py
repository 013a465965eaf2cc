"""The compiled closed loop (magfin.integrate.closed_loop) against scipy's, law by law.

The kernel is scipy's DOP853 (same tableau, initial step, error norm, step-size controller, dense
output and contact events) with the laws compiled, so the second method here is the scipy path of
``run_control(kernel=False)``: ``solve_ivp`` on ``closed_loop_rhs(..., scalar=True)``, each law's
``scalar_law()`` (or its ``output``/``state_derivative``). Every law runs on the paper's design
(damped), on examples/pet_fin.toml (water: damping and quadratic drag) and on a lopsided design
(the right magnet moved out, with a bias: the center off 0, the orbit asymmetric).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate._ivp import dop853_coefficients

from magfin.control.controllers import CONTROLLER_NAMES, build_controller
from magfin.control.feedforward import Feedforward
from magfin.control.loop import internal_scales, kernel_law, run_control
from magfin.control.pid import PID, PIDGains
from magfin.control.reference import PAPER_STARTS, Reference, natural_reference
from magfin.design import Design
from magfin.design.files import load_design, paper_design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.simulate import IntegrationError
from magfin.integrate import closed_loop, closed_loop_kernel
from magfin.integrate.closed_loop_law_kernels import law_output
from magfin.integrate.closed_loop_laws import acceleration_pack
from magfin.physics.contact import contact_positions
from magfin.studies.controller_comparison import compare_controllers

PET = Path(__file__).resolve().parents[1] / "examples" / "pet_fin.toml"

# Agreement of two DOP853 runs at rtol 1e-10, per unit of each state's scale (A, A omega, the
# internal states' scales: the absolute tolerances over rtol). Both take the same steps with the
# same arithmetic but for its order (numpy's dot against the kernel's loops): while their step
# sequences agree they differ by rounding amplified over the run (measured 1e-14 to 5e-14). A
# step whose error norm is within rounding of 1 can be accepted by one and rejected by the
# other; from there the two are different valid solutions, each within its global error of
# the truth: at most ~1,000 steps x rtol = 1e-7 of the scale, amplified by the loop (the fold of
# the bias start, the energy law's saturation). Measured worst: 1.5e-7 (bias-start on
# pet_fin, its v); 1e-6 leaves room for the amplification on another machine's rounding.
STATE_TOL = 1e-6


def _lopsided() -> Design:
    """The paper's design with its right magnet at 11.5 mm instead of 10 and a bias current: the
    center at -0.36 mm, the saddles at -3.28 and +2.27 mm from it."""
    return paper_design().override(x2=0.0115, damping_ratio=0.1, bias=2e-10)


DESIGNS = {"paper": lambda: paper_design().override(damping_ratio=0.2),
           "pet_fin": lambda: load_design(PET), "lopsided": _lopsided}


@pytest.fixture(scope="module", params=list(DESIGNS))
def plant(request: pytest.FixtureRequest) -> tuple[str, Design, Any, Any, float]:
    design = DESIGNS[request.param]()
    model = design.model()
    an = analyse(model.replace(gamma=0.0))
    amplitude = min(2e-3, 0.6 * an.amplitude_limits[1])
    return request.param, design, model, an, amplitude


def _states(run: Any) -> np.ndarray:
    return np.vstack([run.x, run.v, run.states])


def test_nodes_are_scipys() -> None:
    # the laws depend on time: each stage at t + c_s h, with scipy's nodes
    assert np.array_equal(closed_loop_kernel.C, dop853_coefficients.C)


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_every_law_runs_as_on_the_scipy_path(plant: tuple[str, Design, Any, Any, float],
                                             name: str) -> None:
    label, design, model, an, amplitude = plant
    xc = an.center.x
    x0 = xc if name == "bias-start" else xc + 0.5 * amplitude
    ref = natural_reference(model, amplitude, x0, 0.0, contact_distance=design.contact,
                            analysis=an)
    ctl, _ = build_controller(name, model, ref, analysis=an)
    assert kernel_law(model, ctl) is not None
    # the bias start needs its 8-period ramp; 4 periods are ~1,000 steps of the others
    periods, last = (10.0, 1) if name == "bias-start" else (4.0, 2)
    kw: dict[str, Any] = dict(mass=design.mass, periods=periods, last_periods=last,
                              contact_distance=design.contact)
    fast = run_control(model, ctl, ref, x0, **kw)
    slow = run_control(model, ctl, ref, x0, kernel=False, **kw)
    assert not fast.events and not slow.events
    np.testing.assert_array_equal(fast.t, slow.t)
    scale = np.concatenate([[amplitude, amplitude * ref.omega],
                            internal_scales(ctl, amplitude, ref.omega)])[:, None]
    worst = np.max(np.abs(_states(fast) - _states(slow)) / scale)
    assert worst <= STATE_TOL, (label, name, worst)
    # the control force at the samples, a function of them: its gains times the states'
    # difference (kp A, kd A omega, rate E_s ... of the peak force times STATE_TOL): 1e-5 of
    # the peak
    peak = np.max(np.abs(slow.F_c))
    assert np.max(np.abs(fast.F_c - slow.F_c)) <= 1e-5 * peak, (label, name)


def _law_states(name: str, ctl: Any, rng: np.random.Generator) -> list[np.ndarray]:
    n = ctl.n_states
    if name == "afo":
        return [np.array([rng.uniform(-4, 4), rng.uniform(5, 30), rng.uniform(-5, 5)])]
    if name == "bias-start":  # before, during and after the release
        return [np.array([s]) for s in (0.0, 0.4, 1.0)]
    return [rng.normal(0, 1e-3, n)]


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_law_output_is_the_laws_output(plant: tuple[str, Design, Any, Any, float],
                                       name: str) -> None:
    # the compiled law at states across the run's range (both signs of v, the energy law's
    # saturation, the bias start's trigger and latch) against the law's vectorised output and
    # state derivative: the same formula in the same order, so to a few ulp (1e-12 relative to
    # the law's size at that state)
    _, design, model, an, amplitude = plant
    xc = an.center.x
    ref = natural_reference(model, amplitude, xc + amplitude, 0.0,
                            contact_distance=design.contact, analysis=an)
    ctl, _ = build_controller(name, model, ref, analysis=an)
    law = ctl.kernel_law()
    rng = np.random.default_rng(7)
    for _ in range(40):
        t = rng.uniform(0.0, 4.0 * ref.period)
        x = xc + rng.uniform(-1.2, 1.2) * amplitude
        v = rng.uniform(-1.5, 1.5) * amplitude * ref.omega
        for z in _law_states(name, ctl, rng):
            dz = np.zeros(ctl.n_states)
            u = law_output(law.code, law.params, t, x, v, z, dz)
            want_u = float(ctl.output(t, x, v, z))
            want_dz = np.asarray(ctl.state_derivative(t, x, v, z), dtype=float).ravel()
            size = max(abs(want_u), 1e-3 * amplitude * ref.omega**2)
            assert abs(u - want_u) <= 1e-12 * size, (name, t, x, v, z)
            np.testing.assert_allclose(dz, want_dz, rtol=1e-12, atol=1e-15 * np.max(
                np.abs(want_dz), initial=1.0))


def test_a_run_into_a_magnet_stops_at_the_same_contact() -> None:
    # a PID tracking a reference that swings beyond both contact positions: the fin touches a
    # magnet; both runs stop there, on the same side. The event time is the dense output's
    # crossing, located to ~1e-15 of the step (the kernel's Newton, scipy's brentq at 4 eps);
    # the steps before agree to the state tolerance above, whose 1e-6 A in x at the contact
    # speed v ~ A omega moves the crossing by 1e-6/omega, the bound (measured: 3e-17 s).
    design = paper_design().override(damping_ratio=0.1)
    model = design.model()
    left, right = contact_positions(model, design.contact)
    omega = 2 * math.pi * 2.0
    ref = Reference(amplitude=1.5 * right, omega=omega, phase=0.0, center=0.0)
    ctl = PID(PIDGains(300.0, 0.0, 150.0), ref)
    kw: dict[str, Any] = dict(mass=design.mass, periods=3.0, last_periods=1,
                              contact_distance=design.contact)
    fast = run_control(model, ctl, ref, 0.5 * right, **kw)
    slow = run_control(model, ctl, ref, 0.5 * right, kernel=False, **kw)
    assert len(fast.events) == len(slow.events) == 1
    ef, es = fast.events[0], slow.events[0]
    assert ef.kind == es.kind == "contact"
    side = left if ef.x < 0 else right
    assert ef.x == pytest.approx(side, abs=1e-12 * right)  # on the contact position
    assert es.x == pytest.approx(side, abs=1e-12 * right)
    assert abs(ef.t - es.t) <= 1e-6 / omega
    assert ef.t < 3.0 * ref.period  # it did end early
    np.testing.assert_array_equal(fast.t, slow.t)  # the same samples up to the contact
    assert np.max(np.abs(fast.x - slow.x)) <= STATE_TOL * ref.amplitude


@dataclasses.dataclass(frozen=True)
class _Wrapped:
    """A controller without ``kernel_law``: the PID's law through its ``output``."""

    inner: PID
    n_states: int = 1

    def initial_state(self, x0: float, v0: float) -> np.ndarray:
        return self.inner.initial_state(x0, v0)

    def output(self, t: Any, x: Any, v: Any, z: np.ndarray) -> Any:
        return self.inner.output(t, x, v, z)

    def state_derivative(self, t: Any, x: Any, v: Any, z: np.ndarray) -> np.ndarray:
        return self.inner.state_derivative(t, x, v, z)

    def to_dict(self) -> dict[str, Any]:
        return self.inner.to_dict()


def test_what_the_kernel_cannot_take_goes_through_scipy() -> None:
    # the exact cylinder law (a force law the kernel does not model), a controller that does
    # not encode its law, and a feedforward whose model is the exact law: kernel_law is None and
    # run_control's result is the scipy path's, bit for bit (the same computation)
    design = paper_design().override(damping_ratio=0.1)
    model = design.model()
    exact = paper_design().override(damping_ratio=0.1, force_law="exact").model()
    an = analyse(model.replace(gamma=0.0))
    ref = natural_reference(model, 2e-3, 1e-3, 0.0, contact_distance=design.contact,
                            analysis=an)
    pid = PID(PIDGains(300.0, 0.0, 150.0), ref)
    assert kernel_law(model, pid) is not None
    cases = [(exact, pid), (model, _Wrapped(pid)), (model, Feedforward(exact, ref))]
    for plant_model, ctl in cases:
        assert kernel_law(plant_model, ctl) is None
        kw: dict[str, Any] = dict(mass=design.mass, periods=3.0, last_periods=1,
                                  contact_distance=design.contact)
        a = run_control(plant_model, ctl, ref, 1e-3, **kw)
        b = run_control(plant_model, ctl, ref, 1e-3, kernel=False, **kw)
        np.testing.assert_array_equal(_states(a), _states(b))
        assert a.nfev == b.nfev


def test_the_step_budget_holds_on_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    # MAGFIN_MAX_STEPS bounds the kernel's run as it bounds solve_ivp's: the same error
    design = paper_design()
    model = design.model()
    ref = natural_reference(model, 2e-3, 2e-3, 0.0, contact_distance=design.contact)
    ctl = PID(PIDGains(300.0, 0.0, 150.0), ref)
    monkeypatch.setenv("MAGFIN_MAX_STEPS", "50")
    for kernel in (True, False):
        with pytest.raises(IntegrationError, match="MAGFIN_MAX_STEPS"):
            run_control(model, ctl, ref, 2e-3, mass=design.mass, kernel=kernel)


def test_the_comparison_tables_numbers_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    # compare_controllers (what controller_table runs) on the paper's design at Q = 0 and 0.5,
    # shortened to 3 periods, with the kernel and with scipy for every run. Each metric is a
    # peak, RMS or mean over samples that agree to STATE_TOL of their scale, so it agrees to
    # ~STATE_TOL of its row's scale of that quantity (the peak force, the peak current, the
    # turns, A, the peak force times A for a work, I^2 R for a power): 1e-5 of it. Relative to
    # the figure itself that would fail for the figures that are zero but for the integration
    # error (the steady force of the undamped orbit the energy law holds, ~1e-9 of its peak:
    # 2.2e-12 against 5.8e-12 N), which the floor covers.
    design = paper_design()
    amplitude = 2e-3
    kw: dict[str, Any] = dict(periods=3.0, last_periods=3)
    fast = compare_controllers(design, amplitude, (0.0, 0.5), PAPER_STARTS, CONTROLLER_NAMES,
                               **kw)
    import magfin.control.loop as loop

    monkeypatch.setattr(loop, "kernel_law", lambda model, controller: None)
    slow = compare_controllers(design, amplitude, (0.0, 0.5), PAPER_STARTS, CONTROLLER_NAMES,
                               **kw)
    assert len(fast.rows) == len(slow.rows) == 2 * len(CONTROLLER_NAMES)
    compared = 0
    for rf, rs in zip(fast.summary(), slow.summary(), strict=True):
        assert rf["controller"] == rs["controller"]
        assert rf["damping_ratio"] == rs["damping_ratio"]
        force, current, turns = rs["max_force"], rs["peak_current"], rs["turns_safe"]
        scale = {"max_force": force, "max_force_steady": force, "rms_force_steady": force,
                 "peak_current": current, "rms_current_steady": current,
                 "turns_safe": turns, "turns_steady": turns, "resistance": rs["resistance"],
                 "work_per_cycle": 4 * force * amplitude,
                 "electrical_power_mean": current**2 * rs["resistance"],
                 "max_error_steady": amplitude, "amplitude_error": 1.0, "efficiency": 1.0,
                 "settling_time": rs["settling_time"] or 1.0}
        for key, size in scale.items():
            a, b = rf[key], rs[key]
            if b is None or (isinstance(b, float) and math.isnan(b)):
                assert a is None or math.isnan(a), (rs["controller"], key)
                continue
            assert abs(a - b) <= 1e-5 * size, (rs["controller"], rs["damping_ratio"], key, a, b)
            compared += 1
    assert compared > 10 * len(fast.rows)


def test_warm_compiles_the_one_signature() -> None:
    # warm() runs the kernel once with the argument types of every run; the cache then serves
    # it (CPU seconds, > 0)
    assert closed_loop.warm() >= 0.0
    assert len(closed_loop_kernel.solve.signatures) == 1


@pytest.mark.parametrize("name", list(DESIGNS))
def test_acceleration_jacobian_is_the_models(name: str) -> None:
    # the forced shooting's variational equations: the pack's analytic da/dx, da/dv against
    # the model's plain-float jacobian (same formula, another code) and central differences
    # of the pack's own a(x, v) (step 1e-6 of the well: truncation ~1e-12 relative)
    from magfin.integrate.closed_loop_law_kernels import acceleration, acceleration_jacobian
    from magfin.physics.scalar_rhs import scalar_acceleration_jacobian

    m = DESIGNS[name]().model()
    p = np.array(acceleration_pack(m), dtype=np.float64)
    ref = scalar_acceleration_jacobian(m)
    lo, hi = m.domain
    h = 1e-6 * (hi - lo)
    for x in np.linspace(lo, hi, 9)[1:-1] + 1e-4 * (hi - lo):
        for v in (-0.3, 0.0, 0.2):
            ax, av = acceleration_jacobian(p, 0, float(x), v)
            _, rx, rv = ref(float(x), v)
            assert (ax, av) == pytest.approx((rx, rv), rel=1e-12, abs=1e-12 * abs(m.k))
            fx = (acceleration(p, 0, x + h, v) - acceleration(p, 0, x - h, v)) / (2 * h)
            # a is quadratic in v away from v = 0 (exact differences there); at v = 0 the
            # kink of |v| v leaves drag dv; rounding 4 eps |a| / (2 dv)
            dv = 1e-3
            fv = (acceleration(p, 0, x, v + dv) - acceleration(p, 0, x, v - dv)) / (2 * dv)
            rounding = 4e-16 * abs(acceleration(p, 0, x, v)) / dv
            assert ax == pytest.approx(fx, rel=1e-6, abs=1e-6 * abs(m.k))
            assert av == pytest.approx(fv, abs=m.drag * dv + rounding + 1e-12)
