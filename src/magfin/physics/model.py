"""The equation of motion per unit mass: forces, Jacobian and right-hand side.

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

Everything here is a pure, vectorised function of arrays and a frozen :class:`Model`; for the
integrators' inner loop, :func:`scalar_acceleration` (and :mod:`magfin.physics.scalar_rhs`, built
on it) give the same right-hand side of one state as plain-float closures. The potential and
energy are in :mod:`magfin.physics.energetics`, contact distances in
:mod:`magfin.physics.contact`, the Jacobians in :mod:`magfin.physics.jacobians`, the force's
parts in :mod:`magfin.physics.force_parts`, the symmetric design in :mod:`magfin.physics.symmetric`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.physics.forcelaw import ForceLaw, PowerLaw
from magfin.physics.scalar_force import power_law_acceleration, scalar_force_derivative

FloatArray = NDArray[np.floating[Any]]

#: ``a(x, v)`` (m s^-2) of one state, x (m) and v (m/s) plain floats: :func:`scalar_acceleration`.
ScalarAcceleration = Callable[[float, float], float]


_SCALAR_KEY = "_scalar_acceleration"  # where a model keeps its built closure (not pickled)


@dataclass(frozen=True)
class Model:
    """Model constants of the actuator, per unit moving mass (SI).

    Parameters
    ----------
    k : float
        Stiffness per unit mass, K/m (N m^-1 kg^-1 = s^-2); > 0.
    c : tuple of float, N m^alpha kg^-1
        Magnet constants per unit mass, C_i/m (N m^alpha kg^-1), one per fixed magnet; > 0 attracts,
        < 0 repels.
    positions : tuple of float, m
        Positions x_i of the fixed magnets (m), measured from the fin's rest position; none may
        be 0 and there must be at least one on each side.
    alpha : float
        Exponent of the dipole force law (4 for coaxial cylinders, paper); > 1.
    gamma : float, s^-1
        Damping per unit mass, Gamma/m (s^-1); >= 0.
    bias : float
        Constant solenoid term b = c_s I (units of c); adds
        ``b/|x - x_l|**alpha + b/|x - x_r|**alpha`` where x_l, x_r are the magnets next to the
        fin. Positive pushes towards +x.
    laws : tuple of ForceLaw or None
        One :class:`magfin.physics.forcelaw.ForceLaw` per fixed magnet, replacing the power law of
        ``c`` and ``alpha`` for the magnets' force (e.g. the exact cylinder law). ``c`` then keeps
        the dipole-equivalent constants, for reports and the bias term; None (default): the power
        law.
    drag : float, 1/m
        Quadratic drag per unit mass beta/m (1/m), >= 0: adds ``-drag |v| v`` (a fluid around
        the fin, :mod:`magfin.fluid`); 0 in the paper.
    """

    k: float
    c: tuple[float, ...]
    positions: tuple[float, ...]
    alpha: float = 4.0
    gamma: float = 0.0
    bias: float = 0.0
    laws: tuple[ForceLaw, ...] | None = None
    drag: float = 0.0
    effective_c: tuple[float, ...] = field(init=False, repr=False, compare=False)
    terms: tuple[tuple[float, ForceLaw], ...] = field(init=False, repr=False, compare=False)
    power_terms: tuple[tuple[float, float, float], ...] | None = field(init=False, repr=False,
                                                                       compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", check_finite("k", self.k, positive=True, unit="s^-2"))
        object.__setattr__(self, "alpha", check_finite("alpha", self.alpha))
        if self.alpha <= 1:
            raise MagfinError("alpha", self.alpha, "a finite number > 1")
        object.__setattr__(self, "gamma",
                           check_finite("gamma", self.gamma, nonnegative=True, unit="s^-1"))
        object.__setattr__(self, "bias", check_finite("bias", self.bias, unit="N m^alpha kg^-1"))
        object.__setattr__(self, "drag", check_finite("drag", self.drag, nonnegative=True,
                                                      unit="1/m"))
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
        terms: tuple[tuple[float, ForceLaw], ...]
        if self.laws is None:
            terms = tuple((p, PowerLaw(ci, self.alpha)) for p, ci in zip(pos, eff, strict=True)
                          if ci != 0)
        else:
            laws = tuple(self.laws)
            if len(laws) != len(pos) or not all(isinstance(w, ForceLaw) for w in laws):
                raise MagfinError("laws", f"{len(laws)} laws",
                                  f"one force law per fixed magnet ({len(pos)})")
            object.__setattr__(self, "laws", laws)
            terms = tuple(zip(pos, laws, strict=True))
            if self.bias != 0:  # the paper's coil term stays the dipole-law bias
                terms += ((pos[self.left_index], PowerLaw(-self.bias, self.alpha)),
                          (pos[self.right_index], PowerLaw(self.bias, self.alpha)))
        object.__setattr__(self, "terms", terms)
        # (x_i, c_i, alpha_i) when every term is a power law: force_derivative's scalar path
        power = [(p, w.c, w.alpha) for p, w in terms if type(w) is PowerLaw]
        object.__setattr__(self, "power_terms",
                           tuple(power) if len(power) == len(terms) else None)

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
                and self.positions[0] == -self.positions[1]
                and (self.laws is None or self.laws[0] == self.laws[1]))

    @property
    def is_power_law(self) -> bool:
        """True when every magnet follows the power law of ``c`` and ``alpha`` (the fast path)."""
        return self.laws is None

    def __getstate__(self) -> dict[str, Any]:
        # the cached plain-float closure of scalar_acceleration is rebuilt on use, not pickled
        return {k: v for k, v in self.__dict__.items() if k != _SCALAR_KEY}

    def scale_magnets(self, factor: float) -> Model:
        """The same model with every fixed magnet's force times ``factor``: the constants
        ``c`` and, under another force law, each law (:meth:`ForceLaw.scaled`). For magnets
        magnetised uniformly this is a change of their remanence product Br Br_fin, which the
        force is proportional to under every law; the solenoid bias is left as it is.

        Parameters
        ----------
        factor : float
            The (dimensionless) factor on every fixed magnet's force.

        Returns
        -------
        Model
        """
        laws = None if self.laws is None else tuple(w.scaled(factor) for w in self.laws)
        return dataclasses.replace(self, c=tuple(factor * c for c in self.c), laws=laws)

    def to_control(self, *, mass: float = 1.0, force_per_ampere: Callable[[float], float]
                   | None = None, name: str = "magfin") -> Any:
        """This model as a python-control ``NonlinearIOSystem`` (``pip install magfin[control]``).

        States ``x`` (m) and ``v`` (m/s), output ``x`` (m); the right-hand side is
        :func:`acceleration` (every term of the model) plus the input's acceleration.

        Parameters
        ----------
        mass : float
            Moving mass m (kg), > 0: the input force F (N) accelerates the fin by F/m. The
            default 1 kg makes the input the acceleration per unit mass (m s^-2).
        force_per_ampere : callable or None
            ``k_f(x)`` (N/A) of the coils at position x (m), e.g.
            :meth:`magfin.hardware.coil_pair.CoilPair.force_per_ampere`: the input is then the coil
            current ``i`` (A), and the force ``k_f(x) i``. None: the input is the force ``F``.
        name : str
            The system's name.

        Returns
        -------
        control.NonlinearIOSystem
        """
        try:
            import control as ct
        except ImportError:
            raise MagfinError("to_control", "python-control is not installed",
                              "pip install 'magfin[control]'") from None
        m = check_finite("mass", mass, positive=True, unit="kg")
        accel = scalar_acceleration(self)
        kf = force_per_ampere

        def update(t: float, xs: Any, u: Any, params: Any) -> NDArray[np.float64]:
            x, v = float(xs[0]), float(xs[1])
            drive = float(u[0]) if kf is None else float(kf(x)) * float(u[0])
            return np.array([v, accel(x, v) + drive / m])

        def output(t: float, xs: Any, u: Any, params: Any) -> NDArray[np.float64]:
            return np.array([float(xs[0])])

        return ct.nlsys(update, output, states=["x", "v"],
                        inputs=["F" if kf is None else "i"], outputs=["x"], name=name)

    def conservative(self) -> Model:
        """The conservative part: the same model without linear damping and drag.

        What the backbone, the free orbits and the potential-well analysis are defined on
        (their frequency and separatrix are those of the undamped fin).

        Returns
        -------
        Model
            ``self`` when already undamped, else a copy with gamma = drag = 0.
        """
        if self.gamma == 0 and self.drag == 0:
            return self
        return dataclasses.replace(self, gamma=0.0, drag=0.0)

    @property
    def terms_present(self) -> frozenset[str]:
        """The terms of the equation of motion this model carries (see :data:`MODEL_TERMS`)."""
        out = {"spring", "magnets"}
        if self.bias != 0:
            out.add("bias")
        if self.gamma != 0:
            out.add("damping")
        if self.drag != 0:
            out.add("drag")
        if self.laws is not None:
            out.add("force_laws")
        return frozenset(out)

    def require(self, integrator: str, honours: frozenset[str] | set[str]) -> None:
        """Refuse (one line, :class:`~magfin.core.errors.MagfinError`) a model term ``integrator``
        cannot honour, so that no integrator drops a term of the equation of motion silently.

        Parameters
        ----------
        integrator : str
            The integrator's name, for the message.
        honours : frozenset of str or set of str
            The terms of :data:`MODEL_TERMS` it integrates.
        """
        missing = sorted(self.terms_present - set(honours))
        if missing:
            raise MagfinError("model", f"{integrator} on a model with {', '.join(missing)}",
                              f"a model whose terms {integrator} integrates: "
                              f"{', '.join(sorted(honours))}")

    def replace(self, **changes: Any) -> Model:
        """A copy with some constants changed (validated again).

        Parameters
        ----------
        **changes : Any
            New values of :class:`Model` fields, in their SI units (k in s^-2, gamma in s^-1 ...).

        Returns
        -------
        Model
        """
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view of the constants.

        Returns
        -------
        dict of str to Any
            k (s^-2), c (N m^alpha kg^-1), x (m), alpha, gamma (s^-1), bias, drag (1/m) and
            force_law (``"power"`` or the laws' class names).
        """
        return {"k": self.k, "c": list(self.c), "x": list(self.positions), "alpha": self.alpha,
                "gamma": self.gamma, "bias": self.bias, "drag": self.drag,
                "force_law": "power" if self.laws is None else
                [type(w).__name__ for w in self.laws]}


def force_derivative(model: Model, x: ArrayLike, order: int = 0, *,
                     dtype: Any = np.float64) -> FloatArray:
    """The ``order``-th derivative of the conservative force per unit mass F(x) = sum f_i - k x.

    Parameters
    ----------
    model : Model
        Model constants.
    x : array_like, m
        Positions (m), any shape, strictly between the magnets next to the fin.
    order : int
        0 for F itself (m s^-2), 1 for dF/dx (s^-2), and so on.
    dtype : Any
        Floating type of the computation (``np.longdouble`` when polishing roots).

    Returns
    -------
    ndarray
        Same shape as ``x``.

    Notes
    -----
    Each magnet contributes its law's derivative at the gap ``x - x_i``
    (:mod:`magfin.physics.forcelaw`); the spring adds ``-k x`` (order 0) and ``-k`` (order 1).
    A float ``x`` on a power-law model is evaluated in plain floats, with the same operations in
    the same order as the array path (the same double; a continuation step asks for thousands
    of single points, where numpy's per-call cost is most of the work).
    """
    if isinstance(x, float) and dtype is np.float64 and model.power_terms is not None:
        value = scalar_force_derivative(model.power_terms, model.k, x, order)
        if value is not None:
            return np.float64(value)
    xa = np.asarray(x, dtype=dtype)
    out = np.zeros_like(xa)
    for p, law in model.terms:
        out = out + law.force(xa - dtype(p), order, dtype=dtype)
    if order == 0:
        out = out - dtype(model.k) * xa
    elif order == 1:
        out = out - dtype(model.k)
    return out


def force(model: Model, x: ArrayLike) -> FloatArray:
    """Conservative force per unit mass F(x) = sum_i f_i(x) - k x (m s^-2).

    Parameters
    ----------
    model : Model
    x : array_like, m
        Fin magnet position(s), any shape.

    Returns
    -------
    ndarray, m s^-2
        The shape of ``x``.
    """
    return force_derivative(model, x, 0)


#: Every term of the equation of motion :class:`Model` carries. An integrator declares which it
#: honours and calls :meth:`Model.require`; the contract test (tests/test_contract.py) runs every
#: integrator on a model with all of them against :func:`rhs` integrated by scipy.
MODEL_TERMS = frozenset({"spring", "magnets", "bias", "damping", "drag", "force_laws"})


def acceleration(model: Model, x: ArrayLike, v: ArrayLike) -> FloatArray:
    """The free acceleration a(x, v) = F(x) - gamma v - drag |v| v (m s^-2): the one definition.

    Parameters
    ----------
    model : Model
        Model constants.
    x, v : array_like
        Positions (m) and velocities (m/s), broadcast against each other.

    Returns
    -------
    ndarray
        a (m s^-2), the broadcast shape; :func:`rhs` adds the control/coil/fluid input ``u``.
    """
    va = np.asarray(v, dtype=float)
    return np.asarray(force(model, x) - model.gamma * va - model.drag * np.abs(va) * va)


def determinant(model: Model, x: ArrayLike) -> FloatArray:
    """Det(J) = -dF/dx = k - sum_i alpha c_i/|x - x_i|^(alpha+1) (s^-2), paper eq. (Det).

    Parameters
    ----------
    model : Model
    x : array_like, m
        Fin magnet position(s), any shape.

    Returns
    -------
    ndarray, s^-2
        The shape of ``x``.
    """
    return -force_derivative(model, x, 1)


def rhs(model: Model, t: float, state: ArrayLike, u: ArrayLike = 0.0) -> NDArray[np.float64]:
    """The equation of motion: d(x, v)/dt for states of any batch shape (SI).

    Parameters
    ----------
    model : Model
        Model constants.
    t : float, s
        Time (s); the model is autonomous, ``t`` is there for the integrators' signature.
    state : array_like
        Array of shape (n_state, ...) whose first two rows are x (m) and v (m/s); further rows
        (controller or coil states) are ignored here and advanced by their owners.
    u : array_like, m s^-2
        Extra acceleration per unit mass (m s^-2): control, coil or fluid forces divided by the
        mass; broadcast against ``x``.

    Returns
    -------
    ndarray
        Shape (2, ...): (x', v') = (v, F(x) - gamma v - drag |v| v + u).
    """
    y = np.asarray(state, dtype=float)
    if y.ndim == 1:  # one state: scalar arithmetic, ~10x cheaper than 0-d array operations
        x, v = float(y[0]), float(y[1])
        return np.array([v, scalar_acceleration(model)(x, v) + float(u)])  # type: ignore[arg-type]
    x, v = y[0], y[1]
    a = acceleration(model, x, v)
    return np.stack([v, a + np.asarray(u, dtype=float)]).astype(np.float64, copy=False)


def scalar_acceleration(model: Model) -> ScalarAcceleration:
    """The acceleration of one state in plain floats: the integrators' inner loop.

    Parameters
    ----------
    model : Model
        Model constants.

    Returns
    -------
    callable
        ``a(x, v) = F(x) - gamma v - drag |v| v`` (m s^-2) for a position x (m) and velocity
        v (m/s), the second row of :func:`rhs` without ``u``. For the power law the constants are
        bound to the closure and no numpy is involved (~0.3 us a call); other force laws go
        through :func:`force`. Built on first use and kept by the model.
    """
    accel: ScalarAcceleration | None = model.__dict__.get(_SCALAR_KEY)
    if accel is None:
        accel = _build_scalar_acceleration(model)
        model.__dict__[_SCALAR_KEY] = accel  # a cache, not a field: kept out of eq and pickle
    return accel


def _build_scalar_acceleration(model: Model) -> ScalarAcceleration:
    if not model.is_power_law:
        def general(x: float, v: float) -> float:
            return float(acceleration(model, x, v))
        return general
    pairs = tuple((p, c) for p, c in zip(model.positions, model.effective_c, strict=True)
                  if c != 0)
    return power_law_acceleration(model.k, model.gamma, model.drag, model.alpha, pairs)


def critical_ratio(x0: float, alpha: float = 4.0) -> float:
    """Critical c/k = x0^(alpha+1)/(2 alpha) (m^(alpha+1)) of the symmetric design.

    Below it the origin is a center flanked by two saddles; at it the three merge (paper eq.
    tradeoff: x0^5/8 for alpha = 4).

    Parameters
    ----------
    x0 : float, m
        Distance of each magnet from the fin's rest position.
    alpha : float
        Exponent of the dipole force law (dimensionless).

    Returns
    -------
    float, m^(alpha+1)

    Examples
    --------
    >>> f"{critical_ratio(0.01):.4g}"  # x0 = 10 mm: (1e-2)^5 / 8 m^5
    '1.25e-11'
    """
    return x0 ** (alpha + 1) / (2 * alpha)
