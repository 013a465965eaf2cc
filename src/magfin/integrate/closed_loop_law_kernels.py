"""The control laws of :mod:`magfin.integrate.closed_loop_laws` evaluated in the compiled closed
loop (numba): :func:`law_output`, a law's control acceleration and state derivative at one state,
and the model packs' acceleration, its Jacobian and the potential.

Each law here computes what the law's own ``scalar_law()`` (or, for the laws without one,
``output`` and ``state_derivative`` at one state) computes, term by term in the same order, so
that the compiled loop and the scipy loop of :func:`magfin.control.loop.closed_loop_rhs` differ by
rounding only. The parameter layouts are the table of :mod:`magfin.integrate.closed_loop_laws`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from magfin.core.jit import jit
from magfin.integrate.closed_loop_laws import (
    AFO,
    BIAS_N,
    BIAS_START,
    ENERGY,
    ENERGY_N,
    FEEDFORWARD,
    FORCED,
    FREE,
    LIN_N,
    LINEARIZING,
    PID,
    PID_N,
)

FloatArray = NDArray[np.float64]

@jit()
def acceleration(p: FloatArray, o: int, x: float, v: float) -> float:
    """a(x, v) (m s^-2) of the acceleration pack at ``p[o:]``, in scalar_acceleration's order."""
    n = int(p[o + 4])
    alpha = p[o + 3]
    f = -p[o] * x
    for i in range(n):
        d = x - p[o + 5 + n + i]
        f -= p[o + 5 + i] * math.copysign(abs(d) ** -alpha, d)
    f -= p[o + 1] * v
    drag = p[o + 2]
    return f - drag * abs(v) * v if drag != 0.0 else f


@jit()
def acceleration_jacobian(p: FloatArray, o: int, x: float, v: float) -> tuple[float, float]:
    """(da/dx (s^-2), da/dv (s^-1)) of the acceleration pack at ``p[o:]``: da/dx = -k + sum_i
    alpha c_i |d_i|^-(alpha+1) (d_i = x - x_i), da/dv = -gamma - 2 drag |v|, as
    :func:`magfin.physics.scalar_rhs.scalar_acceleration_jacobian`."""
    n = int(p[o + 4])
    alpha = p[o + 3]
    dx = -p[o]
    for i in range(n):
        dx += alpha * p[o + 5 + i] * abs(x - p[o + 5 + n + i]) ** (-alpha - 1.0)
    return dx, -p[o + 1] - 2.0 * p[o + 2] * abs(v)


@jit()
def _forced(p: FloatArray, t: float, x: float, v: float, z: FloatArray,
            dz: FloatArray) -> float:
    """The drive U cos(omega t) in the phase t = omega t_real of the state (x, w = v / omega),
    the plant ``p[2:]`` scaled to it, and its variational equations (z: the monodromy columns
    d(x, w)/dx0 and d(x, w)/dv0, then (dx/domega, (dv/domega)/omega);
    :mod:`magfin.integrate.shooting`)."""
    u = p[0] * math.cos(t)
    gx, gw = acceleration_jacobian(p, 2, x, v)
    dz[0] = z[1]
    dz[1] = gx * z[0] + gw * z[1]
    dz[2] = z[3]
    dz[3] = gx * z[2] + gw * z[3]
    dz[4] = z[5] - v * p[1]
    dz[5] = gx * z[4] + gw * z[5] - (acceleration(p, 2, x, v) + u) * p[1]
    return u


@jit()
def potential(p: FloatArray, o: int, x: float) -> float:
    """V(x) (J/kg) of the potential pack at ``p[o:]``, in scalar_potential's order."""
    n = int(p[o + 2])
    e = p[o + 1]
    out = 0.5 * p[o] * x * x
    for i in range(n):
        out += -p[o + 3 + i] * abs(x - p[o + 3 + n + i]) ** e - p[o + 3 + 2 * n + i]
    return out


@jit()
def _clip(u: float, lim: float) -> float:
    return min(max(u, -lim), lim)


@jit()
def _energy(p: FloatArray, o: int, x: float, v: float) -> float:
    gain = p[o] * (p[o + 1] - (0.5 * v * v + potential(p, o + ENERGY_N, x))) / p[o + 2]
    damp = p[o + 5] + p[o + 6] * abs(v) if p[o + 4] != 0.0 else 0.0
    return _clip((damp + gain) * v, p[o + 3])


@jit()
def _pid(p: FloatArray, t: float, x: float, v: float, z: FloatArray,
         dz: FloatArray) -> float:
    center, amplitude, omega = p[0], p[1], p[2]
    s = omega * t + p[3]
    e = center + amplitude * math.cos(s) - x
    dz[0] = e
    return p[4] * e + p[6] * (-amplitude * omega * math.sin(s) - v) + p[5] * z[0]


@jit()
def _septic(tau: float) -> float:
    return tau ** 4.0 * (35.0 - 84.0 * tau + 70.0 * tau ** 2.0 - 20.0 * tau ** 3.0)


@jit()
def _bias_start(p: FloatArray, t: float, x: float, v: float, z: FloatArray,
                dz: FloatArray) -> float:
    b, t_ramp, t_rel, alpha = p[0], p[1], p[2], p[7]
    s = min(max(z[0], 0.0), 1.0)
    ramp = b * _septic(min(max(t / t_ramp, 0.0), 1.0))
    bias = ramp * (abs(x - p[5]) ** -alpha + abs(x - p[6]) ** -alpha)
    u = (1.0 - s) * bias
    hold = int(p[8])
    if hold != 0:
        u = u + s * _energy(p, hold, x, v)
    if p[4] == 0.0:
        trig = t >= t_ramp
    else:
        trig = 0.5 * v * v + potential(p, BIAS_N, x) + 0.5 * t_rel * bias * v >= p[3]
    going = (trig or z[0] > 0) and z[0] < 1
    dz[0] = 1.0 / t_rel if going else 0.0
    return u


@jit()
def law_output(code: int, p: FloatArray, t: float, x: float, v: float, z: FloatArray,
               dz: FloatArray) -> float:
    """The law's control acceleration (m s^-2) at time t (s), x (m), v (m/s) and internal states
    ``z``; writes dz/dt into ``dz``."""
    if code == PID:
        return _pid(p, t, x, v, z, dz)
    if code == FEEDFORWARD:
        center, amplitude, omega = p[0], p[1], p[2]
        s = omega * t + p[3]
        xd = center + amplitude * math.cos(s)
        vd = -amplitude * omega * math.sin(s)
        u = _pid(p, t, x, v, z, dz)
        return (-omega ** 2 * (xd - center) - acceleration(p, PID_N, xd, vd)) + u
    if code == ENERGY:
        return _energy(p, 0, x, v)
    if code == LINEARIZING:
        center, amplitude, omega = p[0], p[1], p[2]
        s = omega * t + p[3]
        xd = center + amplitude * math.cos(s)
        vd = -amplitude * omega * math.sin(s)
        return (-acceleration(p, LIN_N, x, v) + -omega ** 2 * (xd - center)
                + p[4] * (xd - x) + p[5] * (vd - v))
    if code == AFO:
        center, amplitude, k_a, k_h, coupling = p[0], p[1], p[2], p[3], p[4]
        phi, omega_h, h = z[0], z[1], z[2]
        err = amplitude - math.sqrt((x - center) ** 2 + (v / omega_h) ** 2)
        u = _clip(-(k_a * err + h) * math.sin(phi), p[5])
        pull = coupling * (x - center) / amplitude * math.sin(phi)
        weight = math.cos(phi) ** p[6] / p[7]
        dz[0] = omega_h - pull
        dz[1] = -pull
        dz[2] = k_h * weight * err
        return u
    if code == BIAS_START:
        return _bias_start(p, t, x, v, z, dz)
    if code == FORCED:
        return _forced(p, t, x, v, z, dz)
    if code == FREE:
        return 0.0
    return math.nan
