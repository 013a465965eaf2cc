"""Two-parameter maps: the pitchfork curve against c/k = x0^5/8, fold curves against the
fixed-point count on either side, regions against known designs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.dynamics.equilibria import fixed_points
from magfin.physics.model import Model
from magfin.studies.stabilitymap import codim_one_curves, region_label, stability_map


def test_pitchfork_curve_is_the_critical_ratio(model: Model) -> None:
    def fam(c: float, x0: float) -> Model:
        return model.replace(c=(c, c), positions=(-x0, x0))

    (curve,) = codim_one_curves(fam, (1e-9, 1.2e-8), (0.009, 0.011))
    assert curve.kind == "pitchfork" and curve.ends == ("end",)
    # paper eq. tradeoff: c = k x0^5/8 all along, at x = 0; each point solves F_x = F_c = 0 by
    # Newton, F_x analytic: the ratio is exact to rounding (measured 7e-16)
    assert curve.p == pytest.approx(model.k * curve.q**5 / 8, rel=1e-12)
    assert np.max(np.abs(curve.x)) < 1e-10 * 0.01
    assert curve.q[0] == 0.009 and curve.q[-1] == 0.011


def test_fold_curves_separate_fixed_point_counts(model: Model) -> None:
    c = model.c[0]

    def fam(b: float, c2: float) -> Model:
        return model.replace(bias=b, c=(c, c2))

    curves = codim_one_curves(fam, (-1.5e-9, 1.5e-9), (c, 2 * c))
    assert {cv.kind for cv in curves} == {"fold"} and len(curves) == 2
    for cv in curves:
        for b, c2, x in zip(cv.p[::5], cv.q[::5], cv.x[::5], strict=True):
            # a fold: two fixed points near x on one side of b, none on the other
            counts = sorted(sum(abs(p.x - x) < 2e-4 for p in fixed_points(fam(b + s, c2)))
                            for s in (-1e-7 * abs(b), 1e-7 * abs(b)))
            assert counts == [0, 2]


def test_map_regions(model: Model) -> None:
    c = model.c[0]
    sm = stability_map(lambda b, c2: model.replace(bias=b, c=(c, c2)),
                       [0.0, 1.5e-9], [c, 1.01 * c], names=("bias", "c2"), curves=False)
    # no bias: the paper's center between two saddles; past the fold (1.089e-9) one saddle
    assert sm.regions[sm.region[0, 0]] == region_label(model) == "saddle, center, saddle"
    assert sm.regions[sm.region[0, 1]] == "saddle"
    assert set(sm.to_dict()) >= {"regions", "region", "curves", "x", "y"}
    with pytest.raises(MagfinError, match="grid"):
        stability_map(lambda b, c2: model, [0.0], [c, 2 * c])


def test_command_axes(model: Model, paper: Design) -> None:
    from magfin.cli.command_bodies import parse_axis, stability_map_command

    name, v = parse_axis("bias=0:1e-9:3")
    assert name == "bias" and v.tolist() == [0.0, 5e-10, 1e-9]
    d = stability_map_command(paper, "bias=-1.5e-9:1.5e-9:3", f"c2={model.c[0]}:{2 * model.c[0]}:2")
    assert d["x_name"] == "bias" and len(d["region"]) == 2 and d["curves"]
    for bad in ("bias", "bias=1:1:3", "bias=0:1:1", "bias=0:1"):
        with pytest.raises(MagfinError, match="--x"):
            stability_map_command(paper, bad, "c2=1e-9:2e-9:2")
    with pytest.raises(MagfinError, match="param"):
        stability_map_command(paper, "nonsense=1:2:2", "c2=1e-9:2e-9:2")


# ---------------------------------------------------------------- the grid's labels on arrays


def _lopsided(model: Model) -> Model:
    """Unequal magnets off centre, with a bias: no symmetry left to hide a sign error."""
    return model.replace(c=(0.7 * model.c[0], 1.3 * model.c[1]),
                         positions=(-0.8 * model.positions[1], 1.1 * model.positions[1]),
                         bias=0.05 * model.c[0])


def _cells(m: Model) -> list[Model]:
    """Grids like the report's panels (a) and (c) about a model: magnets scaled with the gap,
    and unequal magnets against a bias, across the pitchfork and the folds."""
    out = []
    for s in np.linspace(0.05, 4.5, 11):
        for g in np.linspace(0.7, 1.3, 7):
            out.append(m.replace(c=tuple(s * c for c in m.c), bias=s * m.bias,
                                 positions=tuple(g * p for p in m.positions)))
    c = 0.5 * (m.c[0] + m.c[1])
    for d in np.linspace(-1.2, 1.2, 9):
        for b in np.linspace(-0.38, 0.38, 9):
            out.append(m.replace(c=(c * (1 - d / 2), c * (1 + d / 2)), bias=b * c))
    return out


@pytest.mark.parametrize("which", ["paper", "pet_fin", "lopsided"])
def test_array_labels_are_the_fixed_point_search(which: str, model: Model) -> None:
    from magfin.design.files import load_design
    from magfin.studies.stabilitymap import _certain_labels

    base = {"paper": model, "lopsided": _lopsided(model),
            "pet_fin": load_design(Path(__file__).resolve().parents[1] / "examples"
                                   / "pet_fin.toml").model()}[which]
    cells = _cells(base.replace(gamma=0.0))
    fast = _certain_labels(cells)
    # the independent route: the cascade root finder of fixed_points, cell by cell; the array
    # route must give the same label wherever it gives one (identical strings, no tolerance)
    for m, lab in zip(cells, fast, strict=True):
        if lab is not None:
            assert lab == region_label(m)
    # and it must decide nearly all of them (else it saves nothing): only cells within rounding
    # of a fold or the pitchfork go to the full search
    assert sum(lab is not None for lab in fast) >= 0.95 * len(cells)


def test_array_labels_damped_and_outside_the_class(model: Model) -> None:
    from magfin.studies.stabilitymap import _certain_labels

    # damping names the center a stable focus, as describe does through classify
    damped = model.replace(gamma=2.0)
    assert _certain_labels([damped]) == [region_label(damped)]
    # a repelling magnet leaves the class F''' > 0: the full search decides it
    rep = model.replace(c=(-0.2 * model.c[0], model.c[1]))
    assert _certain_labels([rep]) == [None]
    assert stability_map(lambda p, q: model.replace(c=(p * model.c[0], model.c[1]), bias=q),
                         [-0.2, 1.0], [0.0, 1e-10], curves=False).regions[0] == region_label(rep)


def test_two_parameter_system_matches_plain_differences(model: Model) -> None:
    from magfin.studies.stabilitymap import _TwoParameter

    # the kept-models system against central differences of the rebuilt scaled system, column
    # by column: both are differences of step eps^(1/3) of the same residual, so they agree to
    # the differences' truncation and rounding, ~1e-7 of the entries' size
    def fam(b: float, c2: float) -> Model:
        return model.replace(bias=b, c=(model.c[0], c2))

    c = model.c[0]
    for kind in ("fold", "branch"):
        tp = _TwoParameter(fam, (-1.5e-9, 1.5e-9), (c, 2 * c), kind)
        z = np.array([0.13, 0.4, 0.3])
        g, jac = tp.system(z)
        h = 1e-6
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            plain = (_fresh(fam, tp, z + e, kind) - _fresh(fam, tp, z - e, kind)) / (2 * h)
            assert jac[:, j] == pytest.approx(plain, rel=1e-5, abs=1e-6 * np.max(np.abs(jac)))
        assert g == pytest.approx(_fresh(fam, tp, z, kind), rel=1e-12, abs=1e-15)


def _fresh(fam: object, tp: object, z: np.ndarray, kind: str) -> np.ndarray:
    """The residual of the two-parameter system from models built anew (no kept models)."""
    from magfin.studies.scaled_family import ScaledFamily

    q = tp.q0 + tp.dq * z[2]  # type: ignore[attr-defined]
    sc = ScaledFamily(lambda p: fam(p, q), tp.p0, tp.dp, tp.length,  # type: ignore
                      tp.force_scale)  # type: ignore[attr-defined]
    return sc.fold_system(z[:2])[0] if kind == "fold" else sc.hessian(z[:2])[0]
