"""Integrating the fin's motion: one accurate trajectory with events, or many at once.

:func:`simulate` integrates one trajectory with scipy's DOP853 at tight tolerances (rtol 1e-12 by
default, which keeps the energy of undamped runs to ~1e-10 relative over tens of periods) and stops
when the fin magnet comes within the contact distance of a fixed magnet, where the dipole force is
singular: the result then carries the contact's time and position instead of NaN. Crossing a
saddle bounding the center's well outward is reported as an escape. A free run (no forcing, no
escape to watch for) of a power-law model goes through the compiled copy of the same method
where the install built it ahead of time (:mod:`magfin.integrate.closed_loop`, the law ``FREE``:
scipy's tableau, step control, dense output and contact events), some 50 times faster; the two
agree to ~1e-14 m (tests/test_simulate.py).

:func:`simulate_batch` advances many initial conditions at once with a vectorised fixed-step
classical Runge-Kutta scheme (4th order); contact freezes a trajectory where it touches. It is the
workhorse for sweeps; ``benchmarks/bench_batch.py`` measures it against a loop of ``solve_ivp``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.dynamics.budget import IntegrationError
from magfin.dynamics.equilibria import analyse
from magfin.physics.contact import Contact, contact_positions, contact_sides
from magfin.physics.energetics import energy
from magfin.physics.model import Model
from magfin.physics.scalar_rhs import scalar_rhs

Forcing = Callable[[float, float, float], float]

#: Default contact distance (m) when none is given: 3 mm, the paper magnets' length, i.e. the
#: center-to-center distance at which two such coaxial 3 mm magnets touch.
DEFAULT_CONTACT = 3e-3


@dataclass(frozen=True)
class Event:
    """Something that happened during a run.

    Parameters
    ----------
    kind : str
        "contact" (the fin magnet touched a fixed magnet; the run stops) or "escape" (it crossed a
        saddle bounding the center's well, moving outward).
    t : float, s
        Time (s).
    x : float, m
        Position (m).
    """

    kind: str
    t: float
    x: float

    def to_dict(self) -> dict[str, Any]:
        """The event as plain JSON data.

        Returns
        -------
        dict of str to Any
            kind, t (s) and x (m).
        """
        return {"kind": self.kind, "t": self.t, "x": self.x}


@dataclass(frozen=True)
class Trajectory:
    """A simulated run.

    Parameters
    ----------
    t : ndarray, s
        Sample times (s), shape (n,).
    x, v : ndarray
        Position (m) and velocity (m/s) at those times.
    energy : ndarray, J/kg
        Mechanical energy per unit mass v^2/2 + V(x) (J/kg), V(0) = 0.
    events : tuple of Event
        Escape and contact events, in time order.
    nfev : int
        Right-hand-side evaluations used.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    v: NDArray[np.float64]
    energy: NDArray[np.floating[Any]]
    events: tuple[Event, ...] = field(default=())
    nfev: int = 0

    @property
    def event(self) -> Event | None:
        """The first event, or None."""
        return self.events[0] if self.events else None

    @property
    def contact(self) -> Event | None:
        return next((e for e in self.events if e.kind == "contact"), None)

    def to_dict(self) -> dict[str, Any]:
        """The record as plain JSON data.

        Returns
        -------
        dict of str to Any
            t (s), x (m), v (m/s), energy (J/kg) as lists, the event and the events.
        """
        return {"t": self.t.tolist(), "x": self.x.tolist(), "v": self.v.tolist(),
                "energy": self.energy.tolist(),
                "event": None if self.event is None else self.event.to_dict(),
                "events": [e.to_dict() for e in self.events]}


def check_initial_position(model: Model, x0: float, contact_distance: Contact,
                           name: str = "initial_position") -> float:
    """Refuse a start at, beyond or inside a magnet (MagfinError naming ``name``);
    ``contact_distance`` (m) is one for both sides or (left, right).

    Parameters
    ----------
    model : Model
        The equation of motion's constants.
    x0 : float, m
        The start.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).
    name : str
        Parameter name for the message.

    Returns
    -------
    float, m
        ``x0``.
    """
    x0 = check_finite(name, x0, unit="m")
    lo, hi = model.domain
    a, b = contact_positions(model, contact_distance)
    if not a < x0 < b:
        dl, dr = contact_sides(contact_distance)
        what = f"{dl:g}" if dl == dr else f"{dl:g} (left), {dr:g} (right)"
        raise MagfinError(name, x0, f"a position between the magnets, {a:.6g} < x < {b:.6g} m "
                          f"(magnets at {lo:g} and {hi:g} m, contact distance {what} m)")
    return x0


def contact_events(model: Model, contact_distance: Contact) -> tuple[Any, Any]:
    """Terminal ``solve_ivp`` events for touching the left and right magnet (state y[0] = x, m).

    Each crosses zero, downward, when x comes within that side's contact distance (m; one for
    both sides or (left, right)) of the magnet.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).

    Returns
    -------
    (callable, callable)
        The left and right events, (t, y) -> m.
    """
    left, right = contact_positions(model, contact_distance)

    def hit_left(t: float, y: NDArray[np.float64]) -> float:
        return y[0] - left

    def hit_right(t: float, y: NDArray[np.float64]) -> float:
        return right - y[0]

    for ev in (hit_left, hit_right):
        ev.terminal = True  # type: ignore[attr-defined]
        ev.direction = -1  # type: ignore[attr-defined]
    return hit_left, hit_right


def integrate(fun: Callable[[float, NDArray[np.float64]], NDArray[np.float64] | Sequence[float]],
              y0: ArrayLike, t_end: float, *, t_eval: NDArray[np.float64],
              rtol: float, atol: float | NDArray[np.float64], events: list[Any] | None = None,
              ) -> Any:
    """DOP853 from t = 0 to ``t_end`` (s), the one integration call of single and closed-loop runs.

    Returns scipy's solution; a failed solve raises :class:`IntegrationError` instead of
    returning a truncated record, and a terminal event is the only early end. The run is held to
    the step budget of :class:`magfin.dynamics.budget.Limits` (``MAGFIN_MAX_STEPS``): a stiff run
    that would take longer ends with that error instead of hanging. The budget is checked by the
    solver once per step, so ``fun`` (state in, derivative array or list out) is called bare.

    Parameters
    ----------
    fun : callable
        (t, y) -> dy/dt, SI state.
    y0 : array_like, shape (n,)
        Initial state.
    t_end : float, s
        End time.
    t_eval : ndarray, s
        Output times.
    rtol : float
        Relative tolerance (-).
    atol : float or ndarray, shape (n,)
        Absolute tolerance per state component, in its unit.
    events : list of callable or None
        ``solve_ivp`` events.

    Returns
    -------
    scipy.integrate.OdeResult
    """
    from scipy.integrate import (
        solve_ivp,  # on first use: keeps `import magfin.dynamics.simulate` light
    )

    from magfin.dynamics.budget import Limits

    max_steps = Limits.from_env().steps
    try:
        # DOP853 evaluates the right-hand side 12 times per step (accepted or rejected)
        sol = solve_ivp(fun, (0.0, t_end), np.asarray(y0, dtype=float),
                        method=_budgeted_dop853(), max_nfev=12 * max_steps, t_eval=t_eval,
                        rtol=rtol, atol=atol, events=events)
    except _BudgetReachedError as reached:
        raise IntegrationError(reached.t, t_end, f"more than {max_steps:.3g} integrator steps, "
                               "the budget MAGFIN_MAX_STEPS") from None
    if sol.status < 0:
        raise IntegrationError(float(sol.t[-1]) if sol.t.size else 0.0, t_end, sol.message)
    return sol


class _BudgetReachedError(Exception):
    """Raised by the solver when the step budget is spent, at time ``t`` (s)."""

    def __init__(self, t: float) -> None:
        super().__init__(t)
        self.t = t


@functools.cache
def _budgeted_dop853() -> type:
    """scipy's DOP853 that raises :class:`_BudgetReachedError` before a step once it has used
    more than ``max_nfev`` right-hand-side evaluations (built on first use: scipy loads late)."""
    from scipy.integrate import DOP853

    class BudgetedDOP853(DOP853):
        def __init__(self, *args: Any, max_nfev: float, **options: Any) -> None:
            super().__init__(*args, **options)
            self.max_nfev = max_nfev

        def _step_impl(self) -> tuple[bool, str | None]:
            if self.nfev > self.max_nfev:
                raise _BudgetReachedError(float(self.t))
            return super()._step_impl()

    return BudgetedDOP853


def simulate(model: Model, x0: float, v0: float = 0.0, t_end: float = 1.0, *,
             forcing: Forcing | None = None, n_samples: int | None = None,
             t_eval: ArrayLike | None = None, rtol: float = 1e-12, atol: float = 1e-16,
             contact_distance: Contact = DEFAULT_CONTACT, detect_escape: bool = True) -> Trajectory:
    """Integrate one trajectory from (x0, v0).

    Parameters
    ----------
    model : Model
        Model constants (damping included).
    x0, v0 : float
        Initial position (m) and velocity (m/s).
    t_end : float, s
        Duration (s), > 0.
    forcing : Forcing or None
        Extra acceleration u(t, x, v) (m s^-2), e.g. a solenoid current times its coefficient.
    n_samples : int or None
        Number of equally spaced output samples; default 200 per small-amplitude period, at least
        2001.
    t_eval : array_like or None, s
        Explicit output times (s), instead of ``n_samples``.
    rtol, atol : float, m/s
        DOP853 tolerances (atol in the units of x and v: m, m/s).
    contact_distance : float or (float, float), m
        Center-to-center distance (m) at which the fin touches a fixed magnet; the run stops there.
    detect_escape : bool
        Report crossing a saddle of the center's well outward (non-terminal).

    Returns
    -------
    Trajectory
    """
    t_end = check_finite("t_end", t_end, positive=True, unit="s")
    v0 = check_finite("initial_velocity", v0, unit="m/s")
    x0 = check_initial_position(model, x0, contact_distance)
    if t_eval is None:
        if n_samples is None:
            w = np.sqrt(max(model.k, 1e-300))
            n_samples = max(2001, int(200 * t_end * w / (2 * np.pi)) + 1)
        te = np.linspace(0.0, t_end, n_samples)
    else:
        te = np.asarray(t_eval, dtype=float)
        if te.ndim != 1 or te.size == 0 or not np.all(np.isfinite(te)) or te[0] < 0 \
                or np.any(np.diff(te) < 0):
            raise MagfinError("t_eval", t_eval, "output times (s) from 0 up, in increasing order")

    events: list[Any] = list(contact_events(model, contact_distance))
    saddles: list[tuple[float, int]] = []
    if detect_escape:
        an = analyse(model)
        if an.saddle_left is not None:
            saddles.append((an.saddle_left.x, -1))
        if an.saddle_right is not None:
            saddles.append((an.saddle_right.x, +1))
    for xs, side in saddles:
        def crossed(t: float, y: NDArray[np.float64], xs: float = xs, side: int = side) -> float:
            return side * (y[0] - xs)
        crossed.direction = 1  # type: ignore[attr-defined]
        events.append(crossed)

    te = te[te <= t_end]
    sol = _compiled(model, x0, v0, t_end, te, rtol, atol, contact_distance) \
        if forcing is None and not saddles else None
    if sol is None:
        sol = integrate(scalar_rhs(model, forcing), [x0, v0], t_end, t_eval=te, rtol=rtol,
                        atol=atol, events=events)
    found: list[Event] = []
    end_state: NDArray[np.float64] | None = None
    for i, (tev, yev) in enumerate(zip(sol.t_events, sol.y_events, strict=True)):
        kind = "contact" if i < 2 else "escape"
        for tt, yy in zip(tev, yev, strict=True):
            found.append(Event(kind, float(tt), float(yy[0])))
            if kind == "contact":
                end_state = np.asarray(yy)
    found.sort(key=lambda e: e.t)
    t, x, v = sol.t, sol.y[0], sol.y[1]
    if end_state is not None:
        # the run ended at the contact: close the record with the contact state itself
        t = np.append(t, found[-1].t)
        x = np.append(x, end_state[0])
        v = np.append(v, end_state[1])
    return Trajectory(t=t, x=x, v=v, energy=energy(model, x, v), events=tuple(found),
                      nfev=int(sol.nfev))


def _compiled(model: Model, x0: float, v0: float, t_end: float, t_eval: NDArray[np.float64],
              rtol: float, atol: float, contact_distance: Contact) -> Any:
    """The free run on the compiled DOP853 (:mod:`magfin.integrate.closed_loop`, the law
    ``FREE``): scipy's method, step sequence, dense output and contact events, in the shape of
    scipy's result. None, and scipy runs it, for a model the kernel does not integrate (another
    force law) or where the module compiled ahead of time is not loaded (an install without it,
    a thread other than the main one): one run does not wait for numba's JIT."""
    from magfin.integrate import aot
    from magfin.integrate.closed_loop import integrate_closed_loop, qualifies
    from magfin.integrate.closed_loop_laws import free_law

    if not qualifies(model) or aot.closed_loop_kernel() is None:
        return None
    return integrate_closed_loop(model, free_law(), np.array([x0, v0]), t_end, t_eval=t_eval,
                                 rtol=rtol, atol=np.full(2, atol),
                                 contact=contact_positions(model, contact_distance))
