"""The equation of motion per unit mass: forces, potential, Jacobian and right-hand side.

The fin magnet at displacement ``x`` (m) from the beam's rest position obeys paper eq. (1) divided
by the moving mass::

    x' = v
    v' = sum_i f_i(x) - k x - gamma v + u(t)

with one dipole term per fixed magnet (paper eq. Magforce, per unit mass)::

    f_i(x) = -c_i sign(x - x_i) / |x - x_i|**alpha

``c_i > 0`` attracts the fin magnet towards magnet ``i``, ``c_i < 0`` repels it. A constant
current in the anti-parallel solenoid pair at the two magnets next to the fin
(``c_s2 = -c_s1 = c_s``) adds the bias ``b (1/|x - x_l|**alpha + 1/|x - x_r|**alpha)`` with
``b = c_s I``, which pushes towards +x for ``b > 0``; it is the same as lowering ``c`` of the left
magnet by ``b`` and raising the right one by ``b``, which is how it is implemented
(:attr:`Model.effective_c`).

Everything here is a pure, vectorised function of arrays and a frozen :class:`Model`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.errors import MagfinError, check_finite

FloatArray = NDArray[np.floating[Any]]


@dataclass(frozen=True)
class Model:
    """Model constants of the actuator, per unit moving mass (SI).

    Parameters
    ----------
    k
        Stiffness per unit mass, K/m (N m^-1 kg^-1 = s^-2); > 0.
    c
        Magnet constants per unit mass, C_i/m (N m^alpha kg^-1), one per fixed magnet; > 0 attracts,
        < 0 repels.
    positions
        Positions x_i of the fixed magnets (m), measured from the fin's rest position; none may
        be 0 and there must be at least one on each side.
    alpha
        Exponent of the dipole force law (4 for coaxial cylinders, paper); > 1.
    gamma
        Damping per unit mass, Gamma/m (s^-1); >= 0.
    bias
        Constant solenoid term b = c_s I (units of c); adds
        ``b/|x - x_l|**alpha + b/|x - x_r|**alpha`` where x_l, x_r are the magnets next to the
        fin. Positive pushes towards +x.
    """

    k: float
    c: tuple[float, ...]
    positions: tuple[float, ...]
    alpha: float = 4.0
    gamma: float = 0.0
    bias: float = 0.0
    effective_c: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", check_finite("k", self.k, positive=True, unit="s^-2"))
        object.__setattr__(self, "alpha", check_finite("alpha", self.alpha))
        if self.alpha <= 1:
            raise MagfinError("alpha", self.alpha, "a finite number > 1")
        object.__setattr__(self, "gamma",
                           check_finite("gamma", self.gamma, nonnegative=True, unit="s^-1"))
        object.__setattr__(self, "bias", check_finite("bias", self.bias, unit="N m^alpha kg^-1"))
        c = tuple(check_finite(f"c[{i}]", v, unit="N m^alpha kg^-1") for i, v in enumerate(self.c))
        pos = tuple(check_finite(f"x[{i}]", v, unit="m") for i, v in enumerate(self.positions))
        if len(c) != len(pos) or len(c) < 2:
            raise MagfinError("c/x", f"{len(c)} constants, {len(pos)} positions",
                              "as many magnet constants as magnet positions, at least two")
        for i, p in enumerate(pos):
            if p == 0:
                raise MagfinError(f"x[{i}]", p, "a nonzero magnet position (m): 0 is the fin")
        if not any(p < 0 for p in pos) or not any(p > 0 for p in pos):
            raise MagfinError("x", list(pos),
                              "magnets on both sides of the fin's rest position (some x < 0 and "
                              "some x > 0, m)")
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "positions", pos)
        eff = list(c)
        eff[self.left_index] -= self.bias
        eff[self.right_index] += self.bias
        object.__setattr__(self, "effective_c", tuple(eff))

    @property
    def left_index(self) -> int:
        """Index of the magnet closest to the fin on its negative side."""
        neg = [(p, i) for i, p in enumerate(self.positions) if p < 0]
        return max(neg)[1]

    @property
    def right_index(self) -> int:
        """Index of the magnet closest to the fin on its positive side."""
        pos = [(p, i) for i, p in enumerate(self.positions) if p > 0]
        return min(pos)[1]

    @property
    def domain(self) -> tuple[float, float]:
        """The interval (x_l, x_r) between the two magnets next to the fin (m)."""
        return self.positions[self.left_index], self.positions[self.right_index]

    @property
    def is_symmetric(self) -> bool:
        """True for the paper's case: two equal magnets at +-x0 and no bias."""
        return (len(self.c) == 2 and self.c[0] == self.c[1] and self.bias == 0
                and self.positions[0] == -self.positions[1])

    def replace(self, **changes: Any) -> Model:
        """A copy with some constants changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view of the constants."""
        return {"k": self.k, "c": list(self.c), "x": list(self.positions), "alpha": self.alpha,
                "gamma": self.gamma, "bias": self.bias}


def symmetric_model(c: float, k: float, x0: float, *, alpha: float = 4.0, gamma: float = 0.0,
                    bias: float = 0.0) -> Model:
    """Two equal magnets of constant ``c`` (N m^alpha kg^-1) at ``-x0`` and ``+x0`` (m)."""
    x0 = check_finite("x0", x0, positive=True, unit="m")
    return Model(k=k, c=(c, c), positions=(-x0, x0), alpha=alpha, gamma=gamma, bias=bias)


def _distances(model: Model, x: ArrayLike, dtype: Any = np.float64) -> tuple[FloatArray, ...]:
    xa = np.asarray(x, dtype=dtype)
    return tuple(xa - np.asarray(p, dtype=dtype) for p in model.positions)


def force_derivative(model: Model, x: ArrayLike, order: int = 0, *,
                     dtype: Any = np.float64) -> FloatArray:
    """The ``order``-th derivative of the conservative force per unit mass F(x) = sum f_i - k x.

    Parameters
    ----------
    model
        Model constants.
    x
        Positions (m), any shape, strictly between the magnets next to the fin.
    order
        0 for F itself (m s^-2), 1 for dF/dx (s^-2), and so on.
    dtype
        Floating type of the computation (``np.longdouble`` when polishing roots).

    Returns
    -------
    ndarray
        Same shape as ``x``.

    Notes
    -----
    With d = x - x_i and (alpha)_n the rising factorial,
    ``d^n f_i/dx^n = -c_i (-1)^n (alpha)_n sign(d)^(n+1) |d|^-(alpha+n)``.
    """
    xa = np.asarray(x, dtype=dtype)
    a = model.alpha
    rising = math.prod(a + j for j in range(order))
    out = np.zeros_like(xa)
    for ci, d in zip(model.effective_c, _distances(model, xa, dtype), strict=True):
        if ci == 0:
            continue
        s = np.sign(d) ** (order + 1)
        out = out - dtype(ci) * dtype((-1) ** order * rising) * s * np.abs(d) ** dtype(-(a + order))
    if order == 0:
        out = out - dtype(model.k) * xa
    elif order == 1:
        out = out - dtype(model.k)
    return out


def force(model: Model, x: ArrayLike) -> FloatArray:
    """Conservative force per unit mass F(x) = sum_i f_i(x) - k x (m s^-2)."""
    return force_derivative(model, x, 0)


def magnet_force(model: Model, x: ArrayLike) -> FloatArray:
    """Magnetic part sum_i f_i(x) of the force per unit mass (m s^-2), bias included."""
    return force(model, x) + model.k * np.asarray(x, dtype=float)


def potential(model: Model, x: ArrayLike) -> FloatArray:
    """Potential per unit mass V(x) (J/kg = m^2 s^-2), with V(0) = 0 at the fin's rest position.

    ``V = k x^2/2 - sum_i c_i (|x - x_i|^(1-alpha) - |x_i|^(1-alpha)) / (alpha - 1)``, so that
    F = -dV/dx.
    """
    xa = np.asarray(x, dtype=float)
    a = model.alpha
    out = 0.5 * model.k * xa * xa
    for ci, p in zip(model.effective_c, model.positions, strict=True):
        out = out - ci * (np.abs(xa - p) ** (1 - a) - abs(p) ** (1 - a)) / (a - 1)
    return np.asarray(out)


def energy(model: Model, x: ArrayLike, v: ArrayLike) -> FloatArray:
    """Mechanical energy per unit mass v^2/2 + V(x) (J/kg)."""
    va = np.asarray(v, dtype=float)
    return np.asarray(0.5 * va * va + potential(model, x))


def determinant(model: Model, x: ArrayLike) -> FloatArray:
    """Det(J) = -dF/dx = k - sum_i alpha c_i/|x - x_i|^(alpha+1) (s^-2), paper eq. (Det)."""
    return -force_derivative(model, x, 1)


def jacobian(model: Model, x: float) -> NDArray[np.float64]:
    """The 2x2 Jacobian of (x', v') at position ``x`` (m) with v = 0."""
    return np.array([[0.0, 1.0], [float(force_derivative(model, x, 1)), -model.gamma]])


def rhs(model: Model, x: ArrayLike, v: ArrayLike, u: ArrayLike = 0.0) -> tuple[FloatArray,
                                                                               FloatArray]:
    """Right-hand side (x', v') for states of any shape; ``u`` is an extra acceleration (m s^-2)."""
    va = np.asarray(v, dtype=float)
    return va, force(model, x) - model.gamma * va + np.asarray(u, dtype=float)


def critical_ratio(x0: float, alpha: float = 4.0) -> float:
    """Critical c/k = x0^(alpha+1)/(2 alpha) (m^(alpha+1)) of the symmetric design.

    Below it the origin is a center flanked by two saddles; at it the three merge (paper eq.
    tradeoff: x0^5/8 for alpha = 4).
    """
    return x0 ** (alpha + 1) / (2 * alpha)
