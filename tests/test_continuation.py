"""Fixed-point continuation against closed forms, an independent direct solve and bice."""

from __future__ import annotations

import math
import warnings

import mpmath as mp
import numpy as np
import pytest

from magfin.cli.command_bodies import continuation_command
from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.design.families import model_family
from magfin.dynamics.equilibria import fixed_points
from magfin.physics.model import Model, critical_ratio
from magfin.studies.continuation import ContinuationResult, continue_fixed_points


def _fold_by_direct_solve(model: Model) -> tuple[float, float]:
    """Fold of the symmetric alpha = 4 design in the bias b, at 40 digits, from hand-written
    formulas (not magfin's): F = F0 + b g with F0 = -c/(x+x0)^4 + c/(x0-x)^4 - k x and
    g = 1/(x+x0)^4 + 1/(x0-x)^4 for |x| < x0. F = F' = 0 eliminates b = -F0/g and leaves
    h = F0' g - F0 g' = 0, one equation in x."""
    mp.mp.dps = 40
    c, k, x0 = mp.mpf(model.c[1]), mp.mpf(model.k), mp.mpf(model.positions[1])

    def f0(x: mp.mpf) -> mp.mpf:
        return -c / (x + x0) ** 4 + c / (x0 - x) ** 4 - k * x

    def g(x: mp.mpf) -> mp.mpf:
        return 1 / (x + x0) ** 4 + 1 / (x0 - x) ** 4

    def h(u: mp.mpf) -> mp.mpf:
        x = u * x0
        df0 = 4 * c / (x + x0) ** 5 + 4 * c / (x0 - x) ** 5 - k
        dg = -4 / (x + x0) ** 5 + 4 / (x0 - x) ** 5
        return (df0 * g(x) - f0(x) * dg) * x0**9 / c

    x = mp.findroot(h, (mp.mpf("0.01"), mp.mpf("0.9")), solver="anderson") * x0
    return float(-f0(x) / g(x)), float(x)


def test_bias_fold_matches_direct_solve(model: Model) -> None:
    b_star, x_star = _fold_by_direct_solve(model)
    res = continue_fixed_points(model_family(model, "bias"), 0.0, 0.5 * model.c[1], name="bias")
    folds = [b for b in res.bifurcations if b.kind == "fold"]
    assert len(folds) == 1
    # the fold solves the exact F = F' = 0 by Newton; its conditioning is ~eps |F|/F_b, so the
    # issue's 1e-9 is loose (measured: 8e-16)
    assert folds[0].value == pytest.approx(b_star, rel=1e-9)
    assert folds[0].x == pytest.approx(x_star, rel=1e-9)
    assert folds[0].kind == "fold" and abs(folds[0].eigenvalues[0]) < 1e-3
    # the center meets the right saddle: one branch from x = 0 back to the saddle at b = 0; the
    # left saddle runs to the end value
    ends = sorted(br.ends for br in res.branches)
    assert ends == [("from",), ("to",)]
    merged = next(br for br in res.branches if br.ends == ("from",))
    assert merged.points[0].kind == "center" and merged.points[-1].kind == "saddle"
    assert merged.points[-1].x == pytest.approx(fixed_points(model)[2].x, rel=1e-12)


@pytest.mark.parametrize("up", [True, False])
def test_symmetric_pitchfork_at_critical_ratio(model: Model, up: bool) -> None:
    c_star = model.k * critical_ratio(model.positions[1], model.alpha)
    lo, hi = 0.5 * c_star, 1.5 * c_star
    a, b = (lo, hi) if up else (hi, lo)
    res = continue_fixed_points(model_family(model, "c"), a, b, name="c")
    pf = [f for f in res.bifurcations if f.kind == "pitchfork"]
    assert len(pf) == 1 and not [f for f in res.bifurcations if f.kind == "fold"]
    # c/k = x0^5/8 exactly (paper eq. tradeoff); the point solves F_x = F_c = 0 at x = 0
    assert pf[0].value == pytest.approx(c_star, rel=1e-12)
    # x* solves F_c = 0, a central difference whose noise is ~eps^(2/3) = 4e-11 relative
    assert abs(pf[0].x) < 1e-10 * model.positions[1]
    assert pf[0].branches == (0, 1)
    # one branch holds both saddles and passes through the pitchfork (downwards it is found by
    # branch switching there, before the end value's saddles are probed)
    (sb,) = [br for br in res.branches if br.points[0].x != 0]
    assert sb.points[0].kind == sb.points[-1].kind == "saddle"
    assert any(p.value == pf[0].value and p.x == pf[0].x for p in sb.points)
    # downwards, branch switching finds the saddles; at c = c*/2 they are the quartic's roots
    # u = x^2 of k (u - x0^2)^4 = 8 c x0 (u + x0^2) (numpy's companion matrix, independent)
    saddle_ends = sorted(p.x for br in res.branches for p in (br.points[0], br.points[-1])
                         if p.kind == "saddle" and p.value == pytest.approx(lo, rel=1e-15))
    x0 = model.positions[1]
    quartic = model.k * np.poly1d([1.0, -x0**2]) ** 4 - np.poly1d([8 * lo * x0, 8 * lo * x0**3])
    u = [r.real for r in quartic.r if abs(r.imag) < 1e-12 * x0**2 and 0 < r.real < x0**2]
    assert saddle_ends == pytest.approx([-math.sqrt(u[0]), math.sqrt(u[0])], rel=1e-10)


def test_gamma_to_zero_is_a_degenerate_hopf_at_each_center(model: Model) -> None:
    res = continue_fixed_points(model_family(model, "gamma"), 5.0, 0.0, name="gamma")
    hopf = [b for b in res.bifurcations if b.kind == "hopf"]
    assert len(hopf) == 1 and hopf[0].degenerate and hopf[0].value == 0.0
    # eigenvalues +-i sqrt(Det), Det = k - 8 c/x0^5 (paper eq. Det) at the origin
    w = math.sqrt(model.k - 8 * model.c[0] / model.positions[1] ** 5)
    assert sorted(e.imag for e in hopf[0].eigenvalues) == pytest.approx([-w, w], rel=1e-12)
    assert all(br.ends == ("to",) for br in res.branches) and len(res.branches) == 3


def test_undamped_bias_branch_reports_no_hopf(model: Model) -> None:
    # gamma = 0 all along: the center is neutral everywhere, not a Hopf point anywhere
    res = continue_fixed_points(model_family(model, "bias"), 0.0, 0.2 * model.c[1])
    assert not res.bifurcations


def test_asymmetric_c2_fold_is_where_f_and_fx_vanish(model: Model) -> None:
    res = continue_fixed_points(model_family(model, "c2"), model.c[1], 3 * model.c[1])
    (fold,) = [b for b in res.bifurcations if b.kind == "fold"]
    m = model.replace(c=(model.c[0], fold.value))
    # just below the fold two fixed points lie near x*, just above none: a sign change of the
    # fixed-point count is the independent check of where the fold is
    near = [p for p in fixed_points(m.replace(c=(m.c[0], fold.value * (1 - 1e-9))))
            if abs(p.x - fold.x) < 1e-4]
    far = [p for p in fixed_points(m.replace(c=(m.c[0], fold.value * (1 + 1e-9))))
           if abs(p.x - fold.x) < 1e-4]
    assert (len(near), len(far)) == (2, 0)


def test_to_dict_shape(model: Model, paper: Design) -> None:
    d = continuation_command(paper, "bias", 0.0, 0.5 * model.c[1])
    assert set(d) >= {"branches", "bifurcations"}
    p = d["branches"][0]["points"][0]
    assert set(p) == {"value", "x", "kind", "eigenvalues"}
    assert set(d["bifurcations"][0]) >= {"kind", "value", "x"}
    assert d["bifurcations"][0]["kind"] in ("fold", "pitchfork", "hopf", "transcritical")


@pytest.mark.parametrize("name", ["bias", "c", "c1", "c2", "k", "x0", "x1", "x2", "gamma",
                                  "alpha"])
def test_each_family_moves_its_constant(model: Model, name: str) -> None:
    v = {"x0": 0.0125, "x1": -0.0125, "x2": 0.0125}.get(name, 7.0)
    m = model_family(model, name)(v)
    c1, c2 = model.c
    x1, x2 = model.positions
    want = {"bias": (m.bias, v), "c": (m.c, (v, v)), "c1": (m.c, (v, c2)), "c2": (m.c, (c1, v)),
            "k": (m.k, v), "x0": (m.positions, (-v, v)), "x1": (m.positions, (v, x2)),
            "x2": (m.positions, (x1, v)), "gamma": (m.gamma, v), "alpha": (m.alpha, v)}[name]
    assert want[0] == want[1]


def test_bad_input(model: Model) -> None:
    with pytest.raises(MagfinError, match="param"):
        model_family(model, "mass")
    with pytest.raises(MagfinError, match="to"):
        continue_fixed_points(model_family(model, "k"), 400.0, 400.0)
    with pytest.raises(MagfinError, match="k"):
        continue_fixed_points(model_family(model, "k"), -1.0, 400.0)


def test_k_branch_stops_at_the_parameter_limit(model: Model) -> None:
    # k -> 0 is refused by the model: the branches end there ("limit") or at a pitchfork turn
    res: ContinuationResult = continue_fixed_points(model_family(model, "k"), model.k, -10.0)
    assert any("limit" in br.ends for br in res.branches)
    assert all(p.value > 0 for br in res.branches for p in br.points)


def test_bias_fold_matches_bice(model: Model) -> None:
    # bice (a maintained continuation package) traces the same branch with its own
    # pseudo-arclength stepper at a fixed step in the scaled unknowns u = x/x0, mu = b/c; the
    # fold is the vertex of the quartic through its five points around max(mu). That fit's
    # error is O(ds^3) (measured 4.8e-10 at ds = 2e-3, 6.4e-11 at ds = 1e-3), so 1e-9 holds.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from bice import Equation, Problem
    from magfin.physics.model import force_derivative

    x0, c, k = model.positions[1], model.c[1], model.k

    class Fin(Equation):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__()
            self.u = np.zeros(1)
            self.mu = 0.0

        def rhs(self, u: np.ndarray) -> np.ndarray:
            return np.atleast_1d(force_derivative(model.replace(bias=self.mu * c), x0 * u)
                                 / (k * x0))

        def jacobian(self, u: np.ndarray) -> np.ndarray:
            return np.atleast_2d(force_derivative(model.replace(bias=self.mu * c), x0 * u, 1)
                                 / k)

    class Pb(Problem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__()
            self.fin = Fin()
            self.add_equation(self.fin)
            self.continuation_parameter = (self.fin, "mu")

    pb = Pb()
    pb.settings.neigs = 0
    pb.settings.use_sparse_matrices = False
    pb.continuation_stepper.ds = 1e-3
    pb.continuation_stepper.adapt_stepsize = False
    pb.continuation_stepper.convergence_tolerance = 1e-13
    us, mus = [], []
    for _ in range(2000):
        pb.continuation_step()
        us.append(float(pb.fin.u[0]))
        mus.append(float(pb.fin.mu))
        if len(mus) > 3 and mus[-1] < mus[-3]:
            break
    j = int(np.argmax(mus))
    s = (np.array(us[j - 2:j + 3]) - us[j]) / 1e-3
    poly = np.polynomial.Polynomial.fit(s, mus[j - 2:j + 3], 4, domain=[-1, 1], window=[-1, 1])
    crit = poly.deriv().roots()
    s_star = float(np.real(crit[np.argmin(np.abs(crit))]))
    mu_bice = float(poly(s_star))
    res = continue_fixed_points(model_family(model, "bias"), 0.0, 0.5 * c)
    (fold,) = res.bifurcations
    assert fold.value / c == pytest.approx(mu_bice, rel=1e-9)


def test_branches_born_inside_the_range_are_found(model: Model) -> None:
    # downwards from a bias past the fold only the left saddle exists at the start value: the
    # center and right saddle are born in the fold, seeded from the end value's fixed points
    b_star = _fold_by_direct_solve(model)[0]
    res = continue_fixed_points(model_family(model, "bias"), 1.4 * b_star, 0.0)
    assert len(fixed_points(model.replace(bias=1.4 * b_star))) == 1
    (fold,) = res.bifurcations
    assert fold.value == pytest.approx(b_star, rel=1e-9)
    # the left saddle runs through; the pair (seeded at an interior probe) is one branch whose
    # two ends both reach b = 0, at the center and at the right saddle
    assert sorted(br.ends for br in res.branches) == [("to",), ("to", "to")]
    pair = next(br for br in res.branches if br.ends == ("to", "to"))
    assert sorted(p.kind for p in (pair.points[0], pair.points[-1])) == ["center", "saddle"]


def test_transcritical_where_a_fixed_point_stays_put(model: Model) -> None:
    # Unequal gaps (x = -10, +12 mm) and c_i = c_i0 + p a_i with a1 f1(x*) + a2 f2(x*) = 0,
    # f_i(x) = -sign(x - x_i)/|x - x_i|^4: the center x* of p = 0 is a fixed point for every p,
    # and F_x(x*) = F0'(x*) + p H'(x*) vanishes at p* = -F0'(x*)/H'(x*), where another branch
    # crosses it (no symmetry: a transcritical point). Formulas written out here, not magfin's.
    m0 = model.replace(positions=(-0.01, 0.012))
    (c1, c2), (x1, x2), k = m0.c, m0.positions, m0.k
    xs = next(p.x for p in fixed_points(m0) if p.kind == "center")

    def f(x: float, xi: float) -> float:
        return -math.copysign(1.0, x - xi) / abs(x - xi) ** 4

    a1 = c1
    a2 = -a1 * f(xs, x1) / f(xs, x2)
    p_star = -(4 * c1 / abs(xs - x1) ** 5 + 4 * c2 / abs(xs - x2) ** 5 - k) / (
        4 * a1 / abs(xs - x1) ** 5 + 4 * a2 / abs(xs - x2) ** 5)
    res = continue_fixed_points(lambda p: m0.replace(c=(c1 + p * a1, c2 + p * a2)), 0.0,
                                2 * p_star)
    (tc,) = [b for b in res.bifurcations if b.kind == "transcritical"]
    # F_x analytic, F_p a central difference (noise 4e-11): measured 9e-13
    assert tc.value == pytest.approx(p_star, rel=1e-9)
    assert tc.x == pytest.approx(xs, rel=1e-9)
    assert len(tc.branches) == 2


def test_corrector_estimate_lands_where_the_strict_test_does(model: Model) -> None:
    # the corrector that stops on its estimate of the next Newton step against the one that
    # waits for a step <= tol: the same point of the branch to the tolerance (1e-12 scaled),
    # in no more residual evaluations
    from magfin.core.arclength import correct
    from magfin.studies.scaled_family import ScaledFamily

    def fam(b: float) -> Model:
        return model.replace(bias=b)

    lo, hi = model.domain
    half = 0.5 * (hi - lo)
    sc = ScaledFamily(fam, 0.0, 0.1 * model.c[0], half, model.k * half)
    # predictions off the center's branch (x ~ 0) by up to 0.02 of the half gap
    for xi, pi in ((0.02, 0.3), (-0.01, 0.7), (0.005, 0.5)):
        z = np.array([xi, pi])
        t = np.array([0.28, 0.96])
        fast = correct(sc.residual, z, t, float(t @ z))
        strict = correct(sc.residual, z, t, float(t @ z), ahead=False)
        assert np.max(np.abs(fast[0] - strict[0])) <= 1e-12
        assert fast[2] < strict[2]  # one evaluation saved
