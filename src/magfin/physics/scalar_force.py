"""The conservative force's derivatives at one position in plain floats, for a model whose
magnets all follow the power law (:func:`magfin.physics.model.force_derivative`'s scalar path).

A continuation step asks for thousands of single points, where numpy's per-call cost is most of
the work; this is the array path's arithmetic, term by term in the same order with libm's pow,
so the same double (tests/test_model.py).
"""

from __future__ import annotations

import math


def scalar_force_derivative(terms: tuple[tuple[float, float, float], ...] | None, k: float,
                            x: float, order: int) -> float | None:
    """d^n/dx^n of F(x) = sum_i f_i(x) - k x at one position, as
    :meth:`magfin.physics.forcelaw.PowerLaw.force` computes each term.

    Parameters
    ----------
    terms : tuple of (float, float, float) or None
        (x_i m, c_i N m^alpha kg^-1, alpha_i) of each magnet term
        (:attr:`magfin.physics.model.Model.power_terms`).
    k : float, s^-2
        Spring constant per unit mass.
    x : float, m
        Position.
    order : int
        Derivative order n >= 0.

    Returns
    -------
    float or None
        The derivative (m s^-2 m^-n); None at a magnet (d = 0) or for a non-finite x, where the
        array path's inf and NaN follow numpy's rules.
    """
    out = 0.0
    sign_power = order + 1
    for p, c, alpha in terms or ():
        d = x - p
        if c == 0:
            continue  # the law's zeros
        if d == 0 or not math.isfinite(d):
            return None
        rising = math.prod(alpha + j for j in range(order))
        s = (1.0 if d > 0 else -1.0) ** sign_power
        out = out + (-c * (-1) ** order * rising) * s * abs(d) ** -(alpha + order)
    if order == 0:
        out = out - k * x
    elif order == 1:
        out = out - k
    return out
