"""The control laws of :mod:`magfin.control` as the compiled closed loop reads them: an integer
code and a flat float parameter vector (:class:`KernelLaw`), built without numba.

:mod:`magfin.integrate.closed_loop_law_kernels` evaluates them (numba) and
:mod:`magfin.integrate.closed_loop_kernel` integrates them; this module is all a caller
imports, so that a process whose closed loop runs on the ahead-of-time module
(:mod:`magfin.integrate.aot`) never imports numba.

The builders (:func:`pid_law`, ...) take the laws' parameters (SI, per unit mass); the
controllers' ``kernel_law()`` methods call them. Layouts (``p`` the vector):

=========== ==============================================================================
law         p
=========== ==============================================================================
pid         x*, A, omega, phi, kp, ki, kd                          (states: z = int e dt)
feedforward the pid's 7, then the controller model's acceleration  (states: z)
energy      rate, E*, E_s, u_max (inf: none), compensate, gamma, drag, then V(x)'s terms
linearizing x*, A, omega, phi, kp, kd, then the model's acceleration
afo         x*, A, k_a, k_h, coupling, u_max, 2 n, mean of cos^2n  (states: phi, omega_h, h)
bias-start  b, T_ramp, T_release, E_release, has E_release, x_l, x_r, alpha, hold offset
            (0: none), then the unbiased V(x)'s terms, then the hold (energy) law's p
forced      U / omega^2, 1 / omega, then the plant's acceleration pack in the phase tau
            (states: the shooting's variational columns; :mod:`magfin.integrate.shooting`)
free        none: no control, the free run of :func:`magfin.dynamics.simulate.simulate`
=========== ==============================================================================

The model packs: acceleration ``k, gamma, drag, alpha, n, c_1..c_n, x_1..x_n`` (the magnets of
nonzero effective constant, as :func:`magfin.physics.model.scalar_acceleration`); potential
``k, 1 - alpha, n, c_i/(alpha-1).., x_i.., U_i(-x_i)..`` (as
:func:`magfin.physics.energetics.scalar_potential`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from magfin.physics.forcelaw import PowerLaw
from magfin.physics.model import Model

FloatArray = NDArray[np.float64]

#: The law codes.
PID, FEEDFORWARD, ENERGY, LINEARIZING, AFO, BIAS_START, FORCED, FREE = 1, 2, 3, 4, 5, 6, 7, 8

#: Status codes of the kernel's run: the end reached, a contact, a step below scipy's smallest,
#: the step budget spent.
FINISHED, CONTACT, TOO_SMALL, BUDGET = 0, 1, -1, -2

#: Internal states of each law (bias-start's hold law, the energy law, has none).
N_STATES = {PID: 1, FEEDFORWARD: 1, ENERGY: 0, LINEARIZING: 0, AFO: 3, BIAS_START: 1,
            FORCED: 6, FREE: 0}

PID_N = 7  # length of the pid block (the feedforward's model pack follows it)
ENERGY_N = 7
LIN_N = 6
BIAS_N = 9


@dataclass(frozen=True)
class KernelLaw:
    """A control law encoded for the compiled closed loop.

    Parameters
    ----------
    code : int
        The law (:data:`PID`, :data:`FEEDFORWARD`, ...).
    params : ndarray, shape (n_params,)
        Its parameter vector (module table), each entry in its SI unit.
    n_states : int
        Its internal states.
    """

    code: int
    params: FloatArray
    n_states: int


def _law(code: int, values: list[float]) -> KernelLaw:
    return KernelLaw(code, np.array(values, dtype=np.float64), N_STATES[code])


def acceleration_pack(model: Model) -> list[float] | None:
    """The model's free acceleration a(x, v) as the kernel reads it (module notes); None unless
    every magnet follows the power law.

    Parameters
    ----------
    model : Model
        The model (per unit mass).

    Returns
    -------
    list of float or None
        k (s^-2), gamma (s^-1), drag (1/m), alpha, n, the n nonzero effective c_i
        (m^(alpha+1) s^-2) and their positions x_i (m).
    """
    if not model.is_power_law:
        return None
    pairs = [(p, c) for p, c in zip(model.positions, model.effective_c, strict=True) if c != 0]
    return [model.k, model.gamma, model.drag, model.alpha, float(len(pairs)),
            *(c for _, c in pairs), *(p for p, _ in pairs)]


def potential_pack(model: Model) -> list[float] | None:
    """The model's potential V(x) as the kernel reads it (module notes); None unless every
    magnet term is a power law.

    Parameters
    ----------
    model : Model
        The model (per unit mass).

    Returns
    -------
    list of float or None
        k (s^-2), 1 - alpha, n, the terms' c_i/(alpha - 1) (m^(alpha+1) s^-2), positions x_i (m)
        and U_i(-x_i) (J/kg).
    """
    if not all(isinstance(law, PowerLaw) for _, law in model.terms):
        return None
    terms = [(p, law) for p, law in model.terms if isinstance(law, PowerLaw) and law.c != 0]
    if len({law.alpha for _, law in terms}) > 1:
        return None
    e = 1.0 - (terms[0][1].alpha if terms else model.alpha)
    return [model.k, e, float(len(terms)), *(law.c / (law.alpha - 1) for _, law in terms),
            *(p for p, _ in terms), *(float(law.potential(-p)) for p, law in terms)]


def free_law() -> KernelLaw:
    """No control (u = 0): the plant alone, as :func:`magfin.dynamics.simulate.simulate` runs it.

    Returns
    -------
    KernelLaw
    """
    return _law(FREE, [])


def pid_law(center: float, amplitude: float, omega: float, phase: float, kp: float, ki: float,
            kd: float) -> KernelLaw:
    """The PID on the reference x* + A cos(omega t + phi) (:class:`magfin.control.pid.PID`).

    Parameters
    ----------
    center, amplitude : float, m
        x* and A.
    omega : float, rad/s
        The reference's angular frequency.
    phase : float, rad
        phi.
    kp, ki, kd : float
        Gains per unit mass (s^-2, s^-3, s^-1).

    Returns
    -------
    KernelLaw
    """
    return _law(PID, [center, amplitude, omega, phase, kp, ki, kd])


def feedforward_law(center: float, amplitude: float, omega: float, phase: float, kp: float,
                    ki: float, kd: float, model: Model) -> KernelLaw | None:
    """The PID plus the inverse dynamics of ``model`` (:class:`magfin.control.feedforward.
    Feedforward`); None for a model the kernel cannot evaluate.

    Parameters
    ----------
    center, amplitude, omega, phase, kp, ki, kd : float
        As :func:`pid_law` (m, m, rad/s, rad, s^-2, s^-3, s^-1).
    model : Model
        The controller's model of the plant.

    Returns
    -------
    KernelLaw or None
    """
    pack = acceleration_pack(model)
    return None if pack is None else _law(FEEDFORWARD, [center, amplitude, omega, phase, kp,
                                                        ki, kd, *pack])


def energy_values(model: Model, target: float, scale: float, rate: float,
                  max_accel: float | None, compensate: bool) -> list[float] | None:
    """The energy law's parameter vector (module table), or None.

    Parameters
    ----------
    model : Model
        The controller's model (its V(x), gamma and drag).
    target, scale : float, J/kg
        E* and E_s.
    rate : float, s^-1
        Pumping rate.
    max_accel : float or None, m s^-2
        The limit; None for none.
    compensate : bool
        Whether gamma v + drag |v| v is added.

    Returns
    -------
    list of float or None
    """
    pot = potential_pack(model)
    if pot is None:
        return None
    return [rate, target, scale, math.inf if max_accel is None else max_accel,
            1.0 if compensate else 0.0, model.gamma, model.drag, *pot]


def energy_law(model: Model, target: float, scale: float, rate: float, max_accel: float | None,
               compensate: bool) -> KernelLaw | None:
    """Energy pumping (:class:`magfin.control.energy.EnergyPump`); parameters as
    :func:`energy_values`.

    Parameters
    ----------
    model : Model
        The controller's model of the plant.
    target, scale, rate : float
        As :func:`energy_values` (J/kg, J/kg, s^-1).
    max_accel : float or None
        As :func:`energy_values` (m s^-2).
    compensate : bool
        As :func:`energy_values`.

    Returns
    -------
    KernelLaw or None
    """
    values = energy_values(model, target, scale, rate, max_accel, compensate)
    return None if values is None else _law(ENERGY, values)


def linearizing_law(center: float, amplitude: float, omega: float, phase: float, kp: float,
                    kd: float, model: Model) -> KernelLaw | None:
    """Feedback linearisation (:class:`magfin.control.linearizing.Linearizing`).

    Parameters
    ----------
    center, amplitude, omega, phase : float
        The reference (m, m, rad/s, rad).
    kp, kd : float
        The linear law's gains (s^-2, s^-1).
    model : Model
        The controller's model of the plant.

    Returns
    -------
    KernelLaw or None
    """
    pack = acceleration_pack(model)
    return None if pack is None else _law(LINEARIZING, [center, amplitude, omega, phase, kp, kd,
                                                        *pack])


def afo_law(center: float, amplitude: float, k_a: float, k_h: float, coupling: float,
            max_accel: float | None, turning_power: int) -> KernelLaw:
    """The adaptive-frequency oscillator (:class:`magfin.control.afo.AdaptiveOscillator`).

    Parameters
    ----------
    center, amplitude : float, m
        x* and A.
    k_a : float, s^-2
        Proportional amplitude gain.
    k_h : float, s^-3
        Integral amplitude gain.
    coupling : float, s^-1
        The oscillator's coupling.
    max_accel : float or None, m s^-2
        The limit; None for none.
    turning_power : int
        n of the weight cos(phi)^(2 n).

    Returns
    -------
    KernelLaw
    """
    n = int(turning_power)
    return _law(AFO, [center, amplitude, k_a, k_h, coupling,
                      math.inf if max_accel is None else max_accel, float(2 * n),
                      math.comb(2 * n, n) / 4**n])


def bias_start_law(model: Model, unbiased: Model, bias: float, ramp_time: float,
                   release_time: float, release_energy: float | None,
                   hold: list[float] | None) -> KernelLaw | None:
    """The bias start (:class:`magfin.control.biasstart.BiasStart`).

    Parameters
    ----------
    model : Model
        The controller's model: the magnets next to the fin and alpha of G(x).
    unbiased : Model
        Its unbiased, undamped copy: V(x) of the energy trigger.
    bias : float, N m^alpha kg^-1
        Ramp target b.
    ramp_time, release_time : float, s
        The ramp's and the release's durations.
    release_energy : float or None, J/kg
        The trigger energy; None: release at the end of the ramp.
    hold : list of float or None
        The hold law's :func:`energy_values`; None for none.

    Returns
    -------
    KernelLaw or None
        None when the trigger's potential cannot be evaluated.
    """
    pot = potential_pack(unbiased)
    if pot is None:
        if release_energy is not None:
            return None
        pot = [0.0, 0.0, 0.0]
    xl = model.positions[model.left_index]
    xr = model.positions[model.right_index]
    head = [bias, ramp_time, release_time, 0.0 if release_energy is None else release_energy,
            0.0 if release_energy is None else 1.0, xl, xr, model.alpha]
    offset = 0.0 if hold is None else float(BIAS_N + len(pot))
    return _law(BIAS_START, [*head, offset, *pot, *(hold or [])])
