"""An adaptive-frequency oscillator (Righetti, Buchli & Ijspeert 2006) that learns the orbit's
frequency online and drives the fin at it, with the amplitude regulated.

The oscillator is Righetti's adaptive phase oscillator, fed with the fin's normalised position
s = (x - x*)/A::

    phi'   = omega_h - coupling s sin(phi)
    omega_h' =       - coupling s sin(phi)

For s = cos(omega_F t) the averaged dynamics of psi = phi - omega_F t and of omega_h - omega_F are
``psi' = (omega_h - omega_F) - (coupling/2) sin psi``, ``omega_h' = -(coupling/2) sin psi``: phi
locks onto the fin's phase (psi -> 0) and omega_h converges to omega_F; linearised, the error
obeys ``y'' + (coupling/2) y' + (coupling/2) y = 0``, critically damped at coupling = 8 s^-1
(the default, rate 2 s^-1). Averaging needs coupling/2 well below omega_F; the neglected terms
make omega_h ripple at 2 omega_F by about coupling/4 rad/s about its mean.

The drive is in phase with the oscillator's velocity, ``F_c = -g sin(phi)``: with phi locked to
the fin's phase it is in phase with v, the resonant drive, which changes the orbit's energy and
not its frequency. The drive's size g is a PI law on the amplitude error::

    g = k_a (A - a) + h,   h' = k_h (A - a),   a = sqrt((x - x*)^2 + (v / omega_h)^2)

Averaged over a cycle of a near-harmonic orbit ``a' = g/(2 omega) - gamma a/2``, so with
``k_a = 4 lambda omega_0``, ``k_h = 2 lambda^2 omega_0`` the amplitude error is critically damped
at ``lambda`` (s^-1, the ``amplitude_rate``, default 2 s^-1), and h learns the damping's need
``gamma omega A`` without a model of it. omega_0 is the initial frequency guess, by default the
small-amplitude frequency sqrt(Det(x*)): the law needs neither a frequency table nor the damping,
only the center x* and A. ``max_accel`` optionally limits |F_c|.

The amplitude a is read near the turning points: h integrates the error weighted by
``cos(phi)^(2 n) / mean`` (``turning_power`` n, default 4), where a = |x - x*| to second order,
so the anharmonic orbit's ripple in a does not bias the amplitude (unweighted, n = 0, the paper's
orbit settles 1.2 % short of A at Q = 0; weighted, 0.2 % long).

Defaults (coupling 8 s^-1, amplitude_rate 4 s^-1 on the paper's design; ``make_controller``
time-scales both to another plant by ``s = omega0 / omega0_paper``, :mod:`magfin.control.defaults`,
since both are rates against the orbit's own), from ``benchmarks/bench_controllers.py``
(paper design, A = 2 mm, three starts, 20 periods): with amplitude_rate 2 the amplitude is still
3.9 % short after 20 periods at Q = 0.5 (peak 46.3 mN, 7.5 mN at Q = 0); with 4 it is within
0.28 % (peak 48.2 mN, 13.6 mN at Q = 0). The learned frequency settles slowly under heavy damping
(the resonance is broad, so the phase signal that moves omega_h is small): 2.069 Hz after 30
periods at Q = 0.5 against the natural 2.056 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import check_finite

if TYPE_CHECKING:
    from magfin.integrate.closed_loop_laws import KernelLaw

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class AdaptiveOscillator:
    """Righetti's adaptive phase oscillator driving the fin; states (phi, omega_h, h).

    Parameters
    ----------
    center : float, m
        x* (m), the center of the orbit.
    amplitude : float, m
        A (m), > 0.
    omega0 : float, rad/s
        Initial frequency guess omega_h(0) (rad/s), > 0.
    coupling : float, s^-1
        Coupling strength of the oscillator to the fin (s^-1), > 0.
    amplitude_rate : float, s^-1
        lambda (s^-1), > 0: rate of the amplitude loop.
    max_accel : float or None, m s^-2
        Limit on |F_c| (m s^-2), > 0; None for none.
    turning_power : int
        n of the turning-point weight cos(phi)^(2 n) / mean (module docstring); 0: unweighted.
    n_states : int
        Internal states (3: phi, omega_h, h); fixed.
    """

    center: float
    amplitude: float
    omega0: float
    coupling: float = 8.0
    amplitude_rate: float = 4.0
    max_accel: float | None = None
    turning_power: int = 4
    n_states: int = 3

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", check_finite("center", self.center, unit="m"))
        for name, unit in (("amplitude", "m"), ("omega0", "rad/s"), ("coupling", "s^-1"),
                           ("amplitude_rate", "s^-1")):
            object.__setattr__(self, name, check_finite(name, getattr(self, name),
                                                        positive=True, unit=unit))
        if self.max_accel is not None:
            object.__setattr__(self, "max_accel", check_finite(
                "max_accel", self.max_accel, positive=True, unit="m s^-2"))

    @property
    def k_a(self) -> float:
        """Proportional amplitude gain 4 lambda omega_0 (s^-2)."""
        return 4 * self.amplitude_rate * self.omega0

    @property
    def k_h(self) -> float:
        """Integral amplitude gain 2 lambda^2 omega_0 (s^-3)."""
        return 2 * self.amplitude_rate**2 * self.omega0

    def initial_state(self, x0: float, v0: float) -> FloatArray:
        """phi(0) the phase-plane angle of the start, omega_h(0) = omega0, h(0) = 0.

        Parameters
        ----------
        x0 : float, m
            Start position.
        v0 : float, m/s
            Start velocity.

        Returns
        -------
        ndarray, shape (n_states,)
            (phi (rad), omega_h (rad/s), h (m s^-2)).
        """
        phi = math.atan2(-v0 / self.omega0 + 0.0, x0 - self.center)
        return np.array([phi, self.omega0, 0.0])

    def _amplitude_error(self, x: Any, v: Any, omega_h: Any) -> Any:
        return self.amplitude - np.sqrt((x - self.center) ** 2 + (v / omega_h) ** 2)

    def output(self, t: Any, x: Any, v: Any, z: FloatArray) -> Any:
        """F_c = -(k_a (A - a) + h) sin(phi) (m s^-2), limited to max_accel.

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (phi rad, omega_h rad/s, h m s^-2).

        Returns
        -------
        float or ndarray, m s^-2
            The control acceleration per unit mass, the shape of ``x``.
        """
        phi, omega_h, h = z[0], z[1], z[2]
        u = -(self.k_a * self._amplitude_error(x, v, omega_h) + h) * np.sin(phi)
        if self.max_accel is None:
            return u
        return np.clip(u, -self.max_accel, self.max_accel)

    def state_derivative(self, t: Any, x: Any, v: Any, z: FloatArray) -> FloatArray:
        """(phi', omega_h', h') (rad/s, rad/s^2, m/s^3).

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (phi rad, omega_h rad/s, h m s^-2).

        Returns
        -------
        ndarray, shape (n_states, ...)
            (phi', omega_h', h') in rad/s, rad/s^2, m/s^3.
        """
        phi, omega_h = z[0], z[1]
        pull = self.coupling * (x - self.center) / self.amplitude * np.sin(phi)
        n = self.turning_power
        weight = np.cos(phi) ** (2 * n) / (math.comb(2 * n, n) / 4**n)
        return np.stack([omega_h - pull, -pull,
                         self.k_h * weight * self._amplitude_error(x, v, omega_h)]).astype(float)

    def state_scales(self, amplitude: float, omega: float) -> FloatArray:
        """Sizes per unit A (the loop's convention): phi ~ 1 rad, omega_h ~ omega, h ~ omega^2 A.

        Parameters
        ----------
        amplitude : float, m
            Orbit amplitude A.
        omega : float, rad/s
            Its angular frequency.

        Returns
        -------
        ndarray, shape (n_states,)
            (1/A, omega/A, omega^2), in the loop's per-unit-A convention.
        """
        return np.array([1.0 / amplitude, omega / amplitude, omega**2])

    def kernel_law(self) -> KernelLaw | None:
        """This law encoded for the compiled closed loop (:mod:`magfin.integrate.closed_loop`),
        the same numbers as :meth:`output` and :meth:`state_derivative` (its limit included).

        Returns
        -------
        KernelLaw or None
            The law's code and parameter vector.
        """
        from magfin.integrate.closed_loop_laws import afo_law

        return afo_law(self.center, self.amplitude, self.k_a, self.k_h, self.coupling,
                       self.max_accel, self.turning_power)

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters as plain JSON data.

        Returns
        -------
        dict of str to Any
            controller, center and amplitude (m), omega0 (rad/s), coupling, amplitude_rate, k_a,
            k_h, max_accel (m s^-2).
        """
        return {"controller": "afo", "center": self.center, "amplitude": self.amplitude,
                "omega0": self.omega0, "coupling": self.coupling,
                "amplitude_rate": self.amplitude_rate, "k_a": self.k_a, "k_h": self.k_h,
                "max_accel": self.max_accel}
