"""The flexible fin's motion in time on n modes, the magnets' force kept nonlinear.

:mod:`magfin.structure.flexible_fin` gives the fin (the span between its supports and the thrust
section beyond) as one Euler–Bernoulli FE structure with the fluid's added mass on it, but
linear: the magnets enter as a describing-function spring. Here the structure is reduced on
``n`` Ritz vectors ``Phi`` (the free degrees of freedom move as ``Phi q``) and integrated in
time. Lagrange's equations on the modal coordinates ``q`` (n) give (Rayleigh–Ritz; e.g.
L. Meirovitch, *Fundamentals of Vibrations*, 2001, sections 7.4 and 8.5)::

    M_q q'' + C_q q' + K_q q = b F_m(b^T q) + sum_s phi_s f_s + b u(t)

    M_q = Phi^T (M + M_a) Phi          structure and the fluid's added mass (3-D panels or strips)
    K_q = Phi^T K_beam Phi             the beam alone, the magnets excluded
    b   = Phi^T N(y)^T                 the magnet node's deflection per coordinate: x = b^T q
    F_m(x)                             the magnets' force at the magnet (N), the design's law
    f_s = -1/2 rho C_d,s w_s |v_s| v_s h_s    Morison drag of strip s (length h_s) at its own
                                       velocity v_s = phi_s^T q', phi_s its deflection per q

``F_m`` is the model's own (:func:`magfin.physics.model.scalar_acceleration` less the spring,
times the mass the model's constants are per): nothing of the force law is derived again. Each
strip's C_d is the one-coordinate model's law (:func:`magfin.fluid.plate_drag.
plate_drag_coefficient` at the strip's KC = 2 pi A_ref |phi_ref|/w, A_ref the fluid's reference
amplitude and phi_ref the reference shape, 1 at the magnet), fixed in time like the one
constant beta of the one-coordinate model, but applied to each strip's own velocity. The
material's loss factor eta enters as the equivalent viscous damping of each linearised mode at
its own frequency (:mod:`magfin.structure.material_damping`, Nashif et al. 1985)::

    C_q = M_q V diag(eta kappa_i/omega_i) V^T M_q,   kappa_i = V_i^T K_q V_i

with ``V`` the mass-normalised modes of ``(K_q + k_0 b b^T, M_q)`` (the magnets linearised at the
center, stiffness k_0): one mode on the static shape gives ``eta K/omega_0``, the one-coordinate
model's ``m gamma_s``. With one vector, the static shape, the whole system is the one-coordinate
:class:`~magfin.physics.model.Model` (K, its Rayleigh–Ritz mass, its strip drag; tested).
:func:`magfin.structure.modal_reduction.modal_fin` builds the reduced fin from the FE structure.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from magfin.core.errors import MagfinError, check_finite
from magfin.physics.energetics import potential
from magfin.physics.force_parts import describing_stiffness
from magfin.physics.model import Model, scalar_acceleration

FloatArray = NDArray[np.floating[Any]]

BASES = ("modes", "static")
START_SHAPES = ("static", "mode", "amplitude")


@dataclass(frozen=True)
class ModalFin:
    """The flexible fin reduced on n vectors, ready to integrate in time (SI).

    Parameters
    ----------
    mass, stiffness, damping : ndarray, shape (n, n), kg, N/m, N s/m
        M_q (kg), K_q (N/m, beam only) and C_q (N s/m), (n, n), referred to the coordinates.
    magnet_row, tip_row : ndarray, shape (n,)
        b and the trailing edge's deflection per coordinate (-), (n,).
    strip_rows : ndarray, shape (p, n)
        Each drag strip's deflection per coordinate (-), (p, n).
    strip_drag : ndarray, shape (p,), kg/m
        1/2 rho C_d,s w_s h_s of each strip (kg/m), (p,): its force is ``-strip_drag |v| v``.
    model : Model
        The conservative model whose magnets' law gives F_m (its constants per ``force_mass``).
    force_mass : float, kg
        The mass the model's constants are per: ``F_m(x) = force_mass * f(x)``.
    magnet_stiffness : float, N/m
        k_0 = -dF_m/dx at this structure's center (N/m; negative where the magnets soften).
    center : float, m
        The magnet's equilibrium x_c (m) on this structure: ``x = F_m(x) / K_eff``.
    center_q : ndarray, shape (n,)
        The coordinates there (n,).
    basis : str
        "modes" (the lowest linear modes) or "static" (the static shape, then modes).
    vectors : ndarray, shape (d, n)
        The Ritz vectors on the beam's free degrees of freedom, (d, n).
    """

    mass: FloatArray
    stiffness: FloatArray
    damping: FloatArray
    magnet_row: FloatArray
    tip_row: FloatArray
    strip_rows: FloatArray
    strip_drag: FloatArray
    model: Model
    force_mass: float
    magnet_stiffness: float
    center: float
    center_q: FloatArray
    basis: str
    vectors: FloatArray

    @property
    def n_modes(self) -> int:
        """n, the coordinates."""
        return len(self.magnet_row)

    def magnet_potential(self, x: float) -> float:
        """U_m(x) (J) with ``-dU_m/dx = F_m`` and U_m(0) = 0.

        Parameters
        ----------
        x : float, m
            The magnet's displacement.

        Returns
        -------
        float, J
            U_m(x).
        """
        return self.force_mass * (float(potential(self.model, x)) - 0.5 * self.model.k * x * x)

    def linear_frequencies(self, magnets: bool = True) -> FloatArray:
        """Frequencies (Hz) of ``(K_q + k_0 b b^T, M_q)``, or of ``(K_q, M_q)`` without the
        magnets.

        Parameters
        ----------
        magnets : bool
            Include the magnets' linearised spring k_0.

        Returns
        -------
        ndarray, shape (n,), Hz
            The n linear frequencies, ascending.
        """
        k = self.stiffness + (self.magnet_stiffness * np.outer(self.magnet_row, self.magnet_row)
                              if magnets else 0.0)
        lam = scipy.linalg.eigh(k, self.mass, eigvals_only=True)
        return np.asarray(np.sqrt(np.maximum(lam, 0.0)) / (2 * math.pi))

    def static_shape(self) -> FloatArray:
        """Coordinates (n,) of the least-strain shape with the magnet at x = 1: K_q^-1 b scaled
        (the beam's static shape under a point load at the magnet, within the basis).

        Returns
        -------
        ndarray, shape (n,)
            The shape's coordinates, ``b^T q = 1``.
        """
        s = np.linalg.solve(self.stiffness, self.magnet_row)
        return np.asarray(s / float(self.magnet_row @ s))

    def describing_stiffness(self, amplitude: float) -> float:
        """The magnets' first-harmonic stiffness (N/m) for ``x = x_c + A cos th`` about this
        structure's center: ``-(1/(pi A)) ∫ F_m cos th dth``
        (:func:`magfin.physics.force_parts.describing_stiffness`); k_0 at A = 0.

        Parameters
        ----------
        amplitude : float, m
            A, >= 0.

        Returns
        -------
        float, N/m
            The describing-function stiffness.
        """
        a = check_finite("amplitude", amplitude, nonnegative=True, unit="m")
        if a == 0:
            return self.magnet_stiffness
        return self.force_mass * describing_stiffness(self.model, self.center, a)

    def mode_shape(self, amplitude: float = 0.0) -> FloatArray:
        """Coordinates (n,) of the first mode, 1 at the magnet, of the structure with the
        magnets' spring at A (m): linearised at A = 0, their describing function beyond.

        Parameters
        ----------
        amplitude : float, m
            A, >= 0.

        Returns
        -------
        ndarray, shape (n,)
            The first mode's coordinates, ``b^T q = 1``.
        """
        k = self.stiffness + self.describing_stiffness(amplitude) * np.outer(self.magnet_row,
                                                                              self.magnet_row)
        lam, v = scipy.linalg.eigh(k, self.mass, subset_by_index=[0, 0])
        if lam[0] <= 0:
            raise MagfinError("amplitude", amplitude, "an amplitude at which the fin still "
                              "oscillates about its center")
        return np.asarray(v[:, 0] / float(self.magnet_row @ v[:, 0]))

    def energy(self, state: FloatArray) -> float:
        """Kinetic + strain + magnetic potential energy (J) of a state (q, q') (2n,).

        Parameters
        ----------
        state : ndarray, shape (2n,)
            The coordinates q and their rates q' (per s).

        Returns
        -------
        float, J
            The total energy.
        """
        n = self.n_modes
        q, qd = state[:n], state[n:]
        return float(0.5 * qd @ self.mass @ qd + 0.5 * q @ self.stiffness @ q
                     + self.magnet_potential(float(self.magnet_row @ q)))

    def rhs_function(self, *, drag: bool = True, damping: bool = True, magnets: bool = True,
                     force: Callable[[float], float] | None = None
                     ) -> Callable[[float, FloatArray], FloatArray]:
        """d(q, q')/dt of the equations of motion (module docstring), with terms switched off
        as asked.

        Parameters
        ----------
        drag, damping, magnets : bool
            Keep the strips' drag, the material damping, the magnets' force.
        force : callable or None
            Input force u(t) (N) at the magnet node, t in s, or None.

        Returns
        -------
        callable
            ``rhs(t, y)``: t (s), y = (q, q') (2n,) to dy/dt (2n,).
        """
        n = self.n_modes
        minv = np.linalg.inv(self.mass)
        # the linear part as one first-order matrix: d(q, q')/dt = lin (q, q') + forces
        lin = np.zeros((2 * n, 2 * n))
        lin[:n, n:] = np.eye(n)
        lin[n:, :n] = -(minv @ self.stiffness)
        if damping:
            lin[n:, n:] = -(minv @ self.damping)
        mb = minv @ self.magnet_row
        b = self.magnet_row
        accel = scalar_acceleration(self.model)
        k, fm = self.model.k, self.force_mass
        rows, cd = self.strip_rows, self.strip_drag
        mr = minv @ rows.T  # (n, p)
        use_drag = drag and bool(np.any(cd > 0))

        def rhs(t: float, y: FloatArray) -> FloatArray:
            out = lin @ y
            f = 0.0
            if magnets:
                x = float(b @ y[:n])
                f = fm * (accel(x, 0.0) + k * x)
            if force is not None:
                f += float(force(t))
            if f:
                out[n:] += mb * f
            if use_drag:
                v = rows @ y[n:]
                out[n:] -= mr @ (cd * np.abs(v) * v)
            return out
        return rhs

    def start(self, x0: float, shape: str = "static") -> FloatArray:
        """The state (2n,) at rest with the magnet at x0 (m): the center plus ``x0 - x_c`` times
        the static shape (``"static"``), the first linearised mode (``"mode"``) or the first
        mode with the magnets' describing-function spring at ``A = |x0 - x_c|``
        (``"amplitude"``: the harmonic-balance shape of the orbit, nearest to one nonlinear
        mode).

        Parameters
        ----------
        x0 : float, m
            The magnet's start.
        shape : str
            ``"static"``, ``"mode"`` or ``"amplitude"``.

        Returns
        -------
        ndarray, shape (2n,)
            The state (q, q'), q' = 0.
        """
        if shape not in START_SHAPES:
            raise MagfinError("shape", shape, 'one of "static", "mode", "amplitude"')
        x0 = check_finite("x0", x0, unit="m")
        s = (self.static_shape() if shape == "static" else self.mode_shape() if shape == "mode"
             else self.mode_shape(abs(x0 - self.center)))
        q0 = self.center_q + (x0 - self.center) * s
        return np.concatenate([q0, np.zeros(self.n_modes)])

    def simulate(self, x0: float, duration: float, *, shape: str = "static", drag: bool = True,
                 damping: bool = True, magnets: bool = True,
                 force: Callable[[float], float] | None = None, samples: int = 2000,
                 rtol: float = 1e-10, atol: float | None = None) -> ModalResponse:
        """Integrate from rest at the magnet displacement x0 (m) for ``duration`` (s).

        Parameters
        ----------
        x0 : float, m
            The magnet's start (:meth:`start`).
        duration : float, s
            Time span, > 0.
        shape : str
            The start's shape, "static", "mode" or "amplitude" (:meth:`start`).
        drag, damping, magnets : bool
            Keep the strips' drag, the material damping, the magnets' force.
        force : callable or None
            Input force u(t) (N) at the magnet node, t in s, or None.
        samples : int
            Output times (>= 2), evenly spaced.
        rtol, atol : float
            DOP853 tolerances (atol in the coordinates' units, default rtol x |x0| x 1e-3).

        Returns
        -------
        ModalResponse
            The magnet's and trailing edge's motion (m) and the states at ``samples`` times (s).
        """
        t_end = check_finite("duration", duration, positive=True, unit="s")
        y0 = self.start(x0, shape)
        scale = max(abs(x0 - self.center), abs(x0), 1e-9)
        rhs = self.rhs_function(drag=drag, damping=damping, magnets=magnets, force=force)
        b = self.magnet_row

        def crossing(t: float, y: FloatArray) -> float:
            return float(b @ y[:self.n_modes]) - self.center

        t = np.linspace(0.0, t_end, max(2, int(samples)))
        sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", t_eval=t, rtol=rtol,
                        atol=scale * 1e-3 * rtol if atol is None else atol, events=crossing)
        if sol.status != 0:
            raise MagfinError("simulate", sol.message, "an integration that reaches its end "
                              "(the fin magnet stays between the magnets)")
        q = sol.y[:self.n_modes]
        return ModalResponse(t=sol.t, x=b @ q, tip=self.tip_row @ q, states=sol.y,
                             crossings=np.asarray(sol.t_events[0]), center=self.center,
                             tip_center=float(self.tip_row @ self.center_q))


@dataclass(frozen=True)
class ModalResponse:
    """A time history of the n-mode fin (SI).

    Parameters
    ----------
    t, x, tip : ndarray, shape (k,), s, m, m
        Times (s), the magnet's and the trailing edge's displacements (m).
    states : ndarray, shape (2n, k)
        (q, q') at those times.
    crossings : ndarray, s
        Times (s) the magnet passes its center (either way).
    center, tip_center : float, m
        The magnet's and the trailing edge's equilibrium (m).
    """

    t: FloatArray
    x: FloatArray
    tip: FloatArray
    states: FloatArray
    crossings: FloatArray
    center: float
    tip_center: float

    def frequency_hz(self) -> float:
        """1/period (Hz) from the center crossings: two per period, first to last.

        Returns
        -------
        float, Hz
            The mean frequency over the run.
        """
        c = self.crossings[self.crossings > 0]
        if len(c) < 3:
            raise MagfinError("duration", float(self.t[-1]), "a run of at least one period")
        return float((len(c) - 1) / (2 * (c[-1] - c[0])))

    def amplitudes(self) -> tuple[float, float]:
        """Half the peak-to-peak motion of the magnet and of the trailing edge (m).

        Returns
        -------
        tuple of float, m
            The magnet's and the trailing edge's amplitudes.
        """
        return (float(0.5 * (np.max(self.x) - np.min(self.x))),
                float(0.5 * (np.max(self.tip) - np.min(self.tip))))

    def to_dict(self) -> dict[str, Any]:
        """The history as plain JSON data.

        Returns
        -------
        dict of str to Any
            Times (s), displacements, center and amplitudes (m).
        """
        a, te = self.amplitudes()
        return {"t": self.t.tolist(), "x": self.x.tolist(), "tip": self.tip.tolist(),
                "center": self.center, "magnet_amplitude": a, "trailing_edge_amplitude": te}
