"""Data of Figs. 2 and 5 against independent conditions (saddle-node equations, symmetry)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import fsolve

from magfin.design import Design
from magfin.paper.figures import FIGURES, write_figure
from magfin.physics.model import Model, critical_ratio, force, force_derivative
from magfin.studies.branches import fig5_data
from magfin.studies.portraits import fig2_data


def test_fig2_panels(model: Model) -> None:
    d = fig2_data(model, n=81)
    kinds = [[p.kind for p in panel.fixed] for panel in d.panels]
    assert kinds == [["saddle", "center", "saddle"], ["degenerate"], ["saddle"]]
    below = d.panels[0]
    assert below.relative == pytest.approx(model.c[0] / model.k / (0.01**5 / 8), rel=1e-14)
    # the separatrix energy is the saddles' potential (barrier above V(0) = 0)
    assert below.separatrix == pytest.approx(below.fixed[0].energy, rel=1e-12)


def test_fig5_annihilation_is_a_saddle_node(model: Model) -> None:
    d = fig5_data(model, n=21)
    c = d.c
    (p, x), = [a for a in d.delta_c.annihilation if a[0] > 0]

    def eqs(z: np.ndarray) -> list[float]:
        dd, xx = z
        m = model.replace(c=(c * (1 - dd / 2), c * (1 + dd / 2)))
        return [float(force(m, xx)) / (model.k * 1e-3), float(force_derivative(m, xx, 1))
                / model.k]

    # independent: solve F = F' = 0 for (Delta c/c, x) with fsolve from a rough start
    sol = fsolve(eqs, [0.7, 1.5e-3], xtol=1e-13)
    # the continuation locates the fold by Newton on the same, regular system (its Jacobian
    # [[F_x, F_p], [F_xx, F_xp]] is not singular at a simple fold), so both coordinates agree to
    # the solvers' tolerances; 1e-9 relative is the issue's requirement on the parameter
    assert p == pytest.approx(sol[0], rel=1e-9)
    assert x == pytest.approx(sol[1], rel=1e-9)
    # Delta c is antisymmetric: the negative annihilation mirrors the positive one
    assert sorted(a[0] for a in d.delta_c.annihilation) == pytest.approx([-p, p], rel=1e-15)
    # a bias b moves c1 down and c2 up by b, i.e. Delta c = 2 b (a second continuation, in
    # another family, that must land on the same fold)
    assert d.bias.annihilation[0][0] == pytest.approx(p / 2, rel=1e-9)
    assert d.bias.annihilation[0][1] == pytest.approx(x, rel=1e-9)


def test_fig5_center_moves_towards_stronger_magnet(model: Model) -> None:
    d = fig5_data(model, n=21)
    s = d.delta_c
    # the middle sample is Delta c = 0 up to the rounding of p0 + dp/2 (1e-16 of the span)
    zero = int(np.argmin(np.abs(s.values)))
    assert abs(float(s.values[zero])) <= 1e-12 * float(np.ptp(s.values))
    ok = np.isfinite(s.centers) & (np.arange(len(s.values)) != zero)
    assert np.all(np.sign(s.centers[ok]) == np.sign(s.values[ok]))
    # there the center is the origin, up to brentq's 1e-16 m
    assert abs(float(s.centers[zero])) <= 1e-15
    np.testing.assert_allclose(s.centers[ok], -s.centers[ok][::-1], atol=1e-15)


@pytest.mark.parametrize("name", ["fig2", "fig5"])
def test_figures_write(name: str, tmp_path, paper, model: Model) -> None:  # type: ignore[no-untyped-def]
    paths = write_figure(FIGURES[name](paper), tmp_path, name)
    assert [p.suffix for p in paths] == [".png", ".svg"] and all(p.stat().st_size > 10_000
                                                                  for p in paths)


def test_fig2_critical_for_another_alpha(model: Model) -> None:
    # alpha = 3: the magnets scaled together lose the center at the symmetric critical ratio
    # x0^(alpha+1)/(2 alpha) = 1e-8/6 (the general eq. (7)); the bisection runs to 1e-12 in the
    # scale, so 1e-9 leaves room for the fixed-point classification near the fold
    m3 = model.replace(alpha=3.0, c=(1.78e-7, 1.78e-7))
    d = fig2_data(m3, n=41)
    assert not d.paper_form
    assert d.critical == pytest.approx(critical_ratio(0.01, 3.0), rel=1e-9)
    assert [p.kind for p in d.panels[2].fixed] == ["saddle"]


def test_fig5_folds_on_their_own_for_a_lopsided_design(model: Model) -> None:
    lop = model.replace(positions=(-0.01, 0.012))
    d = fig5_data(lop, n=21)
    (p, x), = d.delta_c.annihilation
    c = d.c

    def eqs(z: np.ndarray) -> list[float]:
        dd, xx = z
        m = lop.replace(c=(c * (1 - dd / 2), c * (1 + dd / 2)))
        return [float(force(m, xx)) / (lop.k * 1e-3), float(force_derivative(m, xx, 1))
                / lop.k]

    # the negative fold solved independently (F = F' = 0); it is not the mirror of a positive
    # one: towards +Delta c the center survives until c1 = 0, where the sweep stops
    sol = fsolve(eqs, [-0.6, -1.8e-3], xtol=1e-13)
    assert p == pytest.approx(sol[0], rel=1e-9) and x == pytest.approx(sol[1], rel=1e-9)
    assert d.delta_c.stops_at_limit == (False, True) and d.delta_c.values[-1] <= 2.0
    folds = d.to_dict()["folds"]
    assert folds[0] == {"sweep": "delta_c", "value": p, "x": x}
    assert [f["sweep"] for f in folds] == ["delta_c"]  # no bias fold before b/c = 1


def test_fig5_branches_are_the_fixed_points(model: Model) -> None:
    # every drawn point solves F = 0 of its model (a residual test independent of how the
    # branches were traced), and the centre has F' < 0, the saddles F' > 0, except at the fold
    # where they are one point; 1e-12 of the force scale k x0 is the brentq sampling's tolerance
    d = fig5_data(model, n=21)
    c = d.c
    s = d.delta_c
    fold_values = {p for p, _ in s.annihilation}
    for v, xc, xl, xr in zip(s.values, s.centers, s.saddles_left, s.saddles_right, strict=True):
        m = model.replace(c=(c * (1 - v / 2), c * (1 + v / 2)))
        for x, sign in ((xc, -1.0), (xl, 1.0), (xr, 1.0)):
            if np.isnan(x):
                continue
            assert abs(float(force(m, x))) <= 1e-12 * model.k * 0.01
            if v not in fold_values:
                assert np.sign(float(force_derivative(m, x, 1))) == sign
    # past the fold only the far saddle is left
    beyond = s.values > max(fold_values)
    assert np.all(np.isnan(s.centers[beyond])) and np.all(np.isfinite(s.saddles_left[beyond]))


def test_fig2_under_the_exact_law_moves_the_magnet_strength(paper: Design) -> None:
    # issue 30: the exact law does not use the dipole constants, so scaling them drew one
    # portrait three times. Scaling every magnet's force crosses the pitchfork; at the critical
    # strength F'(0) = 0 exactly (symmetric design), one triple fixed point. Independent check
    # of the critical scale: the exact law's own stiffness at 0 by a central difference.
    m = paper.override(force_law="exact").model()
    d = fig2_data(m, n=41)
    assert d.varied == "magnet strength" and not d.paper_form
    kinds = [[p.kind for p in panel.fixed] for panel in d.panels]
    assert kinds == [["saddle", "center", "saddle"], ["degenerate"], ["saddle"]]
    assert d.panels[1].fixed[0].multiplicity == 3
    h = 1e-6
    stiff = (float(force(m, h)) - float(force(m, -h))) / (2 * h) + m.k  # magnets' only
    scale = d.panels[1].relative * d.critical / (m.c[0] / m.k)
    assert scale == pytest.approx(m.k / stiff, rel=1e-6)  # central difference: O(h^2) ~ 1e-8


def test_fig4_in_water_is_the_conservative_backbone() -> None:
    # issue 30: Fig. 4 in water plotted spectral peaks of drag-damped orbits (27.355 Hz at every
    # amplitude on a PET fin) beside the undamped backbone. Both are now of the conservative
    # part, so the spectral peaks follow the exact periods (quadrature, magfin.dynamics.period)
    # to the spectral method's accuracy (measured 6e-10 relative here with a 5 s record; 1e-6
    # allowed). A 5 s record (90 periods) and one inset point keep the test to ~2 s: the
    # figure's own 20 s records are exercised by the report's tests
    from pathlib import Path

    from magfin.design.files import load_design
    from magfin.dynamics.period import exact_period
    from magfin.studies.orbit_sets import fig4_data
    d = load_design(Path(__file__).resolve().parents[1] / "examples" / "fin_in_water.toml")
    m = d.model()
    assert m.drag > 0
    f4 = fig4_data(m, (1e-3, 2e-3), t_sim=5.0, inset_points=1, contact_distance=d.contact)
    exact = exact_period(m.conservative(), [1e-3, 2e-3]).frequency_hz
    np.testing.assert_allclose(f4.spectra.frequency_hz, exact, rtol=1e-6)
    assert exact[1] < exact[0] - 1.0  # and the softening shows (18.9 -> 17.4 Hz)
