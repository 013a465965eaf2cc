"""The simulator: energy conservation, small-amplitude period, contact and escape events."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magfin.core.errors import MagfinError
from magfin.dynamics.simulate import simulate
from magfin.physics.model import Model, determinant


def test_energy_drift_undamped_20s(model: Model) -> None:
    # issue 2: relative drift <= 1e-9 over 20 s for the paper's design (DOP853, rtol 1e-12)
    run = simulate(model, 3e-3, 0.0, 20.0)
    drift = np.max(np.abs(run.energy - run.energy[0])) / abs(run.energy[0])
    assert drift <= 1e-9
    assert run.event is None


def _period_from_crossings(t: np.ndarray, v: np.ndarray) -> float:
    # downward zero crossings of v (turning points at max x), linearly refined
    i = np.nonzero((v[:-1] > 0) & (v[1:] <= 0))[0]
    tc = t[i] - v[i] * (t[i + 1] - t[i]) / (v[i + 1] - v[i])
    return float(np.mean(np.diff(tc)))


def test_small_amplitude_period(model: Model) -> None:
    # T -> 2 pi/sqrt(Det(0)) as A -> 0; at A = 10 um the amplitude correction is ~(A/x_s)^2 ~ 1e-5
    # relative (Lindstedt), and linear refinement on 4000 samples/period errs by < 1e-6
    w0 = np.sqrt(float(determinant(model, 0.0)))
    run = simulate(model, 1e-5, 0.0, 10 * 2 * np.pi / w0, n_samples=40001)
    assert _period_from_crossings(run.t, run.v) == pytest.approx(2 * np.pi / w0, rel=2e-5)
    assert w0 / (2 * np.pi) == pytest.approx(2.28, abs=0.005)  # paper README: 2.28 Hz


def test_damped_energy_decays(model: Model) -> None:
    run = simulate(model.replace(gamma=2.0), 3e-3, 0.0, 5.0)
    assert np.all(np.diff(run.energy) <= 1e-15)  # dE/dt = -gamma v^2 <= 0


def test_escape_then_contact(model: Model) -> None:
    # released just beyond the saddle (3.484 mm) the fin falls onto the right magnet: the run stops
    # at the contact distance (3 mm from the magnet at 10 mm, i.e. x = 7 mm) without NaN
    run = simulate(model, 3.6e-3, 0.0, 5.0, contact_distance=3e-3)
    assert [e.kind for e in run.events] == ["contact"]  # starts outside the well: no crossing
    assert run.contact is not None and run.contact.x == pytest.approx(7e-3, abs=1e-12)
    assert np.all(np.isfinite(run.x)) and run.t[-1] == pytest.approx(run.contact.t)
    kicked = simulate(model, 0.0, 0.05, 5.0)  # kinetic energy 1.25e-3 J/kg > barrier 7e-4
    assert [e.kind for e in kicked.events] == ["escape", "contact"]
    assert kicked.events[0].x == pytest.approx(3.4839e-3, rel=1e-4)


def test_symmetry_of_trajectories(model: Model) -> None:
    a = simulate(model, 2e-3, 0.0, 2.0, n_samples=501)
    b = simulate(model, -2e-3, 0.0, 2.0, n_samples=501)
    np.testing.assert_allclose(a.x, -b.x, atol=1e-12)  # tolerance: 1e-12 rtol on 2 mm amplitude


@pytest.mark.parametrize(("kw", "param"), [({"x0": 0.0101}, "initial_position"),
                                           ({"x0": 0.008}, "initial_position"),
                                           ({"x0": float("nan")}, "initial_position"),
                                           ({"t_end": 0.0}, "t_end"),
                                           ({"t_end": -1.0}, "t_end")])
def test_bad_runs(model: Model, kw: dict[str, float], param: str) -> None:
    args = {"x0": 1e-3, "t_end": 1.0, **kw}
    with pytest.raises(MagfinError) as info:
        simulate(model, args["x0"], 0.0, args["t_end"])
    assert info.value.parameter == param


def test_step_budget_ends_a_run_with_an_error(model: Model,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    from magfin.control import run_pid
    from magfin.dynamics.simulate import IntegrationError

    # 10 s take several hundred steps at rtol 1e-12: a budget of 100 stops the run early
    monkeypatch.setenv("MAGFIN_MAX_STEPS", "100")
    with pytest.raises(IntegrationError, match="MAGFIN_MAX_STEPS") as info:
        simulate(model, 2e-3, 0.0, 10.0)
    assert "of 10 s" in str(info.value.value)
    with pytest.raises(IntegrationError, match="MAGFIN_MAX_STEPS"):
        run_pid(model, 2e-3, 2e-3, mass=1e-3)
    monkeypatch.setenv("MAGFIN_MAX_STEPS", "1e5")
    assert simulate(model, 2e-3, 0.0, 10.0).t[-1] == 10.0


def _designs() -> dict[str, Model]:
    from dataclasses import replace

    from magfin.design.files import load_design, paper_design

    root = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"
    paper = paper_design()
    outer = tuple(replace(m, position=2 * m.position, polarity=-1) for m in paper.magnets)
    return {
        "paper": paper.model(),
        "pet_fin in water (drag)": load_design(root / "pet_fin.toml").model(),
        "lopsided, biased, damped": paper.override(x2=0.0115, damping_ratio=0.1,
                                                   bias=2e-10).model(),
        "four magnets, two repelling": paper.replace(magnets=paper.magnets + outer).model(),
    }


@pytest.mark.parametrize("name", list(_designs()))
@pytest.mark.parametrize("case", ["inside", "near the separatrix", "into contact"])
def test_the_compiled_free_run_is_scipys(name: str, case: str, on_module: None) -> None:
    """A run without forcing goes through the compiled DOP853 (the law FREE); with a forcing
    that is zero it goes through scipy's solve_ivp: the same method, tableau and step control,
    so the two differ by rounding and an occasional different step. At rtol 1e-12 over 2 s
    (tens of periods) each is within ~1e-12 of the amplitude per period of the truth: 1e-10 of
    the gap bounds their difference (measured: ~3e-14 m). Released at rest halfway to the
    nearer of the saddle and the contact, at 0.95 of the way, and thrown from the center with
    four times the energy to reach the right contact, the drag's loss added (the contact's time
    and state agree too)."""
    from magfin.dynamics.equilibria import analyse
    from magfin.dynamics.simulate import DEFAULT_CONTACT
    from magfin.physics.contact import contact_positions
    from magfin.physics.energetics import potential

    model = _designs()[name]
    an = analyse(model)
    assert an.center is not None
    xc = an.center.x
    right = contact_positions(model, DEFAULT_CONTACT)[1]
    edge = min(an.saddle_right.x, right) if an.saddle_right is not None else right
    # the highest potential between the center and the right contact: what a throw must clear
    rise = float(np.max(potential(model, np.linspace(xc, right, 4001))) - potential(model, xc))
    x0, v0 = {"inside": (xc + 0.5 * (edge - xc), 0.0),
              "near the separatrix": (xc + 0.95 * (edge - xc), 0.0),
              # the quadratic drag takes exp(-2 drag s) of the kinetic energy over a distance s
              "into contact": (xc, 2 * math.sqrt(2 * rise) * math.exp(model.drag * (right - xc)))
              }[case]
    fast = simulate(model, x0, v0, 2.0, detect_escape=False)
    slow = simulate(model, x0, v0, 2.0, detect_escape=False, forcing=lambda t, x, v: 0.0)
    gap = model.domain[1] - model.domain[0]
    assert [e.kind for e in fast.events] == [e.kind for e in slow.events]
    assert fast.x.size == slow.x.size
    assert np.max(np.abs(fast.x - slow.x)) < 1e-10 * gap
    assert np.max(np.abs(fast.v - slow.v)) < 1e-8 * np.max(np.abs(slow.v))
    for a, b in zip(fast.events, slow.events, strict=True):
        assert a.t == pytest.approx(b.t, rel=1e-9) and a.x == pytest.approx(b.x, abs=1e-10 * gap)
    if case != "near the separatrix":  # from there a lopsided well spills over its lower side
        assert (fast.contact is not None) == (case == "into contact")


@pytest.mark.parametrize("t_eval", [[0.0, 0.2, 0.1], [-0.1, 0.5], [0.0, float("nan")], [],
                                    [[0.0, 0.1]]])
def test_output_times_out_of_order_are_refused(model: Model, t_eval: list[float]) -> None:
    # the compiled free run and scipy's alike need increasing times from 0: one clear error
    with pytest.raises(MagfinError) as info:
        simulate(model, 1e-3, 0.0, 1.0, t_eval=t_eval)
    assert info.value.parameter == "t_eval"
