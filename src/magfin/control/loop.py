"""The closed loop: the model's right-hand side driven by any controller, integrated once.

The state is (x, v, z_1..z_n) with the controller's internal states appended; the derivative of
(x, v) is :func:`magfin.physics.model.rhs` with the controller's output as the extra acceleration,
so the controlled equation is the paper's (section "Actuation and Control"), per unit mass::

    x' = v,   v' = F(x) - gamma v + F_c(t, x, v, z),   z' = controller.state_derivative(...)

The loop is integrated with DOP853 at rtol 1e-10 (absolute tolerances scaled by A), stopping at
contact with a magnet; a failed solve is an error, never a short record. When the plant is a
power-law model and the controller encodes its law (``kernel_law()``,
:class:`~magfin.control.protocol.HasKernelLaw`), the same DOP853 runs compiled
(:mod:`magfin.integrate.closed_loop`: the runs of the report's controller table take 0.3-0.4
CPU-s instead of 17.8, the same numbers to the integration tolerance); otherwise scipy's
``solve_ivp`` integrates :func:`closed_loop_rhs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.control.defaults import LawDefaults, pid_gains
from magfin.control.metrics import ControlMetrics, control_metrics, last_window
from magfin.control.pid import PID, PIDGains
from magfin.control.protocol import Controller, HasKernelLaw, HasScalarLaw, HasStateScales
from magfin.control.reference import Reference, natural_reference
from magfin.core.errors import MagfinError, check_finite
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.simulate import (
    DEFAULT_CONTACT,
    Event,
    check_initial_position,
    contact_events,
    integrate,
)
from magfin.physics.contact import Contact, contact_positions
from magfin.physics.model import Model, rhs, scalar_acceleration

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ControlRun:
    """A closed-loop run and its metrics.

    Parameters
    ----------
    t : ndarray, s
        Sample times (s), shape (n,).
    x, v : ndarray
        Position (m) and velocity (m/s).
    x_d, v_d : ndarray
        Reference position (m) and velocity (m/s).
    F_c : ndarray
        Control acceleration (m/s^2); the coils' force is ``mass * F_c`` (N).
    states : ndarray, m s
        The controller's internal states, shape (n_states, n) (for the PID, z = integral of
        e dt, m s).
    reference, controller : Reference, Controller
        What was tracked and by which law.
    mass : float, kg
        Moving mass (kg).
    metrics : ControlMetrics
        Tracking and effort.
    events : tuple of Event
        Contact with a magnet (the run stops there), if any.
    nfev : int
        Right-hand-side evaluations.
    law : LawDefaults or None
        The law's parameters as used, with their sources and rules, for a run of the catalogue
        (:func:`magfin.control.controllers.run_controller`); else None.
    """

    t: FloatArray
    x: FloatArray
    v: FloatArray
    x_d: FloatArray
    v_d: FloatArray
    F_c: FloatArray
    states: FloatArray
    reference: Reference
    controller: Controller
    mass: float
    metrics: ControlMetrics
    events: tuple[Event, ...] = field(default=())
    nfev: int = 0
    law: LawDefaults | None = None

    @property
    def error(self) -> FloatArray:
        """e = x_d - x (m)."""
        return self.x_d - self.x

    @property
    def integral(self) -> FloatArray:
        """The PID's z = integral of e dt (m s): the first internal state (zeros if none)."""
        return self.states[0] if len(self.states) else np.zeros_like(self.t)

    @property
    def gains(self) -> PIDGains | None:
        """The PID gains, for a PID run; else None."""
        return self.controller.gains if isinstance(self.controller, PID) else None

    @property
    def last_mask(self) -> NDArray[np.bool_]:
        """Samples in the last ``metrics.last_periods`` reference periods."""
        return last_window(self.t, self.reference.period, self.metrics.last_periods)

    def to_dict(self, series: bool = False) -> dict[str, Any]:
        """Metrics, gains and events; with ``series`` also the time series (lists).

        Parameters
        ----------
        series : bool
            Add the time series t (s), x (m), v (m/s), x_d (m) and F_c (m s^-2).

        Returns
        -------
        dict of str to Any
        """
        d: dict[str, Any] = {**self.metrics.to_dict(), "amplitude": self.reference.amplitude,
                             "center": self.reference.center, "initial_position": float(self.x[0]),
                             "controller": self.controller.to_dict(),
                             "gains": None if self.gains is None else self.gains.to_dict(),
                             "mass": self.mass,
                             "t_end": float(self.t[-1]),
                             "events": [e.to_dict() for e in self.events]}
        if series:
            d["series"] = {"t": self.t.tolist(), "x": self.x.tolist(), "v": self.v.tolist(),
                           "x_d": self.x_d.tolist(), "F_c": self.F_c.tolist(),
                           "states": self.states.tolist()}
        return d


def closed_loop_rhs(model: Model, controller: Controller, *, scalar: bool = False) -> Any:
    """``fun(t, y)`` of the closed loop, the model's right-hand side driven by ``controller``.

    Parameters
    ----------
    model : Model
        Model constants per unit mass.
    controller : Controller
        Any :class:`~magfin.control.protocol.Controller`.
    scalar : bool
        False: ``fun`` takes states y = (x, v, z...) of shape (2 + n_states, ...) (m, m/s, the
        controller's units) and returns an array of that shape (:func:`magfin.physics.model.rhs`).
        True: ``fun`` takes one state (1-D y) and returns a plain list, the integrator's inner
        loop: the model's part is :func:`magfin.physics.model.scalar_acceleration`, and the
        controller's is its ``scalar_law()`` if it has one (plain floats throughout, no numpy),
        else its
        ``output`` and ``state_derivative`` at that state.

    Returns
    -------
    callable
        ``fun(t, y)`` -> dy/dt (m/s, m s^-2, the internal states' rates).
    """
    if scalar:
        accel = scalar_acceleration(model)
        if isinstance(controller, HasScalarLaw):
            law = controller.scalar_law()

            def plain(t: float, y: FloatArray) -> list[float]:
                s = y.tolist()
                x, v = s[0], s[1]
                u, dz = law(t, x, v, s[2:])
                return [v, accel(x, v) + u, *dz]
            return plain

        def one(t: float, y: FloatArray) -> list[float]:
            x, v, z = float(y[0]), float(y[1]), y[2:]
            u = float(controller.output(t, x, v, z))
            return [v, accel(x, v) + u, *controller.state_derivative(t, x, v, z)]
        return one

    def fun(t: float, y: FloatArray) -> FloatArray:
        x, v, z = y[0], y[1], y[2:]
        u = controller.output(t, x, v, z)
        return np.concatenate([rhs(model, t, y[:2], u), controller.state_derivative(t, x, v, z)])
    return fun


def run_control(model: Model, controller: Controller, reference: Reference, x0: float, *,
                mass: float, v0: float = 0.0, t_end: float | None = None,
                periods: float = 10.0, last_periods: int = 3, samples_per_period: int = 400,
                settle_fraction: float = 0.02, contact_distance: Contact = DEFAULT_CONTACT,
                rtol: float = 1e-10, kernel: bool = True) -> ControlRun:
    """Integrate the fin under ``controller`` from (x0, v0) and measure how it tracks ``reference``.

    Parameters
    ----------
    model : Model
        Model constants per unit mass (damping included).
    controller : Controller
        Any :class:`~magfin.control.protocol.Controller`.
    reference : Reference
        The orbit the metrics compare with (and, usually, the controller tracks).
    x0, v0 : float
        Initial position (m) and velocity (m/s).
    mass : float
        Moving mass (kg), to turn accelerations into forces (N) and work (J).
    t_end : float or None, s
        Duration (s); default ``periods`` reference periods.
    periods : float
        Default duration in reference periods.
    last_periods : int
        Periods at the end counted as steady state in the metrics (at most the run's length).
    samples_per_period : int
        Output samples per reference period (metrics are taken on them).
    settle_fraction : float
        Settling band as a fraction of A.
    contact_distance : float or (float, float), m
        Center-to-center distance (m) at which the fin touches a magnet; the run stops there.
    rtol : float
        DOP853 relative tolerance (absolute tolerances scale with A).
    kernel : bool
        Integrate with the compiled DOP853 when :func:`kernel_law` encodes the loop (True), or
        always with scipy's (False: the reference the kernel is tested against).

    Returns
    -------
    ControlRun
    """
    mass = check_finite("mass", mass, positive=True, unit="kg")
    x0, v0, te = run_window(model, reference, x0, v0, t_end=t_end, periods=periods,
                            last_periods=last_periods, samples_per_period=samples_per_period,
                            contact_distance=contact_distance)
    t_end = float(te[-1])
    check_finite("settle_fraction", settle_fraction, positive=True)
    omega, amplitude = reference.omega, reference.amplitude
    z0 = np.asarray(controller.initial_state(x0, v0), dtype=float)
    # absolute tolerances a fraction rtol of each state's scale: A, A omega, and the internal
    # states' own sizes
    atol = rtol * np.concatenate([[amplitude, amplitude * omega],
                                  internal_scales(controller, amplitude, omega)])
    y0 = np.concatenate([[x0, v0], z0])
    law = kernel_law(model, controller) if kernel else None
    sol: Any
    if law is not None:
        from magfin.integrate.closed_loop import integrate_closed_loop  # numba, on first use

        sol = integrate_closed_loop(model, law, y0, t_end, t_eval=te, rtol=rtol, atol=atol,
                                    contact=contact_positions(model, contact_distance))
    else:
        sol = integrate(closed_loop_rhs(model, controller, scalar=True), y0, t_end, t_eval=te,
                        rtol=rtol, atol=atol, events=list(contact_events(model, contact_distance)))
    return assemble_run(sol, controller, reference, mass, last_periods, settle_fraction)


def kernel_law(model: Model, controller: Controller) -> Any:
    """The law of ``controller`` for the compiled closed loop on the plant ``model``, or None when
    the loop must go through scipy: a plant with a term the kernel does not integrate (a force
    law other than the power law, :func:`magfin.integrate.closed_loop.qualifies`), or a
    controller that does not encode its law (no ``kernel_law()``, or it returns None).

    Parameters
    ----------
    model : Model
        The plant.
    controller : Controller
        The law.

    Returns
    -------
    KernelLaw or None
        :class:`magfin.integrate.closed_loop_laws.KernelLaw`.
    """
    if not isinstance(controller, HasKernelLaw) or not model.is_power_law:
        return None
    from magfin.integrate.closed_loop import qualifies

    law = controller.kernel_law()
    if law is None or not qualifies(model) or law.n_states != controller.n_states:
        return None
    return law


def assemble_run(sol: Any, controller: Controller, reference: Reference, mass: float,
                 last_periods: int, settle_fraction: float) -> ControlRun:
    """The :class:`ControlRun` of an integrated closed loop (both runners' one assembly).

    Parameters
    ----------
    sol : Any
        scipy's ``solve_ivp`` result or the kernel's
        :class:`~magfin.integrate.closed_loop.ClosedLoopSolution`: ``t`` (s), ``y`` rows x (m),
        v (m/s) and the controller's internal states, ``t_events``/``y_events`` of the contact
        events, ``nfev``.
    controller, reference, mass, last_periods, settle_fraction
        As :func:`run_control` (kg, -, fraction of A).

    Returns
    -------
    ControlRun
    """
    events = tuple(Event("contact", float(tt), float(yy[0]))
                   for tev, yev in zip(sol.t_events, sol.y_events, strict=True)
                   for tt, yy in zip(tev, yev, strict=True))
    t, x, v, z = sol.t, sol.y[0], sol.y[1], sol.y[2:]
    xd, vd = reference.position(t), reference.velocity(t)
    fc = np.broadcast_to(np.asarray(controller.output(t, x, v, z), dtype=float), t.shape).copy()
    metrics = control_metrics(t, x, v, xd, fc, reference, mass, last_periods, settle_fraction)
    return ControlRun(t=t, x=x, v=v, x_d=xd, v_d=vd, F_c=fc, states=z, reference=reference,
                      controller=controller, mass=mass, metrics=metrics, events=events,
                      nfev=int(sol.nfev))


def run_window(model: Model, reference: Reference, x0: float, v0: float, *,
               t_end: float | None, periods: float, last_periods: int,
               samples_per_period: int, contact_distance: Contact
               ) -> tuple[float, float, FloatArray]:
    """The checked start (m, m/s) of a closed-loop run and its output times (s).

    ``t_end`` defaults to ``periods`` reference periods and must hold the ``last_periods``
    steady-state window; ``samples_per_period`` output samples per reference period.

    Parameters
    ----------
    model : Model
        The plant model.
    reference : Reference
        The orbit to track (its period).
    x0 : float, m
        Start position.
    v0 : float, m/s
        Start velocity.
    t_end : float or None, s
        Duration; None: ``periods`` reference periods.
    periods : float
        Reference periods when ``t_end`` is None.
    last_periods : int
        Periods of the steady-state window.
    samples_per_period : int
        Output samples per reference period.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).

    Returns
    -------
    x0 : float, m
    v0 : float, m/s
    t_eval : ndarray, s
    """
    x0 = check_initial_position(model, x0, contact_distance, "initial_position")
    v0 = check_finite("initial_velocity", v0, unit="m/s")
    if t_end is None:
        t_end = check_finite("periods", periods, positive=True) * reference.period
    t_end = check_finite("t_end", t_end, positive=True, unit="s")
    if last_periods < 1 or last_periods * reference.period > t_end * (1 + 1e-12):
        raise MagfinError("t_end", t_end,
                          f"at least {last_periods} reference period(s) of "
                          f"{reference.period:.6g} s, the steady-state window of the metrics")
    n = max(2, math.ceil(t_end / reference.period * samples_per_period) + 1)
    return x0, v0, np.linspace(0.0, t_end, n)


def internal_scales(controller: Controller, amplitude: float, omega: float) -> FloatArray:
    """Sizes of a controller's internal states (their units), for absolute tolerances: its
    ``state_scales(A, omega)`` times A if it has one, else A/omega (a PID's error integral).

    Parameters
    ----------
    controller : Controller
        The law.
    amplitude : float, m
        Orbit amplitude A.
    omega : float, rad/s
        Its angular frequency.

    Returns
    -------
    ndarray, shape (n_states,)
        In the units of each state.
    """
    if not isinstance(controller, HasStateScales):
        return np.full(controller.n_states, amplitude / omega)
    return amplitude * np.asarray(controller.state_scales(amplitude, omega), dtype=float)


def run_pid(model: Model, amplitude: float, x0: float, *, mass: float, v0: float = 0.0,
            gains: PIDGains | None = None, t_end: float | None = None,
            frequency_hz: float | None = None, periods: float = 10.0, last_periods: int = 3,
            samples_per_period: int = 400, settle_fraction: float = 0.02,
            contact_distance: Contact = DEFAULT_CONTACT, rtol: float = 1e-10) -> ControlRun:
    """Track x_d = x* + A cos(omega t + phi) with the paper's PID (:func:`run_control`).

    ``amplitude`` is A (m), inside the saddle bounds; ``frequency_hz`` a reference frequency (Hz)
    from a lookup table, by default the exact natural frequency at A; ``gains`` per unit mass,
    by default those derived from the plant (:func:`magfin.control.defaults.pid_gains`: the
    paper-design tuning :data:`magfin.control.pid.DEFAULT_GAINS` time-scaled to this model's
    small-amplitude frequency, equal to it on the paper's design). The other parameters are
    :func:`run_control`'s.

    Parameters
    ----------
    model : Model
        The plant model, per unit mass.
    amplitude : float, m
        A, inside the saddle bounds.
    x0 : float, m
        Start position.
    mass : float, kg
        Moving mass (for the force and work figures).
    v0 : float, m/s
        Start velocity.
    gains : PIDGains or None
        kp (s^-2), ki (s^-3), kd (s^-1), per unit mass; None: derived from the plant.
    t_end : float or None, s
        Duration; None: ``periods`` reference periods.
    frequency_hz : float or None, Hz
        Reference frequency (from a lookup table); None: the exact natural frequency at A.
    periods, last_periods, samples_per_period, settle_fraction, contact_distance, rtol
        As :func:`run_control`.

    Returns
    -------
    ControlRun
    """
    an = analyse(model.replace(gamma=0.0))
    if gains is None:
        if an.center is None:
            raise MagfinError("design", "no center", "a design with a center to control about")
        gains = pid_gains(model, an.center.x)
    x0 = check_initial_position(model, x0, contact_distance, "initial_position")
    v0 = check_finite("initial_velocity", v0, unit="m/s")
    ref = natural_reference(model, amplitude, x0, v0, contact_distance=contact_distance,
                            frequency_hz=frequency_hz, analysis=an)
    return run_control(model, PID(gains, ref), ref, x0, mass=mass, v0=v0, t_end=t_end,
                       periods=periods, last_periods=last_periods,
                       samples_per_period=samples_per_period, settle_fraction=settle_fraction,
                       contact_distance=contact_distance, rtol=rtol)
