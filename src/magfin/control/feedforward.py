"""The PID plus the model's inverse dynamics along the reference, so the feedback only corrects.

Along the reference x_d = x* + A cos(omega t + phi) the fin obeys the model (per unit mass)
exactly when the control supplies the inverse dynamics::

    u_ff(t) = x_d'' - F(x_d) + gamma x_d',   x_d'' = -omega^2 (x_d - x*)

(:func:`inverse_dynamics`). The law is ``F_c = u_ff + kp e + kd e' + ki z`` with the PID of
:mod:`magfin.control.pid` on e = x_d - x. Started on the reference (x(0) = x_d(0),
v(0) = x_d'(0)) with the controller's model equal to the plant, e stays 0; otherwise the error
obeys, to first order, ``e'' + (gamma + kd) e' + (kp - F'(x_d(t))) e + ki z = 0``, whose
stiffness ``kp + Det(x_d)`` the magnets' well already makes positive inside the orbit, so small
gains suffice.

The reference is a cosine, not the natural orbit (whose shape has harmonics), so u_ff holds a
small conservative part, ``-omega^2 (x_d - x*) - F(x_d)``, besides the damping term; on the
paper's design at A = 2 mm it peaks at 0.027 m s^-2 (2.3 mN), 5 % of the damping term's
``gamma omega A`` at Q = 0.5. It is the price of forcing the fin onto a cosine: a law that rides
the natural orbit (``energy``) needs no steady force at Q = 0.

Default gains (:data:`FEEDFORWARD_GAINS`, kp 100 s^-2, ki 0, kd 50 s^-1 on the paper's design;
time-scaled to another plant as ``kp = 100 s^2``, ``kd = 50 s``, ``s = omega0 / omega0_paper``,
:mod:`magfin.control.defaults`), from the sweep in
``benchmarks/bench_controllers.py`` (paper design, A = 2 mm, the three starts, 20 periods). The
feedforward carries the damping and the shape, so the gains only set how the start-up error dies
out and how much a wrong model costs. Peak force at Q = 0 / 0.5: kp 300, kd 150: 23.0 / 54.8 mN;
kp 100, kd 50: 11.6 / 52.9 mN; kp 30, kd 15: 9.3 / 49.9 mN, all with zero steady error. With the
plant's magnet constants 10 % above the controller's model, the steady amplitude error at Q = 0
is 0.76 % with kp 100 but 3.5 % with kp 30 (``robust`` in the benchmark): kp 100 keeps the
feedback stiff enough to absorb a model error of that size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.control.pid import PID, PIDGains
from magfin.control.protocol import ScalarLaw
from magfin.control.reference import Reference
from magfin.physics.model import Model, acceleration, force, scalar_acceleration
from magfin.physics.scalar_rhs import force_scalar

if TYPE_CHECKING:
    from magfin.integrate.closed_loop_laws import KernelLaw

FloatArray = NDArray[np.float64]

#: The paper-design tuning (:mod:`magfin.control.defaults` time-scales it to another plant).
FEEDFORWARD_GAINS = PIDGains(kp=100.0, ki=0.0, kd=50.0)


def model_force(model: Model, x: Any) -> Any:
    """F(x) (m s^-2) at position(s) ``x`` (m); plain floats for one position (the integrator's
    inner loop, ~10x cheaper than a 0-d array).

    Parameters
    ----------
    model : Model
        The controller's model of the plant.
    x : float or array_like, m
        Position(s).

    Returns
    -------
    float or ndarray, m s^-2
        The shape of ``x``.
    """
    return force_scalar(model, float(x)) if np.ndim(x) == 0 else force(model, x)


def model_acceleration(model: Model, x: Any, v: Any) -> Any:
    """The plant's free acceleration a(x, v) (m s^-2, :func:`magfin.physics.model.acceleration`:
    magnets,
    spring, damping and drag) at position(s) ``x`` (m) and velocity(ies) ``v`` (m/s); plain
    floats for one state.

    Parameters
    ----------
    model : Model
        The controller's model of the plant.
    x : float or array_like, m
        Position(s).
    v : float or array_like, m/s
        Velocity(ies), broadcast against ``x``.

    Returns
    -------
    float or ndarray, m s^-2
    """
    if np.ndim(x) == 0 and np.ndim(v) == 0:
        return scalar_acceleration(model)(float(x), float(v))
    return acceleration(model, x, v)


def reference_acceleration(reference: Reference, t: Any) -> Any:
    """x_d''(t) = -omega^2 (x_d - x*) (m s^-2), exact; ``t`` in s.

    Parameters
    ----------
    reference : Reference
        The orbit to track.
    t : float or array_like, s
        Time(s).

    Returns
    -------
    float or ndarray, m s^-2
        The shape of ``t``.
    """
    return -reference.omega**2 * (reference.position(t) - reference.center)


def inverse_dynamics(model: Model, reference: Reference, t: Any) -> Any:
    """u_ff(t) = x_d'' - a(x_d, x_d') (m s^-2): the control that keeps the model on x_d.

    ``a`` is the model's free acceleration (:func:`magfin.physics.model.acceleration`): with drag,
    ``a = F - gamma v - drag |v| v``, all of it compensated.

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass; its gamma in s^-1 is compensated).
    reference : Reference
        The reference x_d(t).
    t : Any
        Time(s) (s), scalar or array.

    Returns
    -------
    float or ndarray, m s^-2
        The shape of ``t``.
    """
    return (reference_acceleration(reference, t)
            - model_acceleration(model, reference.position(t), reference.velocity(t)))


@dataclass(frozen=True)
class Feedforward:
    """PID on e = x_d - x plus the inverse dynamics u_ff; one internal state z = int e dt (m s).

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass), for u_ff.
    reference : Reference
        What to track.
    gains : PIDGains
        The PID's gains per unit mass (kp s^-2, ki s^-3, kd s^-1).
    n_states : int
        Internal states (1: the error integral); fixed.
    """

    model: Model
    reference: Reference
    gains: PIDGains = FEEDFORWARD_GAINS
    n_states: int = 1

    @property
    def _pid(self) -> PID:
        return PID(self.gains, self.reference)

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
        """F_c = u_ff + kp e + kd e' + ki z (m s^-2).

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
        return inverse_dynamics(self.model, self.reference, t) + self._pid.output(t, x, v, z)

    def scalar_law(self) -> ScalarLaw:
        """:meth:`output` and :meth:`state_derivative` in plain floats (tests/test_scalar_laws.py:
        the same numbers).

        Returns
        -------
        ScalarLaw
            ``law(t, x, v, z) -> (u, dz)`` on floats: t (s), x (m), v (m/s) and the states
            ``z`` give the commanded acceleration u (m/s^2) and the states' derivatives.
        """
        pid = self._pid.scalar_law()
        accel = scalar_acceleration(self.model)
        ref = self.reference
        center, amplitude, omega, phase = ref.center, ref.amplitude, ref.omega, ref.phase
        cos, sin, w2 = math.cos, math.sin, omega**2

        def law(t: float, x: float, v: float, z: list[float]) -> tuple[float, list[float]]:
            s = omega * float(t) + phase
            xd = center + amplitude * cos(s)
            vd = -amplitude * omega * sin(s)
            u, dz = pid(t, x, v, z)
            return (-w2 * (xd - center) - accel(xd, vd)) + u, dz
        return law

    def state_derivative(self, t: Any, x: Any, v: Any, z: FloatArray) -> FloatArray:
        """z' = e (m).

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
        return self._pid.state_derivative(t, x, v, z)

    def state_scales(self, amplitude: float, omega: float) -> FloatArray:
        """z ~ A/omega, per unit A (s), for the integrator's absolute tolerance.

        Parameters
        ----------
        amplitude : float, m
            Orbit amplitude A.
        omega : float, rad/s
            Its angular frequency.

        Returns
        -------
        ndarray, shape (n_states,)
            [1/omega] (s), per unit A.
        """
        return np.array([1.0 / omega])

    def kernel_law(self) -> KernelLaw | None:
        """This law encoded for the compiled closed loop (:mod:`magfin.integrate.closed_loop`),
        the same numbers as :meth:`output` and :meth:`state_derivative`.

        Returns
        -------
        KernelLaw or None
            The law's code and parameter vector; None when the controller's model is not
            the power law.
        """
        from magfin.integrate.closed_loop_laws import feedforward_law

        r, g = self.reference, self.gains
        return feedforward_law(r.center, r.amplitude, r.omega, r.phase, g.kp, g.ki, g.kd,
                               self.model)

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters as plain JSON data.

        Returns
        -------
        dict of str to Any
            controller and the PID gains kp (s^-2), ki (s^-3), kd (s^-1).
        """
        return {"controller": "feedforward", **self.gains.to_dict()}
