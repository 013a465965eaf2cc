"""The closed loop integrated by a compiled DOP853: the fin's power-law equation of motion driven
by a control law of :mod:`magfin.integrate.closed_loop_laws`, state (x, v, z_1..z_m).

The same method as the scipy path of :func:`magfin.control.loop.run_control`
(``solve_ivp(method="DOP853")``): scipy's tableau (:mod:`magfin.integrate.dop853_tableau`, the
nodes C below), its initial step (``select_initial_step``), its error norm and step-size
controller (:func:`magfin.integrate.dop853_step.control`), its 7th-order dense output at the
requested sample times, and its terminal events: the run stops where x reaches a contact
position (descending into ``x - left`` or ``right - x``), located on the dense output
(:func:`magfin.integrate.dop853_step.locate`). So the step sequence is scipy's and the two differ
by rounding (tests/test_closed_loop_kernel.py measures by how much). The step budget of
:class:`magfin.dynamics.budget.Limits` holds as in :func:`magfin.dynamics.simulate.integrate`.

The plant is :func:`magfin.physics.model.scalar_acceleration` of a power-law model (spring,
magnets with the bias folded in, linear damping, quadratic drag): :func:`qualifies` says whether
a model is one. The forced response's shooting runs one drive period with its variational
equations through the same kernel (:mod:`magfin.integrate.shooting`, the law ``FORCED``).

The kernel is :func:`magfin.integrate.closed_loop_kernel.solve`; :func:`solver` picks its copy
compiled ahead of time at install (:mod:`magfin.integrate.aot`, loaded in ~1 ms without importing
numba) and falls back to numba's JIT dispatcher (importing numba and loading the first cached
kernel cost a process ~0.5-0.8 CPU-s; a compile ~8 CPU-s once, :func:`warm`). Both are the same
numba lowering of the same source, bit for bit (tests/test_aot.py).

Cost (paper design): the 64 runs of ``magfin.paper.extensions.controller_table`` take 0.3-0.4
CPU-s of integration here against 17.8 CPU-s through ``solve_ivp``. numba's cache tracks one
file per function; :mod:`magfin.core.kernel_cache` drops every kernel's entries when any of their
sources (:mod:`magfin.integrate.closed_loop_laws`, :mod:`magfin.integrate.dop853_step`, ...)
changed, so that an edit there is compiled in.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.dynamics.budget import IntegrationError, Limits
from magfin.integrate import aot
from magfin.integrate.closed_loop_laws import (
    BUDGET,
    CONTACT,
    TOO_SMALL,
    KernelLaw,
    acceleration_pack,
    pid_law,
)
from magfin.physics.model import Model

FloatArray = NDArray[np.float64]

def solver() -> Callable[..., Any]:
    """The closed-loop kernel a run calls: the ahead-of-time module's
    (:func:`magfin.integrate.aot.closed_loop_kernel`) when it is there for the current sources,
    else numba's JIT dispatcher of :func:`magfin.integrate.closed_loop_kernel.solve` (imported
    on this first use). Both take the arguments of that function, the arrays C-contiguous
    float64.

    Returns
    -------
    callable
    """
    compiled = aot.closed_loop_kernel()
    if compiled is not None:
        return compiled
    from magfin.integrate.closed_loop_kernel import solve

    return solve

@dataclass(frozen=True)
class ClosedLoopSolution:
    """A kernel run in the shape of scipy's ``solve_ivp`` result (what
    :func:`magfin.control.loop.assemble_run` reads).

    Parameters
    ----------
    t : ndarray, s
        Sample times reached, shape (k,).
    y : ndarray
        States at them, shape (n, k): x (m), v (m/s), the law's internal states.
    t_events : list of ndarray, s
        Contact times with the left and the right magnet (at most one in all).
    y_events : list of ndarray
        The states there, each of shape (events, n).
    nfev : int
        Right-hand-side evaluations.
    status : int
        0: the end was reached; 1: a contact ended the run.
    """

    t: FloatArray
    y: FloatArray
    t_events: list[FloatArray]
    y_events: list[FloatArray]
    nfev: int
    status: int


def qualifies(model: Model) -> bool:
    """Whether the kernel integrates every term of ``model`` (spring, power-law magnets, bias,
    damping, drag: a model without per-magnet ``laws``).

    Parameters
    ----------
    model : Model
        The plant.

    Returns
    -------
    bool
    """
    return model.is_power_law and model.terms_present <= {"spring", "magnets", "bias",
                                                          "damping", "drag"}


def integrate_closed_loop(model: Model, law: KernelLaw, y0: FloatArray, t_end: float, *,
                          t_eval: FloatArray, rtol: float, atol: FloatArray,
                          contact: tuple[float, float]) -> ClosedLoopSolution:
    """Integrate the closed loop of ``model`` under ``law`` from ``y0`` (the scipy path's
    arguments; :func:`magfin.dynamics.simulate.integrate`).

    Parameters
    ----------
    model : Model
        The plant; :func:`qualifies` must hold.
    law : KernelLaw
        The control law.
    y0 : ndarray, shape (2 + law.n_states,)
        x (m), v (m/s), the law's internal states.
    t_end : float, s
        End time.
    t_eval : ndarray, s
        Output times, increasing, within [0, t_end].
    rtol : float
        Relative tolerance (-).
    atol : ndarray, shape (n,)
        Absolute tolerance per component, in its unit.
    contact : (float, float), m
        The contact positions (left, right) where the run stops.

    Returns
    -------
    ClosedLoopSolution
    """
    plant = acceleration_pack(model)
    if plant is None or not qualifies(model):
        raise ValueError("the closed-loop kernel needs a power-law model")
    max_steps = Limits.from_env().steps
    y0 = np.array(y0, dtype=np.float64)
    Y, k, status, t_reached, t_ev, side, y_ev, nfev = solver()(
        y0, np.array(t_eval, dtype=np.float64), float(t_end), float(rtol),
        np.array(np.broadcast_to(atol, y0.shape), dtype=np.float64),
        np.array(plant, dtype=np.float64), int(law.code), np.array(law.params, dtype=np.float64),
        float(contact[0]), float(contact[1]), float(12 * max_steps))
    if status == BUDGET:
        raise IntegrationError(t_reached, t_end, f"more than {max_steps:.3g} integrator steps, "
                               "the budget MAGFIN_MAX_STEPS")
    if status == TOO_SMALL:
        raise IntegrationError(t_reached, t_end,
                               "Required step size is less than spacing between numbers.")
    n = y0.size
    t_events = [np.zeros(0), np.zeros(0)]
    y_events = [np.zeros((0, n)), np.zeros((0, n))]
    if status == CONTACT:
        t_events[side] = np.array([t_ev])
        y_events[side] = y_ev.reshape(1, n)
    return ClosedLoopSolution(t=np.array(t_eval[:k], dtype=np.float64), y=Y[:, :k],
                              t_events=t_events, y_events=y_events, nfev=int(nfev),
                              status=int(status))


def warm() -> float:
    """Compile (or load from numba's cache) the JIT kernel's one signature: every law runs
    through it, so one short run fills the cache for all (``make``'s install step; the run uses
    the JIT kernel even where the ahead-of-time module is there).

    Returns
    -------
    float
        CPU seconds it took (s).
    """
    start = time.process_time()
    model = Model(k=200.0, c=(1e-9, 1e-9), positions=(-0.01, 0.01), gamma=1.0)
    law = pid_law(0.0, 1e-3, 14.0, 0.0, 300.0, 0.0, 150.0)
    with aot.jit_only():
        integrate_closed_loop(model, law, np.array([1e-3, 0.0, 0.0]), 0.05,
                              t_eval=np.linspace(0.0, 0.05, 3), rtol=1e-10,
                              atol=np.full(3, 1e-13), contact=(-0.007, 0.007))
    return time.process_time() - start
