"""The controller protocol: what a closed loop needs of a control law.

A controller sees the time and the fin's state (x, v) and keeps internal states of its own (a PID
integral, an oscillator's phase and frequency, ...), appended to (x, v) in the closed loop's
state vector. It returns the control acceleration per unit mass (m s^-2); the force the coils
must supply is the moving mass times it. :func:`magfin.control.loop.run_control` integrates any
implementation with the model's one right-hand side (:func:`magfin.physics.model.rhs`).

Optional capabilities are protocols of their own, checked with ``isinstance``:
:class:`HasScalarLaw` (``scalar_law()``, returning a :data:`ScalarLaw`: its output and state
derivative at one state in plain floats, which the closed loop's inner loop then calls instead of
the vectorised ``output`` and ``state_derivative``, :func:`magfin.control.loop.closed_loop_rhs`;
it must compute the same numbers) and :class:`HasStateScales` (``state_scales(A, omega)``, the
internal states' sizes for the integrator's tolerances) and :class:`HasKernelLaw` (``kernel_law()``,
the law encoded for the compiled closed loop of :mod:`magfin.integrate.closed_loop`, which
:func:`magfin.control.loop.run_control` then integrates instead of scipy; it must compute the same
numbers).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: ``law(t, x, v, z) -> (F_c, dz/dt)`` at one state: time t (s), x (m), v (m/s) and the internal
#: states z (a list), returning the control acceleration (m s^-2) and the list of the internal
#: states' rates, all plain floats (a controller's optional ``scalar_law()``).
ScalarLaw = Callable[[float, float, float, list[float]], tuple[float, list[float]]]


@runtime_checkable
class Controller(Protocol):
    """A control law with internal states (optional capabilities: :class:`HasScalarLaw`,
    :class:`HasStateScales`)."""

    @property
    def n_states(self) -> int:
        """Number of internal states (0 for a static law)."""
        ...

    def initial_state(self, x0: float, v0: float) -> FloatArray:
        """Internal states at t = 0 for a start at x0 (m), v0 (m/s); shape (n_states,).

        Parameters
        ----------
        x0 : float, m
            Start position.
        v0 : float, m/s
            Start velocity.

        Returns
        -------
        ndarray, shape (n_states,)
            In the law's own units.
        """
        ...

    def output(self, t: Any, x: Any, v: Any, z: FloatArray) -> Any:
        """Control acceleration per unit mass (m s^-2) at time t (s), state x (m), v (m/s) and
        internal states z (shape (n_states, ...)); vectorised over samples.

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states, in the law's units.

        Returns
        -------
        float or ndarray, m s^-2
            The control acceleration per unit mass, the shape of ``x``.
        """
        ...

    def state_derivative(self, t: Any, x: Any, v: Any, z: FloatArray) -> FloatArray:
        """dz/dt, shape (n_states, ...).

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states, in the law's units.

        Returns
        -------
        ndarray, shape (n_states, ...)
            dz/dt, in the units of z per second.
        """
        ...

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters, plain JSON.

        Returns
        -------
        dict of str to Any
            The law's name under "controller" and its parameters (SI).
        """
        ...


@runtime_checkable
class HasScalarLaw(Protocol):
    """The optional capability of a controller to give its law in plain floats."""

    def scalar_law(self) -> ScalarLaw:
        """The :data:`ScalarLaw` of this controller: the same numbers as ``output`` and
        ``state_derivative`` at one state.

        Returns
        -------
        callable
            (t, x, v, z) -> (F_c (m s^-2), dz/dt), plain floats.
        """
        ...


@runtime_checkable
class HasStateScales(Protocol):
    """The optional capability of a controller to state its internal states' sizes."""

    def state_scales(self, amplitude: float, omega: float) -> FloatArray:
        """Typical size of each internal state for an orbit of amplitude A (m) and angular
        frequency omega (rad/s), shape (n_states,): the integrator's absolute tolerances.

        Parameters
        ----------
        amplitude : float, m
            Orbit amplitude A.
        omega : float, rad/s
            Its angular frequency.

        Returns
        -------
        ndarray, shape (n_states,)
            Per unit A, in the units of each state per metre.
        """
        ...


@runtime_checkable
class HasKernelLaw(Protocol):
    """The optional capability of a controller to encode its law for the compiled closed loop."""

    def kernel_law(self) -> Any:
        """The law as :class:`magfin.integrate.closed_loop_laws.KernelLaw` (its code and
        parameter vector), the same numbers as ``output`` and ``state_derivative``; None when
        it cannot be encoded (e.g. its model is not the power law).

        Returns
        -------
        KernelLaw or None
        """
        ...
