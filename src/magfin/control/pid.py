"""The paper's PID, as a :class:`~magfin.control.protocol.Controller`.

The controlled equation (paper, section "Actuation and Control"), per unit mass::

    F_c = kp e + kd e' + ki z,   z' = e,   e = x_d - x

with the reference's exact derivative in ``e'`` (no numerical differentiation). Gains are per unit
mass: kp (s^-2), ki (s^-3), kd (s^-1).

Default gains. The paper gives none. :data:`DEFAULT_GAINS` = (kp 300 s^-2, ki 0, kd 150 s^-1)
is the tuning for the paper's design; on another plant the defaults
(:func:`magfin.control.defaults.pid_gains`, used by ``make_controller`` and the CLI) are these
time-scaled to its small-amplitude frequency: ``kp = 300 s^2``, ``kd = 150 s`` with
``s = omega0 / omega0_paper`` (omega0 = sqrt(Det(x*)), 14.35 rad/s on the paper's design), i.e.
``kp = 1.457 omega0^2``, ``kd = 10.45 omega0``. The tuning comes from the sweep in
``benchmarks/bench_control.py`` (paper design, A = 2 mm, the three starts):

- Q = 0: steady max error 4.9 um (0.25 % of A), settled to 2 % of A within 1.1 s, peak force
  25 mN, all of it the start-up kick kp |x(0) - A| of the 0.5 A start (m 300 s^-2 1 mm = 25 mN).
- Q = 0.2: 107 um (5 % of A), 27 mN; Q = 0.5: 245 um (12 %), 47 mN.

The damping is cancelled mainly by kd (the needed force is in phase with the velocity), which,
unlike kp, gives no kick at a start at rest; a larger kp only raises the kick (kp = 1000: 84 mN)
for little gain in tracking. kd = 300 halves the damped errors but doubles the settling time at
Q = 0. The integral term is off by default: the reference already oscillates about the center, so
there is no offset for it to remove, and it adds a slow mode (pole near -ki/(k + kp)) that keeps
the start-up error for many periods (ki = 50 s^-3: 36 um instead of 4.9 um at Q = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.control.protocol import ScalarLaw
from magfin.control.reference import Reference
from magfin.core.errors import check_finite

if TYPE_CHECKING:
    from magfin.integrate.closed_loop_laws import KernelLaw

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PIDGains:
    """PID gains per unit mass, all >= 0.

    Parameters
    ----------
    kp : float, s^-2
        Proportional gain (s^-2).
    ki : float, s^-3
        Integral gain (s^-3).
    kd : float, s^-1
        Derivative gain (s^-1).
    """

    kp: float
    ki: float
    kd: float

    def __post_init__(self) -> None:
        for name, unit in (("kp", "s^-2"), ("ki", "s^-3"), ("kd", "s^-1")):
            object.__setattr__(self, name, check_finite(name, getattr(self, name),
                                                        nonnegative=True, unit=unit))

    def scaled(self, factor: float) -> PIDGains:
        """All three gains times ``factor``.

        Parameters
        ----------
        factor : float, -
            Multiplier.

        Returns
        -------
        PIDGains
        """
        return PIDGains(self.kp * factor, self.ki * factor, self.kd * factor)

    def to_dict(self) -> dict[str, float]:
        """The gains as plain JSON data.

        Returns
        -------
        dict of str to float
            kp (s^-2), ki (s^-3), kd (s^-1).
        """
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd}


#: The paper-design tuning (:mod:`magfin.control.defaults` time-scales it to another plant).
DEFAULT_GAINS = PIDGains(kp=300.0, ki=0.0, kd=150.0)


@dataclass(frozen=True)
class PID:
    """The paper's PID tracking ``reference``; one internal state, z = integral of e dt (m s).

    Parameters
    ----------
    gains : PIDGains
        Gains per unit mass.
    reference : Reference
        What to track.
    n_states : int
        Internal states (1: the error integral); fixed.
    """

    gains: PIDGains
    reference: Reference
    n_states: int = 1

    def initial_state(self, x0: float, v0: float) -> FloatArray:
        """z(0) = 0.

        Parameters
        ----------
        x0 : float, m
            Start position.
        v0 : float, m/s
            Start velocity.

        Returns
        -------
        ndarray, shape (n_states,)
            [0.0]: the error integral (m s).
        """
        return np.zeros(1)

    def output(self, t: Any, x: Any, v: Any, z: FloatArray) -> Any:
        """F_c = kp e + kd e' + ki z (m s^-2).

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (the error integral, m s).

        Returns
        -------
        float or ndarray, m s^-2
            The control acceleration per unit mass, the shape of ``x``.
        """
        g, ref = self.gains, self.reference
        return (g.kp * (ref.position(t) - x) + g.kd * (ref.velocity(t) - v) + g.ki * z[0])

    def state_derivative(self, t: Any, x: Any, v: Any, z: FloatArray) -> FloatArray:
        """z' = e.

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (the error integral, m s).

        Returns
        -------
        ndarray, shape (n_states, ...)
            The tracking error e (m).
        """
        return np.asarray([self.reference.position(t) - x], dtype=float)

    def scalar_law(self) -> ScalarLaw:
        """:meth:`output` and :meth:`state_derivative` at one state, in plain floats (the closed
        loop's inner loop, :func:`magfin.control.loop.closed_loop_rhs`).

        Returns
        -------
        callable
            (t, x, v, z) -> (F_c (m s^-2), dz/dt), plain floats.
        """
        kp, ki, kd = self.gains.kp, self.gains.ki, self.gains.kd
        ref = self.reference
        center, amplitude, omega, phase = ref.center, ref.amplitude, ref.omega, ref.phase
        rate = -amplitude * omega
        cos, sin = math.cos, math.sin

        def law(t: float, x: float, v: float, z: list[float]) -> tuple[float, list[float]]:
            s = omega * float(t) + phase  # the solver's t is a numpy scalar: slower arithmetic
            e = center + amplitude * cos(s) - x
            return kp * e + kd * (rate * sin(s) - v) + ki * z[0], [e]
        return law

    def kernel_law(self) -> KernelLaw | None:
        """This law encoded for the compiled closed loop (:mod:`magfin.integrate.closed_loop`),
        the same numbers as :meth:`output` and :meth:`state_derivative`.

        Returns
        -------
        KernelLaw or None
            The law's code and parameter vector.
        """
        from magfin.integrate.closed_loop_laws import pid_law

        r, g = self.reference, self.gains
        return pid_law(r.center, r.amplitude, r.omega, r.phase, g.kp, g.ki, g.kd)

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters as plain JSON data.

        Returns
        -------
        dict of str to Any
            controller and the gains kp (s^-2), ki (s^-3), kd (s^-1).
        """
        return {"controller": "pid", **self.gains.to_dict()}
