"""A one-parameter family's force in scaled coordinates, the system continuation solves.

:func:`magfin.studies.continuation.continue_fixed_points` and
:mod:`magfin.studies.stabilitymap` trace the fixed points F(x; p) = 0 of ``family(p)`` (F the
conservative force per unit mass, :func:`magfin.physics.model.force_derivative`) in coordinates
of order one: xi = x / L and pi = (p - p0) / dp, with F divided by k L. Derivatives in x are
analytic; derivatives in p are central differences (the model is rebuilt and validated for each
p and refuses complex numbers), of step h = eps^(1/3) max(|p|, |dp|) for a first derivative
(truncation h^2 F_ppp / 6 and rounding eps |F| / h balance there, ~eps^(2/3) = 4e-11 relative)
and eps^(1/4) for a second, one-sided and second order next to a parameter limit. The
continuation module's docstring says what the systems are for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.dynamics.equilibria import search_domain
from magfin.physics.model import Model, force_derivative

Family = Callable[[float], Model]
Vector = NDArray[np.float64]

_EPS = float(np.finfo(float).eps)
#: Models a :class:`ScaledFamily` keeps (:meth:`ScaledFamily.model`): the stencils of a few
#: hundred steps and every accepted point, which the Hopf test and the branch description revisit.
KEEP = 4096


@dataclass(frozen=True)
class ScaledFamily:
    """F(x; p) / (k L) of a family in the scaled coordinates xi = x / L, pi = (p - p0) / dp,
    with its derivatives: the residuals and Jacobians of the branches (``residual``), of a fold
    (``fold_system``: F = F_x = 0) and of a branch point (``hessian``: F_x = F_p = 0).

    Parameters
    ----------
    family : callable
        p -> Model.
    p0, dp : float
        Parameter offset and span (units of p): pi = 0 at p0, 1 at p0 + dp.
    length : float, m
        L, the unit of xi.
    force_scale : float, m s^-2
        k L, the unit of the scaled force.
    kept : dict of float to Model
        The models built so far by pi (:meth:`model`; at most :data:`KEEP`), not compared.
    """

    family: Family
    p0: float
    dp: float
    length: float
    force_scale: float
    kept: dict[float, Model] = field(default_factory=dict, compare=False, repr=False)

    def model(self, pi: float) -> Model:
        """``family(p(pi))``, kept for the last :data:`KEEP` values asked for (a residual, its
        differences in p and the next evaluation share them).

        Parameters
        ----------
        pi : float
            Scaled parameter (dimensionless).

        Returns
        -------
        Model
        """
        m = self.kept.get(pi)
        if m is None:
            m = self.family(self.p(pi))
            if len(self.kept) >= KEEP:
                del self.kept[next(iter(self.kept))]
            self.kept[pi] = m
        return m

    def p(self, pi: float) -> float:
        """The parameter value at a scaled one.

        Parameters
        ----------
        pi : float
            Scaled parameter (dimensionless; 0 at ``p0``, 1 at ``p0 + dp``).

        Returns
        -------
        float
            p = p0 + dp pi (units of the parameter).
        """
        return self.p0 + self.dp * pi

    def g(self, xi: float, pi: float, order: int = 0, model: Model | None = None) -> float:
        """The scaled force's ``order``-th derivative in xi, d^n/dxi^n F(L xi; p) / (k L).

        Parameters
        ----------
        xi : float
            Scaled position x / L (dimensionless).
        pi : float
            Scaled parameter (dimensionless).
        order : int
            Derivative order n in xi (0: the force itself).
        model : Model or None
            ``family(p(pi))`` when already built (saves rebuilding it); None builds it.

        Returns
        -------
        float
            F^(n)(x) L^n / (k L) (dimensionless).
        """
        m = self.model(pi) if model is None else model
        return float(force_derivative(m, self.length * xi, order)) * self.length**order \
            / self.force_scale

    def d_pi(self, fun: Callable[[float], float], pi: float, *, second: bool = False) -> float:
        """d/dpi (or d2/dpi2) of ``fun`` by central differences, one-sided at a limit.

        Parameters
        ----------
        fun : callable
            pi -> float; raises :class:`~magfin.core.errors.MagfinError` beyond the
            parameter's allowed range, which turns the difference one-sided.
        pi : float
            Scaled parameter at which to differentiate (dimensionless).
        second : bool
            The second derivative instead of the first.

        Returns
        -------
        float
            The derivative (units of ``fun`` per unit pi, or per unit pi^2).
        """
        scale = max(abs(self.p(pi)), abs(self.dp)) / abs(self.dp)
        h = scale * _EPS ** (0.25 if second else 1 / 3)
        try:
            if second:
                return (fun(pi + h) - 2 * fun(pi) + fun(pi - h)) / h**2
            return (fun(pi + h) - fun(pi - h)) / (2 * h)
        except MagfinError:
            s = 1.0
            try:
                fun(pi + h)
            except MagfinError:
                s = -1.0
            f0, f1, f2 = fun(pi), fun(pi + s * h), fun(pi + 2 * s * h)
            if second:
                return (f0 - 2 * f1 + f2) / h**2
            return s * (-3 * f0 + 4 * f1 - f2) / (2 * h)

    def residual(self, z: Vector) -> tuple[Vector, NDArray[np.float64]]:
        """The branches' system: the scaled force and its Jacobian in (xi, pi).

        Parameters
        ----------
        z : ndarray, shape (2,)
            Scaled point (xi, pi) (dimensionless).

        Returns
        -------
        residual : ndarray, shape (1,)
            F / (k L) (dimensionless).
        jacobian : ndarray, shape (1, 2)
            [F_xi, F_pi] of the scaled force (dimensionless).
        """
        xi, pi = float(z[0]), float(z[1])
        m = self.model(pi)
        g = self.g(xi, pi, 0, m)
        gx = self.g(xi, pi, 1, m)
        gp = self.d_pi(lambda q: self.g(xi, q), pi)
        return np.array([g]), np.array([[gx, gp]])

    def fold_system(self, z: Vector) -> tuple[Vector, NDArray[np.float64]]:
        """A fold's system (F, F_x) = 0 and its Jacobian in (xi, pi).

        Parameters
        ----------
        z : ndarray, shape (2,)
            Scaled point (xi, pi) (dimensionless).

        Returns
        -------
        residual : ndarray, shape (2,)
            (F, F_xi) of the scaled force (dimensionless).
        jacobian : ndarray, shape (2, 2)
            [[F_xi, F_pi], [F_xixi, F_xipi]] (dimensionless).
        """
        xi, pi = float(z[0]), float(z[1])
        m = self.model(pi)
        g0, g1, g2 = (self.g(xi, pi, o, m) for o in (0, 1, 2))
        gp = self.d_pi(lambda q: self.g(xi, q), pi)
        g1p = self.d_pi(lambda q: self.g(xi, q, 1), pi)
        return np.array([g0, g1]), np.array([[g1, gp], [g2, g1p]])

    def fold_residual(self, z: Vector) -> Vector:
        """:meth:`fold_system`'s residual (F, F_xi) alone (dimensionless).

        Parameters
        ----------
        z : ndarray, shape (2,)
            Scaled point (xi, pi) (dimensionless).

        Returns
        -------
        ndarray, shape (2,)
        """
        xi, pi = float(z[0]), float(z[1])
        m = self.model(pi)
        return np.array([self.g(xi, pi, 0, m), self.g(xi, pi, 1, m)])

    def branch_residual(self, z: Vector) -> Vector:
        """:meth:`hessian`'s residual (F_xi, F_pi) alone (dimensionless).

        Parameters
        ----------
        z : ndarray, shape (2,)
            Scaled point (xi, pi) (dimensionless).

        Returns
        -------
        ndarray, shape (2,)
        """
        xi, pi = float(z[0]), float(z[1])
        return np.array([self.g(xi, pi, 1), self.d_pi(lambda q: self.g(xi, q), pi)])

    def hessian(self, z: Vector) -> tuple[Vector, NDArray[np.float64]]:
        """(F_x, F_p) and their Jacobian, the Hessian of F: the branch-point system.

        Parameters
        ----------
        z : ndarray, shape (2,)
            Scaled point (xi, pi) (dimensionless).

        Returns
        -------
        residual : ndarray, shape (2,)
            (F_xi, F_pi) of the scaled force (dimensionless).
        jacobian : ndarray, shape (2, 2)
            The Hessian [[F_xixi, F_xipi], [F_xipi, F_pipi]] (dimensionless).
        """
        xi, pi = float(z[0]), float(z[1])
        m = self.model(pi)
        g1, g2 = self.g(xi, pi, 1, m), self.g(xi, pi, 2, m)
        gp = self.d_pi(lambda q: self.g(xi, q), pi)
        g1p = self.d_pi(lambda q: self.g(xi, q, 1), pi)
        gpp = self.d_pi(lambda q: self.g(xi, q), pi, second=True)
        return np.array([g1, gp]), np.array([[g2, g1p], [g1p, gpp]])

    def outside(self, z: Vector) -> str | None:
        """Whether a point left the search domain (the continuation's stop test).

        Parameters
        ----------
        z : ndarray, shape (2,)
            Scaled point (xi, pi) (dimensionless).

        Returns
        -------
        str or None
            ``"domain"`` when x = L xi lies outside
            :func:`magfin.dynamics.equilibria.search_domain` of ``family(p(pi))``, else None.
        """
        lo, hi = search_domain(self.model(float(z[1])))
        return None if lo < self.length * z[0] < hi else "domain"
