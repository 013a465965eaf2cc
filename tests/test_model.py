"""The equation of motion: force, potential and Jacobian against independent derivations."""

from __future__ import annotations

import numpy as np
import pytest

from magfin.physics.energetics import potential
from magfin.physics.model import (
    Model,
    critical_ratio,
    determinant,
    force,
    force_derivative,
)
from magfin.physics.symmetric import symmetric_model


def test_force_is_papers_controlled_equation(model: Model) -> None:
    # paper section 3: v' = c/(x - x0)^4 - c/(x + x0)^4 - k x
    x = np.linspace(-6e-3, 6e-3, 101)
    c, x0 = model.c[0], 0.01
    np.testing.assert_allclose(force(model, x), c / (x - x0) ** 4 - c / (x + x0) ** 4 - model.k * x,
                               rtol=1e-12, atol=1e-14)


def test_force_is_minus_gradient_of_potential(model: Model) -> None:
    # central difference with h = 1e-7 m: truncation ~ h^2 F''' ~ 1e-9 relative, rounding
    # ~ eps V / h ~ 1e-12: 1e-6 relative tolerance leaves a wide margin
    m = model.replace(c=(3.1e-9, 2.5e-9), positions=(-0.011, 0.009), bias=1e-10)
    x = np.linspace(-5e-3, 5e-3, 41)
    h = 1e-7
    num = -(potential(m, x + h) - potential(m, x - h)) / (2 * h)
    np.testing.assert_allclose(num, force(m, x), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivatives_against_finite_differences(model: Model, order: int) -> None:
    m = model.replace(c=(3.1e-9, -1.5e-9), positions=(-0.011, 0.009), alpha=3.3)
    x = np.linspace(-4e-3, 4e-3, 17)
    h = 1e-6
    num = (force_derivative(m, x + h, order - 1) - force_derivative(m, x - h, order - 1)) / (2 * h)
    np.testing.assert_allclose(force_derivative(m, x, order), num, rtol=1e-6)


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_a_float_position_gives_the_arrays_double(model: Model, order: int) -> None:
    # the scalar path (a float x on a power-law model, plain floats) against the array path on
    # the same x as a 0-d array (the path a float took before): the same operations in the same
    # order and libm's pow, so the same double, on the paper's model and on a lopsided,
    # repelling, biased one of alpha 3.3 with three magnets. (A longer array may differ by an
    # ulp: numpy's vectorised pow is not libm's.)
    designs = [model, model.replace(c=(3.1e-9, -1.5e-9, 4e-10), positions=(-0.011, 0.009, 0.02),
                                    alpha=3.3, bias=2e-10)]
    for m in designs:
        assert m.power_terms is not None
        for x in np.linspace(-4e-3, 4e-3, 33):
            one = force_derivative(m, float(x), order)
            assert isinstance(one, np.float64)
            assert one == force_derivative(m, np.array(x), order), (x, order)
    # at a magnet, and for NaN, the array path's answers (inf or NaN, numpy's rules)
    m = designs[1]
    with np.errstate(divide="ignore", invalid="ignore"):  # numpy's warnings at the pole
        at = force_derivative(m, 0.009, order)
        want = force_derivative(m, np.array([0.009]), order)[0]
        assert np.array_equal(at, want, equal_nan=True) and not np.isfinite(at)
        assert np.isnan(force_derivative(m, float("nan"), order))


def test_det_at_origin_is_tradeoff(model: Model) -> None:
    # paper eq. (tradeoff): Det(0) = k - 8 c/x0^5
    assert determinant(model, 0.0) == pytest.approx(model.k - 8 * model.c[0] / 0.01**5, rel=1e-14)


def test_bias_equals_shifted_constants(model: Model) -> None:
    b = 4e-10
    x = np.linspace(-5e-3, 5e-3, 11)
    biased = model.replace(bias=b)
    expected = force(model, x) + b / np.abs(x + 0.01) ** 4 + b / np.abs(x - 0.01) ** 4
    np.testing.assert_allclose(force(biased, x), expected, rtol=1e-13, atol=1e-15)
    assert np.all(force(biased, x) > force(model, x))  # positive bias pushes towards +x


def test_x_to_minus_x_symmetry(model: Model) -> None:
    x = np.linspace(0, 6e-3, 31)
    np.testing.assert_allclose(force(model, -x), -force(model, x), rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(potential(model, -x), potential(model, x), rtol=1e-12, atol=1e-18)


def test_critical_ratio_general_alpha() -> None:
    # Det(0) = k - 2 alpha c/x0^(alpha+1) vanishes at c/k = x0^(alpha+1)/(2 alpha)
    for alpha in (2.0, 3.5, 4.0, 6.0):
        ck = critical_ratio(0.01, alpha)
        m = symmetric_model(ck * 100.0, 100.0, 0.01, alpha=alpha)
        assert abs(determinant(m, 0.0)) <= 1e-12 * 100
    assert critical_ratio(0.01) == pytest.approx(0.01**5 / 8, rel=1e-15)


def test_jacobian_rhs_and_magnet_force_agree_with_force(model: Model) -> None:
    from magfin.physics.force_parts import magnet_force
    from magfin.physics.jacobians import jacobian
    from magfin.physics.model import rhs

    m = model.replace(gamma=3.0, bias=1e-10)
    x = 1.3e-3
    j = jacobian(m, x)
    # Det(J) of [[0, 1], [F', -gamma]] is -F' = determinant(); trace is -gamma (paper eqs.)
    assert np.linalg.det(j) == pytest.approx(float(determinant(m, x)), rel=1e-12)
    assert np.trace(j) == -3.0
    xd, vd = rhs(m, 0.0, [x, 0.02], 0.5)
    assert xd == 0.02 and vd == pytest.approx(float(force(m, x)) - 3.0 * 0.02 + 0.5, rel=1e-14)
    assert float(magnet_force(m, x)) == pytest.approx(float(force(m, x)) + m.k * x, rel=1e-14)
