"""The scalar inputs of the batch kernels of :mod:`magfin.integrate.batch`: the power-law
constants, the parameter vector (tolerances, contact and escape bounds, step cap) and the parallel
kernel's chunk count. numba is imported only for the chunk count.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from magfin.dynamics.equilibria import EquilibriumAnalysis, analyse
from magfin.integrate import kernel_layout as kl
from magfin.physics.contact import Contact, contact_positions
from magfin.physics.forcelaw import PowerLaw
from magfin.physics.model import Model


def power_law_constants(model: Model) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                               float] | None:
    """(c_i with the bias folded in, x_i, alpha) when every law is the paper's power law, else None.

    A model that carries per-magnet ``laws`` (the force-law seam) qualifies only if all are
    :class:`~magfin.physics.forcelaw.PowerLaw` with the model's exponent.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.

    Returns
    -------
    (ndarray, ndarray, float) or None
        The magnets' constants c_i (m^(alpha+1) s^-2, per unit mass, the bias folded in), their
        positions x_i (m) and the exponent alpha (dimensionless); None for another force law.
    """
    laws = getattr(model, "laws", None)
    if laws is not None and not all(isinstance(law, PowerLaw) and law.alpha == model.alpha
                                    for law in laws):
        return None
    return (np.asarray(model.effective_c, dtype=float), np.asarray(model.positions, dtype=float),
            float(model.alpha))


def chunks(n: int) -> int:
    """Chunks the parallel kernel splits ``n`` trajectories into: four per numba thread (for
    balance when runs end early), none smaller than one lock-step block.

    Parameters
    ----------
    n : int
        Number of trajectories, >= 1.

    Returns
    -------
    int
        Number of chunks, between 1 and ``4 * numba.get_num_threads()``.
    """
    import numba  # here: a run on the ahead-of-time compiled serial kernel needs no numba

    return max(1, min(-(-n // kl.BLOCK), 4 * numba.get_num_threads()))


def step_parameters(model: Model, t_end: float, tolerance: float, contact_distance: Contact,
                    detect_escape: bool, max_steps: int,
                    analysis: EquilibriumAnalysis | None = None,
                    orbit: bool = True) -> NDArray[np.float64]:
    """The scalar parameter vector of the kernels (layout ``batch_kernel.P_*``).

    The error is controlled absolutely: ``tolerance`` (m) on x and ``tolerance * sqrt(k)`` (m/s)
    on v, so that both components weigh alike on an orbit of angular frequency ~sqrt(k); the
    relative tolerance is 0. Steps are capped at a quarter of 2 pi/omega, omega the larger of
    sqrt(k) and the center's small-oscillation frequency sqrt(Det) (s^-1), so that even at loose
    tolerances no step holds more than one turning point or center crossing.

    Parameters
    ----------
    model : Model
        The equation of motion's constants.
    t_end : float, s
        End time of the run.
    tolerance : float, m
        Absolute per-step error tolerance on x (and ``tolerance * sqrt(k)`` m/s on v).
    contact_distance : float or (float, float), m
        Center-to-center distance at which the fin touches a magnet; one for both sides or
        (left, right).
    detect_escape : bool
        Whether crossing a saddle of the center's well outward is recorded as an escape.
    max_steps : int
        Step budget per trajectory; a trajectory that exhausts it is marked failed.
    analysis : EquilibriumAnalysis or None
        ``analyse(model)`` if the caller has it already; None: computed here.
    orbit : bool
        Whether the turning points and center crossings are located.

    Returns
    -------
    ndarray, shape (batch_kernel.N_PARAMS,)
        The parameters, each in its SI unit (s, m, m/s, s^-1 ...), at the ``batch_kernel.P_*``
        indices.
    """
    an = analyse(model) if analysis is None else analysis
    p = np.zeros(kl.N_PARAMS)
    p[kl.P_K], p[kl.P_GAMMA], p[kl.P_ALPHA] = model.k, model.gamma, model.alpha
    p[kl.P_DRAG] = model.drag
    p[kl.P_LO], p[kl.P_HI] = contact_positions(model, contact_distance)
    sl, sr = an.saddle_left, an.saddle_right
    p[kl.P_ESC_LO] = sl.x if detect_escape and sl is not None else -np.inf
    p[kl.P_ESC_HI] = sr.x if detect_escape and sr is not None else np.inf
    p[kl.P_XREF] = an.center.x if an.center is not None else 0.0
    p[kl.P_TEND], p[kl.P_ATOL_X] = t_end, tolerance
    p[kl.P_ATOL_V] = tolerance * np.sqrt(model.k)
    p[kl.P_RTOL] = 0.0
    p[kl.P_MAX_STEPS] = max_steps
    omega = max(np.sqrt(model.k), np.sqrt(max(an.center.det, 0.0)) if an.center else 0.0)
    p[kl.P_MAX_STEP] = 0.5 * np.pi / omega
    p[kl.P_ORBIT] = 1.0 if orbit else 0.0
    return p
