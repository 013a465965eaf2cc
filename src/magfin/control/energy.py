"""Energy pumping: drive the fin's mechanical energy to that of the natural orbit of amplitude A.

The natural orbit released at rest from x* + A has the energy per unit mass E* = V(x* + A)
(J/kg). The law (per unit mass)::

    F_c = sat_{u_max}( gamma v + drag |v| v + rate (E* - E) v / E_s ),
    E = v^2/2 + V(x),  E_s = E* - V(x*)

cancels the model's damping and drag and pumps energy in (or out) in phase with the velocity.
Unsaturated, with the controller's model equal to the plant, ``dE/dt = v (F_c - gamma v - drag
|v| v) = rate (E* - E) v^2 / E_s``: E* - E keeps its sign and |E* - E| never grows (a Lyapunov
function), and on the orbit ``<v^2> ~ E_s`` so it decays at about ``rate`` (s^-1). The limit
orbit is the natural orbit at E*, of amplitude A and the natural frequency, whatever the start
(the fin must move: at rest on the center the law gives nothing, which is why the paper's other
idea, a bias through the bifurcation, starts the oscillation).

The phase is free: the fin rides its own orbit, so this law tracks no x_d(t), and its error
against a reference cosine is meaningless. Its figures are the orbit's amplitude and effort
(:mod:`magfin.studies.controller_comparison`), not the tracking error.

Saturation. Holding the orbit needs the work ``gamma oint v dx + drag oint |v| v dx`` per cycle
(per unit mass; the linear damping's and the drag's); the smallest peak force that supplies it
is a bang-bang ``u sign(v)``, whose work per cycle is ``u 2 (x_r - x_l)`` over the orbit's
travel, so ``u_min = (gamma oint v dx + drag oint |v| v dx) / (2 (x_r - x_l))``
(:func:`holding_accel`; on a harmonic orbit ``(pi/4) gamma_eq omega A``, with the drag's
harmonic-balance equivalent ``gamma_eq = gamma + 8 drag omega A / (3 pi)``). The default limit
(:func:`energy_pump`) is ``margin u_min + start_fraction Det(x*) A``: a margin over the least
force that can hold the orbit, plus an allowance, 5 % of the well's spring force at A, that
starts the undamped fin within a few cycles. With a limit, a large ``rate`` makes the law close
to the bang-bang optimum; the Lyapunov property then holds only where the law is unsaturated.
(Before 0.4.0 u_min counted the linear damping only: in water, where the damping is the drag,
the limit was the start allowance alone and the orbit stalled 37 % short.)

Defaults (rate 200 s^-1 on the paper's design, time-scaled to another plant as ``200 omega0 /
omega0_paper``, :mod:`magfin.control.defaults`; margin 1.05), from
``benchmarks/bench_controllers.py`` (paper design, A = 2 mm, the three starts, 20 periods). At
Q = 0.5 the limit is 40.2 mN (u_min is 36.6 mN) and the worst amplitude error is 0.49 / 0.070 /
0.003 % at rate 100 / 200 / 400 (rate 20 with margin 1.15: 1.27 % at 43.8 mN); 200 is chosen
because the switching of the saturated law costs steps (a run takes ~2x the PID's at 200). At
Q = 0 the limit is the 1.7 mN start allowance. No law holding A = 2 mm at Q = 0.5 on that design
can do with less than u_min's 36.6 mN, i.e. 9,590 turns at 20 mA with the force constant in x;
shaping the force like the coil's G(x) (the current, not the force, bang-bang) would lower that
bound to 8,380 turns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.control.defaults import (
    ENERGY_MARGIN,
    ENERGY_START_FRACTION,
    PAPER_ENERGY_RATE,
    scaled,
    time_scale,
)
from magfin.control.protocol import ScalarLaw
from magfin.core.errors import MagfinError, check_finite
from magfin.dynamics.equilibria import EquilibriumAnalysis
from magfin.dynamics.orbit_loss import holding_accel, orbit_energy
from magfin.physics.energetics import energy, potential, scalar_potential
from magfin.physics.model import Model, determinant

if TYPE_CHECKING:
    from magfin.integrate.closed_loop_laws import KernelLaw

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EnergyPump:
    """Energy pumping to E* with damping compensation; no internal states.

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass): V(x) and gamma (s^-1).
    target_energy : float, J/kg
        E* (J/kg).
    energy_scale : float, J/kg
        E_s = E* - V(x*) (J/kg), > 0: normalises the pumping gain.
    rate : float, s^-1
        Pumping rate (s^-1), > 0: |E* - E| decays at about this rate when unsaturated.
    max_accel : float or None, m s^-2
        Saturation u_max (m s^-2, the force limit over the mass), > 0; None for none.
    compensate : bool
        Add the model's damping and drag, gamma v + drag |v| v (True), or leave all to the
        pumping term.
    n_states : int
        Internal states (0); fixed.
    """

    model: Model
    target_energy: float
    energy_scale: float
    rate: float = 200.0
    max_accel: float | None = None
    compensate: bool = True
    n_states: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "target_energy",
                           check_finite("target_energy", self.target_energy, unit="J/kg"))
        object.__setattr__(self, "energy_scale", check_finite(
            "energy_scale", self.energy_scale, positive=True, unit="J/kg"))
        object.__setattr__(self, "rate", check_finite("rate", self.rate, positive=True,
                                                      unit="s^-1"))
        if self.max_accel is not None:
            object.__setattr__(self, "max_accel", check_finite(
                "max_accel", self.max_accel, positive=True, unit="m s^-2"))

    def initial_state(self, x0: float, v0: float) -> FloatArray:
        """No internal states.

        Parameters
        ----------
        x0 : float, m
            Start position.
        v0 : float, m/s
            Start velocity.

        Returns
        -------
        ndarray, shape (n_states,)
            Empty: the law has no internal states.
        """
        return np.zeros(0)

    def unsaturated(self, x: Any, v: Any) -> Any:
        """gamma v + drag |v| v + rate (E* - E) v / E_s (m s^-2), before the limit.

        Parameters
        ----------
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.

        Returns
        -------
        float or ndarray, m s^-2
            The shape of ``x``.
        """
        gain = self.rate * (self.target_energy - energy(self.model, x, v)) / self.energy_scale
        damp = self.model.gamma + self.model.drag * np.abs(v) if self.compensate else 0.0
        return (damp + gain) * v

    def output(self, t: Any, x: Any, v: Any, z: FloatArray) -> Any:
        """F_c = sat(gamma v + drag |v| v + rate (E* - E) v / E_s) (m s^-2).

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (none).

        Returns
        -------
        float or ndarray, m s^-2
            The control acceleration per unit mass, the shape of ``x``.
        """
        u = self.unsaturated(x, v)
        if self.max_accel is None:
            return u
        return np.clip(u, -self.max_accel, self.max_accel)

    def scalar_law(self) -> ScalarLaw:
        """:meth:`output` in plain floats (no internal states), for the closed loop's inner
        loop (tests/test_scalar_laws.py: the same numbers as ``output``).

        Returns
        -------
        ScalarLaw
            ``law(t, x, v, z) -> (u, dz)`` on floats: t (s), x (m) and v (m/s) give the
            commanded acceleration u (m/s^2); ``z`` and ``dz`` are empty.
        """
        pot = scalar_potential(self.model)
        gamma, drag, comp = self.model.gamma, self.model.drag, self.compensate
        rate, target, scale, lim = self.rate, self.target_energy, self.energy_scale, self.max_accel

        def law(t: float, x: float, v: float, z: list[float]) -> tuple[float, list[float]]:
            gain = rate * (target - (0.5 * v * v + pot(x))) / scale
            u = ((gamma + drag * abs(v) if comp else 0.0) + gain) * v
            if lim is not None:
                u = min(max(u, -lim), lim)
            return u, []
        return law

    def state_derivative(self, t: Any, x: Any, v: Any, z: FloatArray) -> FloatArray:
        """No internal states: shape (0, ...).

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (none).

        Returns
        -------
        ndarray, shape (n_states, ...)
            Shape (0, ...).
        """
        return np.zeros((0, *np.shape(x)))

    def state_scales(self, amplitude: float, omega: float) -> FloatArray:
        """No internal states.

        Parameters
        ----------
        amplitude : float, m
            Orbit amplitude A.
        omega : float, rad/s
            Its angular frequency.

        Returns
        -------
        ndarray, shape (n_states,)
            Empty.
        """
        return np.zeros(0)

    def kernel_law(self) -> KernelLaw | None:
        """This law encoded for the compiled closed loop (:mod:`magfin.integrate.closed_loop`),
        the same numbers as :meth:`output` and :meth:`state_derivative` (its limit included).

        Returns
        -------
        KernelLaw or None
            The law's code and parameter vector; None when the controller's model is not
            the power law.
        """
        from magfin.integrate.closed_loop_laws import energy_law

        return energy_law(self.model, self.target_energy, self.energy_scale, self.rate,
                          self.max_accel, self.compensate)

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters as plain JSON data.

        Returns
        -------
        dict of str to Any
            controller, target_energy and energy_scale (J/kg), rate (s^-1), max_accel (m s^-2),
            compensate.
        """
        return {"controller": "energy", "target_energy": self.target_energy,
                "energy_scale": self.energy_scale, "rate": self.rate,
                "max_accel": self.max_accel, "compensate": self.compensate}


def energy_pump(model: Model, amplitude: float, center: float, *, rate: float | None = None,
                max_accel: float | None = None, margin: float = ENERGY_MARGIN,
                start_fraction: float = ENERGY_START_FRACTION, saturate: bool = True,
                compensate: bool = True,
                analysis: EquilibriumAnalysis | None = None) -> EnergyPump:
    """The energy law for the natural orbit of amplitude A about ``center``, limit by the rule.

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass).
    amplitude : float, m
        A (m), inside the saddle bounds.
    center : float, m
        x* (m), the center of the orbit.
    rate : float or None, s^-1
        Pumping rate (s^-1); default the paper-design 200 s^-1 time-scaled to the plant,
        ``200 omega0 / omega0_paper`` (:mod:`magfin.control.defaults`).
    max_accel : float or None, m s^-2
        Saturation (m s^-2); default ``margin u_min + start_fraction Det(x*) A`` (module notes).
    margin : float
        Factor (>= 1) over the least bang-bang acceleration u_min that holds the orbit.
    start_fraction : float
        Start-up allowance as a fraction (>= 0) of the well's spring force Det(x*) A.
    saturate : bool
        False: no limit at all (``max_accel``, ``margin`` and ``start_fraction`` unused).
    compensate : bool
        Cancel the model's damping and drag, gamma v + drag |v| v.
    analysis : EquilibriumAnalysis or None
        ``analyse(model.replace(gamma=0))`` if at hand.

    Returns
    -------
    EnergyPump
    """
    a = check_finite("amplitude", amplitude, positive=True, unit="m")
    e_star = orbit_energy(model, center, a)
    e_s = e_star - float(potential(model, center))
    if rate is None:
        rate = scaled(PAPER_ENERGY_RATE, "rate", time_scale(model, center))
    if not saturate:
        return EnergyPump(model, e_star, e_s, rate, None, compensate)
    if max_accel is None:
        margin = check_finite("margin", margin, positive=True)
        if margin < 1:
            raise MagfinError("margin", margin, "a factor >= 1 over the least holding force")
        start_fraction = check_finite("start_fraction", start_fraction, nonnegative=True)
        u_min = holding_accel(model, a, analysis=analysis)
        max_accel = margin * u_min + start_fraction * float(determinant(model, center)) * a
    return EnergyPump(model, e_star, e_s, rate, max_accel, compensate)
