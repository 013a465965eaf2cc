"""Feedback linearisation: cancel the magnets, the spring and the damping, then track linearly.

The law (per unit mass) is::

    F_c = -F(x) + gamma v + x_d'' + kp e + kd e',   e = x_d - x

so that with the controller's model equal to the plant the closed loop is ``x'' = x_d'' + kp e +
kd e'``: the error obeys the linear, time-invariant ``e'' + kd e' + kp e = 0`` whatever the
magnets, from any start inside the well.

Default gains (:func:`default_linear_gains`): ``kp = omega^2``, ``kd = 2 omega`` with omega the
reference's angular frequency, a critically damped error at the orbit's own frequency. The
choice kp = omega^2 also makes the start-up kick small: at a start at rest the law gives
``kp e(0) - F(x0) - omega^2 (x_d(0) - x*)``, and for x_d(0) = x* + A, x0 = x* + s A the spring-like
terms nearly cancel (``-F(x0) ~ Det(x*) s A`` against ``omega^2 (1 - s) A``). Measured
(``benchmarks/bench_controllers.py``, paper design, A = 2 mm, three starts): peak force 10.8 mN at
Q = 0 and 49.1 mN at Q = 0.5 (kp 300, kd 150: 15.9 and 56.4 mN), amplitude settled to 1 % in
0.49 s. The law trusts its model: with the plant's magnet constants 10 % above the model's the
steady amplitude is 0.55 % short.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.control.feedforward import model_acceleration, reference_acceleration
from magfin.control.reference import Reference
from magfin.core.errors import check_finite
from magfin.physics.model import Model

if TYPE_CHECKING:
    from magfin.integrate.closed_loop_laws import KernelLaw

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LinearGains:
    """Gains of the linear error dynamics e'' + kd e' + kp e = 0, per unit mass.

    Parameters
    ----------
    kp : float, s^-2
        Stiffness of the error (s^-2), > 0.
    kd : float, s^-1
        Damping of the error (s^-1), > 0.
    """

    kp: float
    kd: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", check_finite("kp", self.kp, positive=True, unit="s^-2"))
        object.__setattr__(self, "kd", check_finite("kd", self.kd, positive=True, unit="s^-1"))

    def to_dict(self) -> dict[str, float]:
        """The gains as plain JSON data.

        Returns
        -------
        dict of str to float
            kp (s^-2) and kd (s^-1).
        """
        return {"kp": self.kp, "kd": self.kd}


def default_linear_gains(omega: float) -> LinearGains:
    """kp = omega^2, kd = 2 omega: critically damped error at ``omega`` (rad/s).

    Parameters
    ----------
    omega : float, rad/s
        The error dynamics' natural frequency, > 0.

    Returns
    -------
    LinearGains
    """
    omega = check_finite("omega", omega, positive=True, unit="rad/s")
    return LinearGains(kp=omega**2, kd=2 * omega)


@dataclass(frozen=True)
class Linearizing:
    """Feedback linearisation with a linear tracking law; no internal states.

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass): F(x) and gamma (s^-1) are cancelled.
    reference : Reference
        What to track.
    gains : LinearGains or None
        The linear law's gains; default :func:`default_linear_gains` at the reference frequency.
    n_states : int
        Internal states (0); fixed.
    """

    model: Model
    reference: Reference
    gains: LinearGains | None = None
    n_states: int = 0

    @property
    def linear_gains(self) -> LinearGains:
        """The gains in use."""
        return default_linear_gains(self.reference.omega) if self.gains is None else self.gains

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

    def output(self, t: Any, x: Any, v: Any, z: FloatArray) -> Any:
        """F_c = -a(x, v) + x_d'' + kp e + kd e' (m s^-2), a the plant's free acceleration
        (F - gamma v - drag |v| v, :func:`magfin.physics.model.acceleration`).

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
        g, ref, m = self.linear_gains, self.reference, self.model
        return (-model_acceleration(m, x, v) + reference_acceleration(ref, t)
                + g.kp * (ref.position(t) - x) + g.kd * (ref.velocity(t) - v))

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
        the same numbers as :meth:`output` and :meth:`state_derivative`.

        Returns
        -------
        KernelLaw or None
            The law's code and parameter vector; None when the controller's model is not
            the power law.
        """
        from magfin.integrate.closed_loop_laws import linearizing_law

        r, g = self.reference, self.linear_gains
        return linearizing_law(r.center, r.amplitude, r.omega, r.phase, g.kp, g.kd, self.model)

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters as plain JSON data.

        Returns
        -------
        dict of str to Any
            controller and the gains kp (s^-2), kd (s^-1).
        """
        return {"controller": "linearizing", **self.linear_gains.to_dict()}
