"""The fin's steady response to a harmonic drive: periodic orbits, their stability, and their
continuation in the drive frequency.

The fin obeys ``x'' = a(x, x') + U cos(omega t)`` with the model's free acceleration
``a = F(x) - gamma x' - drag |x'| x'`` (:func:`magfin.physics.model.acceleration`; per unit mass:
U = F0/m for a force F0 on the fin magnet); the damping is the linear term, the drag, or both. A
periodic orbit of the drive's period is a fixed point of the stroboscopic (Poincaré) map
y(0) -> y(2 pi / omega), found by shooting: DOP853 over one period in the phase tau = omega t,
with the variational equations for the monodromy matrix M = dy(T)/dy(0) and the derivative
dy(T)/domega integrated alongside, so that Newton's Jacobian [M - I, dy/domega] is exact to the
integration tolerance. The period runs on the compiled DOP853 of
:mod:`magfin.integrate.shooting` for the power-law models it integrates (scipy's method and step
sequence, ~20 times cheaper), else through ``solve_ivp`` (:mod:`magfin.dynamics.scipy_shooting`).
The eigenvalues of M are the orbit's Floquet multipliers (stable when both lie inside the unit
circle; their product is exp(-gamma T) by Liouville's formula when there is no drag, the
exponential of the integral of da/dv over the period with it). Pseudo-arclength continuation
(:mod:`magfin.core.arclength`) in (x(0), v(0), omega) follows the frequency-response curve
through its folds, where a multiplier crosses +1 and the steady amplitude jumps; between two
folds lies the unstable branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from magfin.core.arclength import ConvergenceError, Curve, correct, tangent, trace
from magfin.core.errors import MagfinError, check_finite
from magfin.core.jsonutil import clean, complex_pairs
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.scipy_shooting import scipy_period
from magfin.dynamics.turning_points import quintic_extremum
from magfin.physics.energetics import equivalent_gamma
from magfin.physics.model import (
    MODEL_TERMS,
    Model,
    force_derivative,
)
from magfin.physics.scalar_rhs import scalar_acceleration_jacobian

Vector = NDArray[np.float64]

#: DOP853 tolerances of one period (rtol; atol relative to the well's size): the shooting
#: residual's noise, about 1e-11 of the amplitude, well below the continuation's tolerances.
RTOL = 1e-10
#: Samples per period for the amplitude and phase of an accepted orbit (the fundamental by an
#: exact DFT of a trigonometric polynomial; turning points then polished with brentq on v).
_SAMPLES = 256
#: The phases of an accepted orbit's samples (rad) and the period's end.
_PHASES = np.append(np.linspace(0.0, 2 * math.pi, _SAMPLES, endpoint=False), 2 * math.pi)
_END = np.array([2 * math.pi])
#: Corrector tolerance (scaled by the well's size): 1e-9 of it, ten times the shooting's noise.
_TOL = 1e-9
#: A multiplier counts as outside the unit circle beyond this (the integration's noise is ~1e-10).
_STABLE_TOL = 1e-7


@dataclass(frozen=True)
class Drive:
    """A harmonic drive U cos(omega t) on the fin.

    Parameters
    ----------
    amplitude : float
        U, acceleration per unit mass (m s^-2): a force F0 (N) on the fin magnet gives F0/m.
    """

    amplitude: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check_finite("force amplitude", self.amplitude,
                                                           positive=True, unit="m s^-2"))

    @classmethod
    def from_force(cls, force: float, mass: float) -> Drive:
        """The drive of a force ``force`` (N) on a moving mass ``mass`` (kg).

        Parameters
        ----------
        force : float, N
            Force amplitude, > 0.
        mass : float, kg
            Moving mass, > 0.

        Returns
        -------
        Drive
            Acceleration amplitude force/mass (m s^-2).
        """
        f = check_finite("force-amplitude", force, positive=True, unit="N")
        return cls(f / check_finite("mass", mass, positive=True, unit="kg"))


@dataclass(frozen=True)
class Orbit:
    """One periodic orbit of the driven fin.

    Parameters
    ----------
    frequency_hz : float, Hz
        Drive frequency omega / 2 pi (Hz).
    x0, v0 : float
        State at t = 0 (drive phase 0): m, m/s.
    amplitude : float, m
        Half the peak-to-peak excursion of x (m).
    first_harmonic : float, m
        Amplitude of the fundamental of x (m).
    phase : float
        Lag of the fundamental behind the drive (rad, in (-pi, pi]): x ~ mean + a cos(omega t -
        phase).
    mean : float, m
        Mean position over a period (m).
    multipliers : (complex, complex)
        Floquet multipliers (complex).
    stable : bool
        Both multipliers inside the unit circle.
    """

    frequency_hz: float
    x0: float
    v0: float
    amplitude: float
    first_harmonic: float
    phase: float
    mean: float
    multipliers: tuple[complex, complex]
    stable: bool

    def to_dict(self) -> dict[str, Any]:
        """The orbit as plain JSON data.

        Returns
        -------
        dict of str to Any
            frequency_hz (Hz), amplitude, first_harmonic, mean, x0 (m), phase (rad), stable, v0
            (m/s), multipliers as [re, im].
        """
        return {"frequency_hz": self.frequency_hz, "amplitude": self.amplitude,
                "phase": self.phase, "stable": self.stable,
                "first_harmonic": self.first_harmonic, "mean": self.mean,
                "x0": self.x0, "v0": self.v0,
                "multipliers": complex_pairs(self.multipliers)}


@dataclass(frozen=True)
class ResponseResult:
    """A frequency-response curve: its orbits in arclength order, its folds (the jumps), and
    every orbit at the frequencies asked for (several where the curve folds over them).

    ``end`` says why the continuation stopped ("end": the frequency range's end; "stalled": no
    step converged, e.g. the orbit reached a magnet or escaped the well).

    Parameters
    ----------
    drive : Drive
        The forcing.
    orbits : tuple of Orbit
        The curve's orbits in arclength order.
    folds : tuple of Orbit
        Orbits at the folds.
    sampled : tuple of Orbit
        The orbits at the frequencies asked for.
    end : str
        Why the continuation stopped.
    periods_integrated : int
        Drive periods integrated in all (the work done).
    """

    drive: Drive
    orbits: tuple[Orbit, ...]
    folds: tuple[Orbit, ...]
    sampled: tuple[Orbit, ...]
    end: str
    periods_integrated: int = field(default=0, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The curve as plain JSON data (NaN as None).

        Returns
        -------
        dict of str to Any
            drive_amplitude (m s^-2), points, folds and at (orbits), end, periods_integrated.
        """
        return clean({"drive_amplitude": self.drive.amplitude,
                      "points": [o.to_dict() for o in self.orbits],
                      "folds": [o.to_dict() for o in self.folds],
                      "at": [o.to_dict() for o in self.sampled], "end": self.end,
                      "periods_integrated": self.periods_integrated})


class _Shooter:
    """The period map of one model and drive, in scaled coordinates
    z = (x(0) / A, v(0) / (A w_s), omega / w_s)."""

    def __init__(self, model: Model, drive: Drive, center: float, length: float,
                 omega_scale: float, compiled: bool | None = None) -> None:
        model.require("the forced response", HONOURS)
        if model.gamma <= 0 and model.drag <= 0:
            raise MagfinError("gamma", model.gamma,
                              "damping > 0 (s^-1) or drag > 0 (1/m) for a steady forced "
                              "response")
        self.model, self.u = model, drive.amplitude
        self.jac = scalar_acceleration_jacobian(model)  # the plain-float a, da/dx, da/dv
        self.center, self.length, self.ws = center, length, omega_scale
        lo, hi = model.domain
        self.lo, self.hi = lo, hi
        self.periods = 0
        self.pack = None
        if compiled is not False:  # the compiled DOP853 where it integrates the model
            from magfin.integrate.shooting import forced_pack
            from magfin.integrate.shooting import period as compiled_period

            self.compiled_period = compiled_period
            self.pack = forced_pack(model)
            if compiled and self.pack is None:
                raise MagfinError("model", model.to_dict(), "a power-law model for the "
                                  "compiled shooting")

    def state(self, z: Vector) -> tuple[float, float, float]:
        a, ws = self.length, self.ws
        return self.center + a * float(z[0]), a * ws * float(z[1]), ws * float(z[2])

    def _atol(self, omega: float) -> Vector:
        a = self.length
        # units of x, v, the monodromy columns (dx/dx0, dv/dx0), (dx/dv0, dv/dv0), d(x, v)/domega
        return RTOL * np.array([a, a * omega, 1.0, omega, 1 / omega, 1.0, a / omega, a])

    def period(self, x0: float, v0: float, omega: float, tau: Vector = _END) -> Vector:
        """The 8 components (x, v, the monodromy columns, d(x, v)/domega) at the phases ``tau``
        (rad, increasing, the last 2 pi) of one period from (x0, v0): shape (8, len(tau))."""
        self.periods += 1
        margin = 1e-3 * (self.hi - self.lo)
        contact = (self.lo + margin, self.hi - margin)
        if self.pack is not None:
            ys, status = self.compiled_period(self.pack, self.u, omega, x0, v0, tau, rtol=RTOL,
                                              atol=self._atol(omega), contact=contact)
        else:
            ys, status = scipy_period(self.jac, self.u, omega, x0, v0, tau, rtol=RTOL,
                                      atol=self._atol(omega), contact=contact)
        if status != 0:
            raise ConvergenceError("the orbit reaches a magnet")
        return ys

    def residual(self, z: Vector) -> tuple[Vector, NDArray[np.float64]]:
        x0, v0, omega = self.state(z)
        if omega <= 0:
            raise MagfinError("frequency", omega / (2 * math.pi), "a frequency > 0 (Hz)")
        s = self.period(x0, v0, omega)[:, -1]
        a, ws = self.length, self.ws
        dx = np.array([(s[0] - x0) / a, (s[1] - v0) / (a * ws)])
        mono = np.array([[s[2], s[4]], [s[3], s[5]]]) - np.eye(2)
        d = np.diag([1 / a, 1 / (a * ws)])
        jac = np.empty((2, 3))
        jac[:, :2] = d @ mono @ np.diag([a, a * ws])
        jac[:, 2] = d @ s[6:8] * ws
        return dx, jac

    def orbit(self, z: Vector) -> Orbit:
        x0, v0, omega = self.state(z)
        ys = self.period(x0, v0, omega, _PHASES)
        s = ys[:, -1]
        mult = np.linalg.eigvals(np.array([[s[2], s[4]], [s[3], s[5]]]))
        tau = _PHASES[:-1]
        xs, vs = ys[0, :-1], ys[1]
        a1 = 2 * np.mean(xs * np.exp(-1j * tau))
        extremes = list(xs)
        for j in np.nonzero(np.sign(vs[:-1]) != np.sign(vs[1:]))[0]:
            extremes.append(self._turning(omega, _PHASES[j:j + 2], ys[0, j:j + 2], vs[j:j + 2]))
        stable = bool(np.max(np.abs(mult)) < 1 - _STABLE_TOL)
        return Orbit(omega / (2 * math.pi), x0, v0, 0.5 * (max(extremes) - min(extremes)),
                     float(abs(a1)), float(-np.angle(a1)), float(np.mean(xs)),
                     (complex(mult[0]), complex(mult[1])), stable)

    def _turning(self, omega: float, tau: Vector, x: Vector, v: Vector) -> float:
        """x (m) where v changes sign between two samples: the quintic Hermite interpolant of
        x, dx/dtau = v / omega and d2x/dtau2 = (a + U cos tau) / omega^2 at both ends; its
        error 5e-15 of the amplitude times the harmonics' sixth power at 256 samples a period,
        below the integration's 1e-10."""
        g = [(self.jac(float(xi), float(vi))[0] + self.u * math.cos(ti)) / omega**2
             for xi, vi, ti in zip(x, v, tau, strict=True)]
        return quintic_extremum(float(tau[1] - tau[0]), [float(x[0]), float(x[1])],
                                [float(v[0]) / omega, float(v[1]) / omega], g)


def linear_response(model: Model, drive: Drive, frequency_hz: ArrayLike) -> NDArray[np.float64]:
    """Small-amplitude amplitude U / sqrt((k_eff - w^2)^2 + (gamma_eq w)^2) (m) about the center,
    k_eff = -F'(center) (s^-2), at the frequencies (Hz); gamma_eq (s^-1) is gamma plus the drag's
    equivalent linear damping at that amplitude (:func:`_equivalent_damping`).

    Parameters
    ----------
    model : Model
        The equation of motion's constants; it must have a center.
    drive : Drive
        The forcing amplitude U (m s^-2).
    frequency_hz : array_like, Hz
        Drive frequencies, any shape.

    Returns
    -------
    ndarray, m
        The shape of ``frequency_hz``.
    """
    an = analyse(model)
    if an.center is None:
        raise MagfinError("model", model.to_dict(), "a design with a center")
    w = 2 * math.pi * np.asarray(frequency_hz, dtype=float)
    keff = an.center.det
    g = np.array([_equivalent_damping(model, keff, float(wi), drive.amplitude)
                  for wi in np.ravel(w)]).reshape(np.shape(w))
    return np.asarray(drive.amplitude / np.hypot(keff - w**2, g * w))


def _shooter(model: Model, drive: Drive, compiled: bool | None = None) -> _Shooter:
    an = analyse(model)
    if an.center is None or an.center.det <= 0:
        raise MagfinError("model", model.to_dict(), "a design with a center to oscillate about")
    length = an.max_amplitude if an.max_amplitude else 0.5 * (model.domain[1] - model.domain[0])
    return _Shooter(model, drive, an.center.x, length, math.sqrt(an.center.det), compiled)


def _equivalent_damping(model: Model, keff: float, omega: float, u: float) -> float:
    """Linear damping (s^-1) that removes per cycle what gamma and the drag do on the linear
    phasor's orbit: gamma + 8 drag omega A / (3 pi) (harmonic balance of |v| v, the standard
    equivalent-linearisation result), A solved by fixed-point iteration (10 passes)."""
    gamma = model.gamma
    if model.drag == 0:
        return gamma
    amp = abs(u) / max(abs(keff - omega**2), 1e-12 * keff)
    for _ in range(10):
        g = gamma + float(equivalent_gamma(model.drag, amp, omega))
        amp = abs(u) / math.hypot(keff - omega**2, g * omega)
    return gamma + float(equivalent_gamma(model.drag, amp, omega))


#: The terms of the equation of motion the shooting integrates (all of :data:`MODEL_TERMS`).
HONOURS = MODEL_TERMS


def _start(sh: _Shooter, omega: float) -> Vector:
    """The orbit at ``omega`` that the linear phasor's state settles onto.

    Newton from the phasor's state; if that fails (a large drive can send it out of the well),
    the period map is iterated from it until the transient has decayed to 1e-6
    (exp(-gamma t / 2), at most 400 periods) and Newton polishes the result.
    """
    keff = float(-force_derivative(sh.model, sh.center, 1))
    gamma = _equivalent_damping(sh.model, keff, omega, sh.u)
    a = sh.u / (keff - omega**2 + 1j * gamma * omega)
    x, v = sh.center + a.real, -omega * a.imag
    normal = np.array([0.0, 0.0, 1.0])
    z = np.array([a.real / sh.length, v / (sh.length * sh.ws), omega / sh.ws])
    try:
        return correct(sh.residual, z, normal, float(z[2]), tol=_TOL)[0]
    except (ConvergenceError, np.linalg.LinAlgError):
        pass
    periods = min(400, math.ceil(2 * math.log(1e6) / (gamma * 2 * math.pi / omega)))
    for _ in range(periods):
        y = sh.period(x, v, omega)[:2, -1]
        x, v = float(y[0]), float(y[1])
    z = np.array([(x - sh.center) / sh.length, v / (sh.length * sh.ws), omega / sh.ws])
    return correct(sh.residual, z, normal, float(z[2]), tol=_TOL)[0]


def periodic_orbit(model: Model, drive: Drive, frequency_hz: float, *,
                   compiled: bool | None = None) -> Orbit:
    """The steady orbit at one drive frequency (Hz) that the small-amplitude phasor's state
    settles onto (the low-amplitude branch inside a hysteresis loop).

    Parameters
    ----------
    model : Model
        The equation of motion's constants.
    drive : Drive
        The forcing amplitude (m s^-2).
    frequency_hz : float, Hz
        Drive frequency, > 0.
    compiled : bool or None
        The shooting's integrator: None the compiled DOP853
        (:mod:`magfin.integrate.shooting`) where it integrates the model, else scipy's; True
        the compiled one (an error for a model it cannot integrate); False scipy's.

    Returns
    -------
    Orbit
    """
    f = check_finite("frequency", frequency_hz, positive=True, unit="Hz")
    sh = _shooter(model, drive, compiled)
    return sh.orbit(_start(sh, 2 * math.pi * f))


def frequency_response(model: Model, drive: Drive, f_start: float, f_end: float, *,
                       frequencies: ArrayLike = (), ds: float = 0.02, ds_max: float = 0.02,
                       max_steps: int = 2000, compiled: bool | None = None) -> ResponseResult:
    """Continue the periodic response in the drive frequency from ``f_start`` to ``f_end`` (Hz).

    The curve starts on the orbit of :func:`periodic_orbit` at ``f_start`` (start away from
    resonance, where it is unique) and follows the response curve through its folds.

    Parameters
    ----------
    model : Model
        Model constants with damping (gamma > 0 or drag > 0) and a center.
    drive : Drive
        The drive.
    f_start, f_end : float, Hz
        Frequency range (Hz), > 0.
    frequencies : array_like, Hz
        Frequencies (Hz) at which to report every orbit of the curve (``sampled``).
    ds, ds_max : float
        First and largest continuation step (scaled arclength: omega in units of the center's
        small-amplitude angular frequency, x in units of the largest bounded amplitude).
    max_steps : int
        Most continuation steps.
    compiled : bool or None
        The shooting's integrator, as :func:`periodic_orbit`.

    Returns
    -------
    ResponseResult
    """
    fa = check_finite("frequency", f_start, positive=True, unit="Hz")
    fb = check_finite("frequency", f_end, positive=True, unit="Hz")
    if fa == fb:
        raise MagfinError("frequency range", [fa, fb], "two different frequencies (Hz)")
    sample = [check_finite("frequency", f, positive=True, unit="Hz")
              for f in np.atleast_1d(np.asarray(frequencies, dtype=float))]
    sh = _shooter(model, drive, compiled)
    wa, wb = 2 * math.pi * fa / sh.ws, 2 * math.pi * fb / sh.ws
    z0 = _start(sh, 2 * math.pi * fa)
    cv = trace(sh.residual, z0, np.array([0.0, 0.0, 1.0 if wb > wa else -1.0]), bounded=2,
               bounds=(min(wa, wb), max(wa, wb)), ds=ds, ds_max=ds_max, max_steps=max_steps,
               tol=_TOL)
    orbits = tuple(sh.orbit(z) for z in cv.points)
    folds = tuple(sh.orbit(z) for z in _folds(sh, cv))
    sampled = tuple(o for f in sorted(sample) for o in _at(sh, cv, f))
    return ResponseResult(drive, orbits, folds, sampled, cv.reason, sh.periods)


def _folds(sh: _Shooter, cv: Curve) -> list[Vector]:
    """Folds of the response curve: brentq on the omega-component of the tangent (zero where
    det(M - I) is, a multiplier +1) along the chord between the two points bracketing it."""
    out = []
    pts, tans = cv.points, cv.tangents
    for k in range(len(pts) - 1):
        if tans[k][2] * tans[k + 1][2] >= 0:
            continue
        za, zb = pts[k], pts[k + 1]
        d = (zb - za) / np.linalg.norm(zb - za)
        last: dict[float, Vector] = {}

        def turning(s: float, za: Vector = za, d: Vector = d,
                    last: dict[float, Vector] = last) -> float:
            z, jac, _ = correct(sh.residual, za + s * d, d, float(d @ za) + s, tol=_TOL,
                                ahead=False)
            last[s] = z
            return float(tangent(jac, d)[2])

        try:
            s = brentq(turning, 0.0, float(np.linalg.norm(zb - za)), xtol=1e-10)
        except (ValueError, ConvergenceError, np.linalg.LinAlgError):
            continue
        if s not in last:
            turning(s)
        out.append(last[s])
    return out


def _at(sh: _Shooter, cv: Curve, frequency_hz: float) -> list[Orbit]:
    """Every orbit of a traced curve at one frequency (Hz): several inside a hysteresis loop,
    each reported at ``frequency_hz`` as given (not its round trip through the scaled omega)."""
    w = 2 * math.pi * frequency_hz / sh.ws
    zs = []
    pts = cv.points
    normal = np.array([0.0, 0.0, 1.0])
    for k in range(len(pts) - 1):
        a, b = pts[k][2] - w, pts[k + 1][2] - w
        if a == 0:
            zs.append(pts[k])
        elif a * b < 0:
            z = pts[k] + (pts[k + 1] - pts[k]) * a / (a - b)
            zs.append(correct(sh.residual, z, normal, w, tol=_TOL)[0])
    if pts[-1][2] == w:
        zs.append(pts[-1])
    return [replace(sh.orbit(z), frequency_hz=frequency_hz) for z in zs]


