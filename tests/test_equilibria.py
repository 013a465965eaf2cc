"""Fixed points and stability against the paper's closed forms and independent scans."""

from __future__ import annotations

import math
from decimal import Decimal, getcontext

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from magfin.dynamics.equilibria import (
    analyse,
    branches,
    classify,
    fixed_points,
    fppoly3,
    search_domain,
    travel_limits,
)
from magfin.physics.model import Model, critical_ratio, force, force_derivative
from magfin.physics.symmetric import symmetric_model


def test_paper_fixed_points(model: Model) -> None:
    pts = fixed_points(model)
    assert [p.kind for p in pts] == ["saddle", "center", "saddle"]
    assert pts[1].x == 0.0
    assert pts[1].det == pytest.approx(model.k - 8 * model.c[0] / 0.01**5, rel=1e-13)
    assert pts[2].x == pytest.approx(3.48e-3, abs=5e-6)  # README: saddles at +-3.48 mm
    assert pts[0].x == pytest.approx(-pts[2].x, rel=1e-14)


def test_symmetric_roots_are_fppoly3_roots(model: Model) -> None:
    # nonzero roots of fppoly3 solve 8 c x0 (u + x0^2) = k (u - x0^2)^4 in u = x^2; numpy's
    # companion-matrix roots of that quartic are an independent route
    c, k, x0 = model.c[0], model.k, 0.01
    quartic = k * np.poly1d([1.0, -x0**2]) ** 4 - np.poly1d([8 * c * x0, 8 * c * x0**3])
    u = np.array([r.real for r in quartic.r if abs(r.imag) < 1e-12 * x0**2 and 0 < r.real < x0**2])
    assert len(u) == 1
    xs = fixed_points(model)[2].x
    assert xs == pytest.approx(np.sqrt(u[0]), rel=1e-10)  # quartic roots are well conditioned
    assert abs(fppoly3(model, np.array([xs]))[0]) < 1e-12 * k * x0**9


def _saddle_exact(c: float, k: float, x0: float) -> float:
    """Positive saddle of the symmetric alpha = 4 design in 50-digit decimals (Newton on u)."""
    getcontext().prec = 50
    C, K, X = Decimal(c), Decimal(k), Decimal(x0)
    u = Decimal(0)
    for _ in range(200):
        g = K * (u - X * X) ** 4 - 8 * C * X * (u + X * X)
        dg = 4 * K * (u - X * X) ** 3 - 8 * C * X
        step = g / dg
        u -= step
        if abs(step) < Decimal(10) ** -45 * X * X:
            break
    return float(u.sqrt())


@pytest.mark.parametrize("delta", [1e-3, 1e-6, 1e-9])
def test_near_critical_roots_resolved(delta: float) -> None:
    # c/k = (1 - delta) x0^5/8: saddles at ~ x0 sqrt(delta/5). The saddle's relative sensitivity to
    # the working precision's rounding: F's terms are ~x0/(4 x_s) times k x_s at the saddle
    # x_s ~ x0 sqrt(delta/5) and F' there is ~2 delta k, so the root moves by ~eps x0/(8 delta)
    # of x_s: relative ~ eps / delta^1.5 (with the constants, < 0.3 eps/delta^1.5). magfin
    # polishes in the platform's long double (eps 1.1e-19 on x86-64, plain double 2.2e-16 on
    # others), so the bound is 4 eps_ld / delta^1.5 + 4 eps: true on both.
    x0, k = 0.01, 439.3
    c = (1 - delta) * x0**5 / 8 * k
    pts = fixed_points(symmetric_model(c, k, x0))
    assert [p.kind for p in pts] == ["saddle", "center", "saddle"]
    assert [p.multiplicity for p in pts] == [1, 1, 1]
    exact = _saddle_exact(c, k, x0)
    eps, eps_ld = float(np.finfo(float).eps), float(np.finfo(np.longdouble).eps)
    rel = 4 * eps_ld / delta**1.5 + 4 * eps
    assert pts[2].x == pytest.approx(exact, rel=rel)
    assert pts[0].x == pytest.approx(-exact, rel=rel)


@pytest.mark.parametrize("rel_c", [0.0, 1e-15, -1e-15, 3e-15])
@pytest.mark.parametrize("rel_k", [0.0, 1e-15, -1e-15])
def test_pitchfork_is_one_triple_root(rel_c: float, rel_k: float) -> None:
    # At c/k = x0^5/8 exactly, F = 40 c x^3/x0^7 + O(x^5): one triple root at 0 (Taylor
    # expansion of c/(x0 - x)^4 - c/(x0 + x)^4 by hand). Perturbing c or k by 1e-15 moves the
    # linear coefficient by ~1e-15 k, which splits the root by ~x0 sqrt(1e-15/5) = 1.4e-10 m
    # with lobes of F some 1e-15 of its terms: far below the finder's stated resolution
    # (ROOT_NOISE = 64 eps = 1.4e-14), so it stays one fixed point of multiplicity 3.
    x0, k = 0.01, 439.3
    c = critical_ratio(x0) * k * (1 + rel_c)
    pts = fixed_points(symmetric_model(c, k * (1 + rel_k), x0))
    assert len(pts) == 1
    (p,) = pts
    assert p.multiplicity == 3 and p.kind == "degenerate"
    # the symmetric point: F'' vanishes at 0 by symmetry, and the resolution of a triple root
    # is (eps x0^3 ...)^(1/3), ~5e-8 m in double precision
    assert abs(p.x) < 1e-7
    assert p.to_dict()["multiplicity"] == 3


def _fold_design(xf: float) -> Model:
    """A lopsided design tuned by hand to a fold (double root) at ``xf`` (m).

    Magnets c = (3.3e-9, 2.2e-9) at (-11 mm, +9 mm); F = F' = 0 at xf is linear in (k, bias):
    with g_i(x) = sign(x_i - x)/|x - x_i|^4 (the dipole law, sign towards magnet i), the bias b
    enters as -b g_l + b g_r, so  k xf - b (g_r - g_l) = sum c_i g_i  and
    k - b (g_r' - g_l') = sum c_i g_i'  with g_i' = 4/|x - x_i|^5.
    """
    c = np.array([3.3e-9, 2.2e-9])
    pos = np.array([-0.011, 0.009])
    d = xf - pos
    g = np.sign(-d) / np.abs(d) ** 4
    gp = 4 / np.abs(d) ** 5
    a = np.array([[xf, -(g[1] - g[0])], [1.0, -(gp[1] - gp[0])]])
    k, b = np.linalg.solve(a, [c @ g, c @ gp])
    return Model(k=float(k), c=tuple(c), positions=tuple(pos), bias=float(b))


@pytest.mark.parametrize("rel_k", [0.0, 1e-15, -1e-15])
def test_fold_of_lopsided_design_is_one_double_root(rel_k: float) -> None:
    xf = 1e-3  # k = 289.5 s^-2, b = -3.0e-10: a physical design (k > 0)
    m = _fold_design(xf)
    assert abs(float(force(m, xf))) < 1e-12 * m.k * xf  # the hand solution is a root
    assert abs(float(force_derivative(m, xf, 1))) < 1e-10 * m.k  # ... and a double one
    m = m.replace(k=m.k * (1 + rel_k))
    near = [p for p in fixed_points(m) if abs(p.x - xf) < 1e-4]
    assert len(near) == 1
    assert near[0].multiplicity == 2 and near[0].kind == "degenerate"
    # a double root's position is resolved to ~sqrt(eps) of the length scale: 1e-8 x 10 mm
    assert near[0].x == pytest.approx(xf, abs=1e-9)
    # every other fixed point of the design is simple
    assert all(p.multiplicity == 1 for p in fixed_points(m) if abs(p.x - xf) >= 1e-4)


def test_roots_merge_at_critical_ratio() -> None:
    x0, k = 0.01, 439.3
    below = fixed_points(symmetric_model(0.999 * critical_ratio(x0) * k, k, x0))
    above = fixed_points(symmetric_model(1.001 * critical_ratio(x0) * k, k, x0))
    assert len(below) == 3 and below[2].x < 1e-3
    assert len(above) == 1 and above[0].kind == "saddle" and above[0].x == 0.0
    spread = [fixed_points(symmetric_model((1 - d) * critical_ratio(x0) * k, k, x0))[2].x
              for d in (1e-2, 1e-4, 1e-6)]
    # saddle ~ x0 sqrt(delta/5): each factor 100 in delta is a factor 10 in position
    np.testing.assert_allclose(np.array(spread[:-1]) / np.array(spread[1:]), 10.0, rtol=2e-2)


def test_eigenvalues_match_finite_difference_jacobian() -> None:
    m = Model(k=439.3, c=(3.3e-9, 2.6e-9), positions=(-0.011, 0.009), gamma=3.0, bias=2e-10)
    for p in fixed_points(m):
        h = 1e-8
        dfdx = (force(m, p.x + h) - force(m, p.x - h)) / (2 * h)
        jac = np.array([[0.0, 1.0], [dfdx, -m.gamma]])
        ev = np.sort_complex(np.linalg.eigvals(jac))
        np.testing.assert_allclose(np.sort_complex(np.array(p.eigenvalues)), ev, rtol=1e-6,
                                   atol=1e-6)


def test_classification() -> None:
    assert classify(0.0, 5.0) == "center"
    assert classify(-1.0, 5.0) == "stable focus"
    assert classify(-10.0, 5.0) == "stable node"
    assert classify(1.0, 5.0) == "unstable focus"
    assert classify(10.0, 5.0) == "unstable node"
    assert classify(0.0, -5.0) == "saddle"
    assert classify(0.0, 0.0) == "degenerate"


def test_damping_changes_kinds_not_positions(model: Model) -> None:
    damped = model.replace(gamma=20.96)
    a, b = fixed_points(model), fixed_points(damped)
    assert [p.x for p in a] == [p.x for p in b]
    assert b[1].kind == "stable focus"  # gamma^2 = 439 < 4 Det(0) = 823


def test_no_center_is_reported_not_refused() -> None:
    an = analyse(symmetric_model(2e-11 * 439.3, 439.3, 0.01))
    assert an.center is None and len(an.points) == 1 and an.points[0].kind == "saddle"


def test_barrier_is_potential_difference(model: Model) -> None:
    from magfin.physics.energetics import potential
    an = analyse(model)
    assert an.barrier == pytest.approx(float(potential(model, an.saddle_right.x)), rel=1e-12)
    assert an.max_amplitude == pytest.approx(an.saddle_right.x, rel=1e-14)


def test_repulsive_magnets_single_center() -> None:
    # repelling magnets only stiffen the fin: one center, no saddle
    pts = fixed_points(Model(k=439.3, c=(-2.9e-9, -2.9e-9), positions=(-0.01, 0.01)))
    assert [p.kind for p in pts] == ["center"]


def test_bias_branch_annihilates(model: Model) -> None:
    bs = np.linspace(0, 3e-9, 61)
    br = branches([model.replace(bias=b) for b in bs], bs)
    assert br.centers[0] == 0.0 and np.all(np.diff(br.centers[np.isfinite(br.centers)]) > 0)
    assert br.annihilation is not None and 0 < br.annihilation <= 3e-9


def _sign_change_roots(m: Model, n: int = 200_001) -> int:
    lo, hi = search_domain(m)
    s = np.cos(np.linspace(np.pi, 0, n))
    x = lo + (hi - lo) * (s + 1) / 2
    s = np.sign(force(m, x))
    s = s[s != 0]  # a node exactly on a root (x = 0 by symmetry): one flip across it, not two
    return int(np.count_nonzero(s[:-1] != s[1:]))


designs = st.builds(
    lambda c1, c2, x1, x2, alpha, k, b: Model(k=k, c=(c1, c2), positions=(-x1, x2), alpha=alpha,
                                              bias=b),
    st.floats(-5e-9, 8e-9), st.floats(-5e-9, 8e-9), st.floats(5e-3, 2e-2), st.floats(5e-3, 2e-2),
    st.floats(1.5, 6.0), st.floats(50.0, 2000.0), st.floats(-1e-9, 1e-9))


@settings(max_examples=60, deadline=None)
@given(designs)
# found by a random run: magnets at 1e-126 (the spring alone), where Brent's extrapolation
# divides by an underflowed denominator; a numpy-scalar rtol made that a RuntimeWarning
@example(Model(k=50.0, c=(1.686695439778188e-126, 1.686695439778188e-126),
               positions=(-0.02, 0.0078125), alpha=2.0, bias=0.0))
def test_random_designs_force_balance_and_nothing_missed(m: Model) -> None:
    pts = fixed_points(m)
    lo, hi = m.domain
    for p in pts:
        assert lo < p.x < hi
        # |F(x*)| at rounding level: of its largest term (sum of magnitudes) and of the slope
        # times one ulp of x* (a root exact to within rounding of x itself); safety factor 64
        scale = m.k * abs(p.x) + sum(abs(ci) / abs(p.x - xi) ** m.alpha
                                     for ci, xi in zip(m.effective_c, m.positions, strict=True))
        scale += abs(float(force_derivative(m, p.x, 1))) * max(abs(p.x), abs(lo), abs(hi))
        assert abs(float(force(m, p.x))) <= 64 * np.finfo(float).eps * scale
    # a dense independent scan (200,001 Chebyshev nodes) finds no sign change that was missed;
    # tangent roots have no sign change, so the scan is a lower bound
    assert len([p for p in pts if p.kind != "degenerate"]) >= _sign_change_roots(m)
    nondeg = [p for p in pts if p.kind != "degenerate"]
    assert len(nondeg) == _sign_change_roots(m) or any(
        abs(float(force_derivative(m, p.x, 1))) < 1e-6 * m.k for p in pts)


def test_travel_limits_of_a_lopsided_design_reach_contact_by_simulation() -> None:
    # Magnets at -8 and +11 mm (saddles at -3.73 and +6.95 mm): the left contact point for
    # d = 5 mm, at -3 mm, lies inside the well, so the safe orbit's energy is V(-3 mm). Check:
    # released at rest at the positive limit, the conservative orbit's far turning point found by
    # simulation (DOP853, rtol 1e-12) is the contact point itself.
    from magfin.dynamics.simulate import simulate
    m = Model(k=800.0, c=(1.0e-9, 1.5e-9), positions=(-0.008, 0.011))
    tl = travel_limits(m, 5e-3)
    assert tl is not None and tl.limited_by == "contact"
    center = analyse(m).center
    assert center is not None
    assert tl.limits[0] == pytest.approx(-0.003 - center.x, abs=1e-15)
    tr = simulate(m, center.x + tl.limits[1], 0.0, 2 * math.pi / math.sqrt(center.det),
                  contact_distance=2e-3)
    # the orbit's far turning point is the contact point, to the integrator's 1e-12
    assert float(np.min(tr.x)) == pytest.approx(-0.003, abs=1e-8)
    # and with the magnets far enough the separatrix binds again
    assert travel_limits(m, 1e-4).limited_by == "separatrix"  # type: ignore[union-attr]
