"""The contract: every integrator integrates the one equation of motion,
``magfin.physics.model.rhs``.

Each integrator runs on models that carry every term of :data:`magfin.physics.model.MODEL_TERMS` in
some combination (quadratic drag, linear damping, bias, a non-power force law, a third magnet) and
is compared with ``model.rhs`` integrated by scipy's DOP853 at tight tolerances — a second code
path that shares nothing with the integrators but the right-hand side itself. A term added to
``Model`` and to ``rhs`` but not to an integrator shows here as a disagreement (the drag, before it
reached the batch kernel, the sweep and the forced response, moved the paper's fin in water 1.8
mm).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from magfin.control import DEFAULT_GAINS, PID, Reference, natural_reference, run_control
from magfin.control.driven import run_driven
from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.forced import HONOURS as FORCED_HONOURS
from magfin.dynamics.forced import Drive, periodic_orbit
from magfin.dynamics.free_orbits import HONOURS as ORBIT_HONOURS
from magfin.dynamics.free_orbits import free_orbits
from magfin.dynamics.simulate import simulate
from magfin.hardware.electrics import CoilCircuit
from magfin.integrate.batch import HONOURS as BATCH_HONOURS
from magfin.integrate.batch import integrate_batch
from magfin.physics.energetics import energy
from magfin.physics.model import MODEL_TERMS, Model, rhs
from magfin.studies.schedulers import scheduler_client
from magfin.studies.sweep import sweep

T_END = 0.4  # s: about one period of the paper's fin (2.28 Hz), a few of the stiffer ones


def _models(paper: Design) -> dict[str, Model]:
    base = paper.model()
    c = base.c[0]
    return {
        # the fin in water's terms on the paper's constants: drag that halves A in a few periods
        "drag+damping+bias": base.replace(gamma=1.5, drag=300.0, bias=1e-11),
        # the exact coaxial-cylinder law (not a power law: the numpy backend), with drag
        "exact law+drag": paper.override(force_law="exact").model().replace(drag=300.0),
        # three magnets, lopsided, with bias and drag
        "three magnets": Model(k=base.k, c=(c, 0.8 * c, 0.3 * c), positions=(-0.010, 0.011, 0.020),
                               gamma=0.5, drag=200.0, bias=5e-12),
    }


@pytest.fixture(scope="module")
def models(paper: Design) -> dict[str, Model]:
    return _models(paper)


def _reference(model: Model, y0: list[float], t_end: float,
               u: Callable[[float], float] | None = None) -> np.ndarray:
    """(x, v) at t_end of ``rhs`` integrated by scipy (rtol 1e-12, atol 1e-15 m)."""
    def fun(t: float, y: np.ndarray) -> np.ndarray:
        return rhs(model, t, y, 0.0 if u is None else u(t))
    sol = solve_ivp(fun, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-15)
    assert sol.status == 0
    return np.asarray(sol.y[:, -1])


def test_every_model_carries_what_it_says(models: dict[str, Model]) -> None:
    # the models cover every term of the equation of motion between them
    covered = set().union(*(m.terms_present for m in models.values()))
    assert covered == MODEL_TERMS
    for m in models.values():
        an = analyse(m.conservative())
        assert an.center is not None  # each has a well to move in


X0 = (1.2e-3, -2.0e-3)


@pytest.mark.parametrize("name", ["drag+damping+bias", "exact law+drag", "three magnets"])
def test_simulate_is_rhs(models: dict[str, Model], name: str) -> None:
    m = models[name]
    for x0 in X0:
        tr = simulate(m, x0, 0.0, T_END)
        ref = _reference(m, [x0, 0.0], T_END)
        # both at rtol 1e-12 over ~1 period: 1e-10 m is 100x their tolerance on 2 mm
        assert tr.x[-1] == pytest.approx(ref[0], abs=1e-10)
        assert tr.v[-1] == pytest.approx(ref[1], abs=1e-10 * math.sqrt(m.k))


@pytest.mark.parametrize("name", ["drag+damping+bias", "exact law+drag", "three magnets"])
def test_a_free_run_is_rhs(models: dict[str, Model], name: str, on_module: None,
                           monkeypatch: pytest.MonkeyPatch) -> None:
    # simulate() without an escape watch: the power-law models run on the compiled closed loop
    # (the law FREE), the exact law on scipy; each against rhs with every term on
    from magfin.integrate import closed_loop

    compiled: list[int] = []
    original = closed_loop.integrate_closed_loop

    def spy(*args: Any, **kwargs: Any) -> Any:
        compiled.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(closed_loop, "integrate_closed_loop", spy)
    m = models[name]
    for x0 in X0:
        tr = simulate(m, x0, 0.0, T_END, detect_escape=False)
        ref = _reference(m, [x0, 0.0], T_END)
        # as test_simulate_is_rhs: 1e-10 m is 100x the tolerance on 2 mm
        assert tr.x[-1] == pytest.approx(ref[0], abs=1e-10)
        assert tr.v[-1] == pytest.approx(ref[1], abs=1e-10 * math.sqrt(m.k))
    assert len(compiled) == (0 if name == "exact law+drag" else len(X0))


@pytest.mark.parametrize("name", ["drag+damping+bias", "exact law+drag", "three magnets"])
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_batch_kernel_is_rhs(models: dict[str, Model], name: str, backend: str) -> None:
    m = models[name]
    if backend == "numba" and not m.is_power_law:
        with pytest.raises(MagfinError, match="backend"):
            integrate_batch(m, np.array(X0), 0.0, T_END, backend=backend)
        return
    r = integrate_batch(m, np.array(X0), 0.0, T_END, tolerance=1e-12, backend=backend)
    for j, x0 in enumerate(X0):
        ref = _reference(m, [x0, 0.0], T_END)
        # the kernel's per-step absolute error 1e-12 m over a few hundred steps: 1e-9 m bounds it
        assert r.x_final[j] == pytest.approx(ref[0], abs=1e-9)
        assert r.v_final[j] == pytest.approx(ref[1], abs=1e-9 * math.sqrt(m.k))


def test_periodic_batch_runs_are_rhs(models: dict[str, Model]) -> None:
    # the conservative path (magfin.integrate.periodic_runs: two periods, then the remainder of
    # t_end modulo the period) with every term it takes on: three lopsided magnets and a bias
    m = models["three magnets"].replace(gamma=0.0, drag=0.0)
    r = integrate_batch(m, np.array(X0), 0.0, 3.0, tolerance=1e-9)
    full = integrate_batch(m, np.array(X0), 0.0, 3.0, tolerance=1e-9, periodic=False)
    assert np.sum(r.steps) < 0.5 * np.sum(full.steps)  # the periodic path was taken
    for j, x0 in enumerate(X0):
        ref = _reference(m, [x0, 0.0], 3.0)
        # the answer's tolerance 1e-9 m (the reference's own error ~1e-12 m over 3 s)
        assert r.x_final[j] == pytest.approx(ref[0], abs=1e-9)
        assert r.v_final[j] == pytest.approx(ref[1], abs=1e-9 * math.sqrt(m.k))


@pytest.mark.parametrize("scheduler", ["local", "processes"])
def test_sweep_is_rhs(models: dict[str, Model], scheduler: str) -> None:
    m = models["drag+damping+bias"]
    with scheduler_client(scheduler) as client:
        ds = sweep(m, np.array(X0), 0.0, T_END, tolerance=1e-12, client=client)
    xs = ds["x_final"].values.ravel()
    for j, x0 in enumerate(X0):
        assert xs[j] == pytest.approx(_reference(m, [x0, 0.0], T_END)[0], abs=1e-9)


@pytest.mark.parametrize("name", ["drag+damping+bias", "exact law+drag", "three magnets"])
def test_forced_orbit_is_periodic_under_rhs(models: dict[str, Model], name: str) -> None:
    m = models[name]
    an = analyse(m)
    assert an.center is not None
    f = 0.8 * math.sqrt(an.center.det) / (2 * math.pi)  # below resonance: a unique orbit
    drive = Drive(amplitude=0.3 * an.center.det * 1e-3)  # ~0.3 mm static deflection
    orb = periodic_orbit(m, drive, f)
    w = 2 * math.pi * f
    end = _reference(m, [orb.x0, orb.v0], 2 * math.pi / w,
                     lambda t: drive.amplitude * math.cos(w * t))
    # shooting converges to 1e-10 of the orbit's scale and integrates at rtol 1e-10 or tighter
    assert end[0] == pytest.approx(orb.x0, abs=1e-8 * orb.amplitude)
    assert end[1] == pytest.approx(orb.v0, abs=1e-8 * orb.amplitude * w)


def test_forced_response_takes_drag_as_damping(models: dict[str, Model]) -> None:
    m = models["drag+damping+bias"].replace(gamma=0.0)  # drag alone damps
    an = analyse(m)
    assert an.center is not None
    f = 0.8 * math.sqrt(an.center.det) / (2 * math.pi)
    orb = periodic_orbit(m, Drive(amplitude=0.3 * an.center.det * 1e-3), f)
    assert orb.stable and orb.amplitude > 0
    with pytest.raises(MagfinError, match="damping > 0"):
        periodic_orbit(m.replace(drag=0.0), Drive(amplitude=1e-3), f)


@pytest.mark.parametrize("name", ["drag+damping+bias", "exact law+drag", "three magnets"])
def test_free_orbits_are_periodic_under_the_conservative_rhs(models: dict[str, Model],
                                                             name: str) -> None:
    m = models[name]
    fo = free_orbits(m, 0.5e-3, 1.5e-3)
    cons = m.conservative()
    center = analyse(cons).center
    assert center is not None
    pairs = list(zip(fo.amplitude, fo.period, strict=True))
    for amp, period in pairs[:: max(1, len(pairs) // 3)]:
        end = _reference(cons, [center.x + amp, 0.0], period)
        # released at rest, back at rest after one period: 1e-8 of the amplitude (continuation
        # tolerance 1e-10 and scipy's 1e-12, with margin)
        assert end[0] == pytest.approx(center.x + amp, abs=1e-8 * amp)
        assert abs(end[1]) < 1e-8 * amp * 2 * math.pi / period


def _pid(m: Model, paper: Design) -> tuple[PID, Reference]:
    # 1.5 mm: inside every model's well (the three-magnet design's saddle is 2.45 mm from its
    # center on the near side)
    ref = natural_reference(m.conservative(), 1.5e-3, 1.5e-3, 0.0, contact_distance=paper.contact)
    return PID(reference=ref, gains=DEFAULT_GAINS), ref


def _energy(m: Model, paper: Design) -> tuple[Any, Reference]:
    from magfin.control.energy import EnergyPump

    _, ref = _pid(m, paper)
    e = float(energy(m.conservative(), ref.center + ref.amplitude, 0.0))
    return EnergyPump(m, target_energy=e, energy_scale=e, rate=50.0, max_accel=0.5), ref


def _bias_start(m: Model, paper: Design) -> tuple[Any, Reference]:
    from magfin.control.biasstart import BiasStart

    hold, ref = _energy(m, paper)
    return BiasStart(m, bias=2e-12, ramp_time=0.3 * ref.period, release_time=0.2 * ref.period,
                     hold=hold), ref


@pytest.mark.parametrize("law_of", [_pid, _energy, _bias_start], ids=["pid", "energy",
                                                                     "bias-start"])
@pytest.mark.parametrize("name", ["drag+damping+bias", "three magnets"])
def test_run_control_is_rhs(models: dict[str, Model], paper: Design, name: str,
                            law_of: Callable[[Model, Design], tuple[Any, Reference]]) -> None:
    """The closed loop (each law's plain-float scalar_law on the plant's scalar acceleration)
    against the vectorised law's output through rhs, every term on."""
    m = models[name]
    law, ref = law_of(m, paper)
    run = run_control(m, law, ref, 1e-3, mass=paper.mass, t_end=1.5 * ref.period,
                      last_periods=1, rtol=1e-11)

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        x, v, z = y[0], y[1], y[2:]
        u = float(law.output(t, x, v, z))
        return np.concatenate([rhs(m, t, y[:2], u), law.state_derivative(t, x, v, z)])
    y0 = np.concatenate([[1e-3, 0.0], law.initial_state(1e-3, 0.0)])
    sol = solve_ivp(fun, (0.0, float(run.t[-1])), y0, method="DOP853", rtol=1e-12, atol=1e-15)
    # the loop at rtol 1e-11 against 1e-12: 1e-9 m on millimetres
    assert run.x[-1] == pytest.approx(sol.y[0, -1], abs=1e-9)


def test_run_driven_is_rhs(models: dict[str, Model], paper: Design) -> None:
    m = models["drag+damping+bias"]
    law, ref = _pid(m, paper)
    circuit = CoilCircuit.from_pair(paper.coil_pair(
        paper.coil.replace(current_limit=1.0, supply_voltage=1000.0)))
    run = run_driven(m, law, ref, circuit, 1e-3, mass=paper.mass, t_end=1.5 * ref.period,
                     last_periods=1, rtol=1e-10, samples_per_period=4000)
    # the coil's force per unit mass (m s^-2) is what the plant felt: replay it as u(t) through
    # rhs (the current lags the command by the ~0.1 ms electrical time constant, so u is the
    # run's own F_c(t), sampled every 0.12 ms)
    t, fc = run.run.t, run.run.F_c

    # replayed sample interval by sample interval, u linear inside each (smooth there)
    y = np.array([1e-3, 0.0])
    xs = [y[0]]
    for a, b, fa, fb in zip(t[:-1], t[1:], fc[:-1], fc[1:], strict=True):
        def fun(tt: float, yy: np.ndarray, a: float = a, b: float = b, fa: float = fa,
                fb: float = fb) -> np.ndarray:
            return rhs(m, tt, yy, fa + (fb - fa) * (tt - a) / (b - a))
        sol = solve_ivp(fun, (a, b), y, method="DOP853", rtol=1e-11, atol=1e-14)
        y = sol.y[:, -1]
        xs.append(y[0])
    # F_c sampled at 400 per period and interpolated linearly: the replay's error is the
    # interpolation's, ~ (dt^2/8) |F_c''| integrated twice: 1e-6 m is 0.07 % of A
    assert np.max(np.abs(np.array(xs) - run.run.x)) < 1e-6


@pytest.mark.parametrize("honours", [BATCH_HONOURS, FORCED_HONOURS, ORBIT_HONOURS])
def test_integrators_honour_every_term(honours: frozenset[str]) -> None:
    # a term added to MODEL_TERMS and not to an integrator fails here, and the integrator refuses
    # a model with it (Model.require) instead of dropping it
    assert honours == MODEL_TERMS


def test_require_refuses_a_term_not_honoured(models: dict[str, Model]) -> None:
    m = models["drag+damping+bias"]
    with pytest.raises(MagfinError, match="drag"):
        m.require("an integrator without drag", MODEL_TERMS - {"drag"})
    m.require("everything", MODEL_TERMS)  # honours all: no refusal
