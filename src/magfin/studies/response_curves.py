"""Data of the forced-response figure: the fin's steady amplitude under a drive F0 cos(2 pi f t)
on its magnet, against f, for several F0, over the backbone of its free oscillations.

Each curve is :func:`magfin.dynamics.forced.frequency_response` (shooting and continuation in f,
through the folds of this softening oscillator, with each orbit's Floquet stability). The backbone
is
:func:`magfin.dynamics.period.exact_period` (the undamped orbits' half peak-to-peak amplitude
against their
frequency): the response curves lean along it.

A steady response needs damping: a design that states none is driven at
:data:`ASSUMED_DAMPING_RATIO` (said in the report). The forces are chosen for the design: F0 is
what gives a linear peak (:func:`drive_forces`) of :data:`PEAK_FRACTIONS` of the bounded reach (the
nearer release limit, clear of the magnets), rounded to two digits, so that the smallest curve is
nearly linear and the largest approaches the well's edge.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.arclength import ConvergenceError
from magfin.core.errors import MagfinError
from magfin.core.jsonutil import clean
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.forced import Drive, frequency_response
from magfin.dynamics.period import exact_period
from magfin.physics.model import Model

if TYPE_CHECKING:
    from magfin.design import Design

#: Damping ratio Q (gamma = 2 Q sqrt(k)) of the forced response when the design states none.
ASSUMED_DAMPING_RATIO = 0.02
#: Linear peak amplitude of each curve, as a fraction of the bounded reach.
PEAK_FRACTIONS = (0.15, 0.3, 0.6)
#: Drive frequencies drawn, as fractions of the small-amplitude natural frequency; the lower end
#: moves down to 0.75 of the damped linear peak sqrt(k_eff - gamma^2/2) / 2 pi if that is lower
#: (heavy damping moves the peak down).
FREQUENCY_SPAN = (0.7, 1.25)
#: Continuation step (scaled arclength) of the report's curves: 0.05 gives 23-45 orbits a
#: curve (the figure's three curves 0.1 CPU-s on the paper's design with the compiled shooting
#: loaded, 1.4 CPU-s through solve_ivp); the folds are located by brentq regardless.
STEP = 0.05


@dataclass(frozen=True)
class ResponseCurve:
    """One frequency-response curve as drawn.

    Parameters
    ----------
    force : float, N
        F0 (N).
    frequency_hz, amplitude : ndarray, m
        Along the curve in arclength order, the folds included: Hz, half peak-to-peak (m);
        shape (n,).
    stable : ndarray
        Whether each orbit is stable (both Floquet multipliers inside the unit circle).
    folds : tuple of (float, float)
        (frequency in Hz, amplitude in m) of each fold: where the steady amplitude jumps.
    end : str
        Why the continuation stopped ("end": the frequency range's end; "no start": no orbit at
        the first frequency, nothing drawn; else the orbit reached a magnet or escaped the
        well).
    """

    force: float
    frequency_hz: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    stable: NDArray[np.bool_]
    folds: tuple[tuple[float, float], ...]
    end: str

    @property
    def jumps(self) -> tuple[tuple[float, float, float], ...]:
        """(frequency in Hz, amplitude before, after; m) at each fold with a stable orbit to
        land on at its frequency: the amplitude after is linear interpolation along the curve
        (a few per cent at the figure's step)."""
        out = []
        for f, a in self.folds:
            after = _other_stable(self, f, a)
            if after is not None:
                out.append((f, a, after))
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """The curve as plain JSON data.

        Returns
        -------
        dict of str to Any
            force_amplitude (N), frequency_hz (Hz), amplitude (m), stable, folds, jumps, end.
        """
        return {"force_amplitude": self.force, "frequency_hz": self.frequency_hz.tolist(),
                "amplitude": self.amplitude.tolist(), "stable": self.stable.tolist(),
                "folds": [{"frequency_hz": f, "amplitude": a} for f, a in self.folds],
                "jumps": [{"frequency_hz": f, "from": a, "to": b} for f, a, b in self.jumps],
                "end": self.end}


def curve_from_dict(d: dict[str, Any], force: float) -> ResponseCurve:
    """The curve of a ``ResponseResult.to_dict()`` (the ``magfin response --json`` object) for a
    drive of F0 = ``force`` (N), each fold inserted (as a stable end) into the step where the
    stability changes next to it, so that the stable and unstable runs meet there.

    Parameters
    ----------
    d : dict of str to Any
        A ``ResponseResult.to_dict()``.
    force : float, N
        Drive amplitude F0.

    Returns
    -------
    ResponseCurve
    """
    pts = d.get("traced", d["points"])  # frequencies alone: the curve traced to find them
    f = [float(p["frequency_hz"]) for p in pts]
    a = [float(p["amplitude"]) for p in pts]
    st = [bool(p["stable"]) for p in pts]
    folds = tuple((float(x["frequency_hz"]), float(x["amplitude"])) for x in d["folds"])
    scale_f = (max(f) - min(f)) or 1.0 if f else 1.0
    scale_a = max(a) or 1.0 if a else 1.0

    def gap(k: int, ff: float, fa: float) -> float:
        return min(math.hypot((f[j] - ff) / scale_f, (a[j] - fa) / scale_a) for j in (k, k + 1))

    for ff, fa in folds:
        changes = [k for k in range(len(st) - 1) if st[k] != st[k + 1]]
        if not changes:
            continue
        k = min(changes, key=lambda k: gap(k, ff, fa))
        f.insert(k + 1, ff)
        a.insert(k + 1, fa)
        st.insert(k + 1, True)
    return ResponseCurve(force, np.array(f), np.array(a), np.array(st), folds, d["end"])


@dataclass(frozen=True)
class Backbone:
    """The free oscillations' frequency (Hz) against their half peak-to-peak amplitude (m).

    Parameters
    ----------
    frequency_hz : ndarray, shape (n,), Hz
        Free-oscillation frequency.
    amplitude : ndarray, shape (n,), m
        Half peak-to-peak amplitude.
    """

    frequency_hz: NDArray[np.float64]
    amplitude: NDArray[np.float64]


@dataclass(frozen=True)
class ResponseFigure:
    """The curves, the backbone, and the drive's setting.

    Parameters
    ----------
    curves : tuple of ResponseCurve
        One per F0, smallest first.
    backbone : Backbone
        Of the undamped model.
    damping_ratio, gamma : float, s^-1
        The damping of the response (Q; s^-1).
    assumed : bool
        Whether Q is :data:`ASSUMED_DAMPING_RATIO` (the design states no damping).
    natural_hz : float, Hz
        Small-amplitude natural frequency sqrt(Det(x*)) / 2 pi (Hz).
    reach : float, m
        The nearer bounded release from the center (m).
    mass : float, kg
        Moving mass (kg).
    """

    curves: tuple[ResponseCurve, ...]
    backbone: Backbone
    damping_ratio: float
    gamma: float
    assumed: bool
    natural_hz: float
    reach: float
    mass: float

    def to_dict(self) -> dict[str, Any]:
        """The figure as plain JSON data (NaN as None).

        Returns
        -------
        dict of str to Any
            curves, backbone, damping_ratio (-), gamma (s^-1), damping_assumed, natural_frequency_hz
            (Hz), reach (m), mass (kg).
        """
        return clean({"curves": [c.to_dict() for c in self.curves],
                      "backbone": {"frequency_hz": self.backbone.frequency_hz.tolist(),
                                   "amplitude": self.backbone.amplitude.tolist()},
                      "damping_ratio": self.damping_ratio, "gamma": self.gamma,
                      "damping_assumed": self.assumed, "natural_frequency_hz": self.natural_hz,
                      "reach": self.reach, "mass": self.mass})


def backbone(model: Model, reach: float, points: int = 60) -> Backbone:
    """The backbone from the center out to 0.98 of ``reach`` (m) on the +x side.

    Parameters
    ----------
    model : Model
        The model (its damping is ignored).
    reach : float, m
        Release displacement that bounds the curve.
    points : int
        Amplitudes.

    Returns
    -------
    Backbone
    """
    bb = exact_period(model.replace(gamma=0.0), np.linspace(0.0, 0.98 * reach, points))
    return Backbone(np.asarray(bb.frequency_hz),
                    np.asarray(0.5 * (bb.turning_right - bb.turning_left)))


def drive_forces(model: Model, mass: float, reach: float) -> tuple[float, ...]:
    """F0 (N) whose linear peak amplitude is each of :data:`PEAK_FRACTIONS` of ``reach`` (m),
    two significant digits. The linear peak of x'' = -k_eff x - gamma x' + U cos(w t) is
    U / (gamma sqrt(k_eff - gamma^2/4)) when k_eff > gamma^2/2, else the static U / k_eff.

    Parameters
    ----------
    model : Model
        The model (with a center).
    mass : float, kg
        Moving mass.
    reach : float, m
        The well's reach on the +x side.

    Returns
    -------
    tuple of float, N
    """
    an = analyse(model)
    assert an.center is not None
    k_eff, g = an.center.det, model.gamma
    gain = g * math.sqrt(k_eff - 0.25 * g * g) if k_eff > 0.5 * g * g else k_eff
    return tuple(float(f"{frac * reach * gain * mass:.2g}") for frac in PEAK_FRACTIONS)


def response_figure(design: Design, *, forces: Sequence[float] | None = None,
                    step: float = STEP) -> ResponseFigure:
    """The forced-response curves of ``design`` (its damping, or :data:`ASSUMED_DAMPING_RATIO`).

    Parameters
    ----------
    design : Design
        A design with a center.
    forces : sequence of float or None, N
        Drive amplitudes F0 (N); default :func:`drive_forces`.
    step : float
        Continuation step (scaled arclength).

    Returns
    -------
    ResponseFigure

    Raises
    ------
    MagfinError
        If the design has no center (nothing to oscillate about).
    """
    from magfin.studies.orbit_sets import bounded_reach

    gamma, q = design.damping
    assumed = gamma == 0.0
    if assumed:
        design = design.override(damping_ratio=ASSUMED_DAMPING_RATIO)
        gamma, q = design.damping
    model = design.model()
    an = analyse(model.replace(gamma=0.0))
    if an.center is None or an.center.det <= 0:
        raise MagfinError("design", design.name, "a design with a center to oscillate about")
    reach = min(abs(v) for v in bounded_reach(model, design.contact))
    f0 = math.sqrt(an.center.det) / (2 * math.pi)
    damped_peak = math.sqrt(max(an.center.det - 0.5 * gamma**2, 0.25 * an.center.det))
    lo = min(FREQUENCY_SPAN[0] * f0, 0.75 * damped_peak / (2 * math.pi))
    hi = FREQUENCY_SPAN[1] * f0
    curves = []
    chosen = drive_forces(model, design.mass, reach) if forces is None else tuple(forces)
    for force in chosen:
        try:
            res = frequency_response(model, Drive.from_force(force, design.mass), lo, hi,
                                     ds=step, ds_max=step)
        except (ConvergenceError, np.linalg.LinAlgError):
            # no periodic orbit to start from at the lowest frequency (the drive throws the
            # fin out of the well there): said in the text, nothing drawn
            empty = np.zeros(0)
            curves.append(ResponseCurve(force, empty, empty, np.zeros(0, dtype=bool), (),
                                        "no start"))
            continue
        curves.append(curve_from_dict(res.to_dict(), force))
    if not any(len(c.frequency_hz) for c in curves):
        raise MagfinError("force amplitude", list(chosen), "a drive with a steady orbit at "
                          f"{lo:.4g} Hz (Newton found none)")
    return ResponseFigure(tuple(curves), backbone(model, reach), q, gamma, assumed, f0, reach,
                          design.mass)


def _other_stable(curve: ResponseCurve, frequency: float, amplitude: float) -> float | None:
    """The amplitude (m) of the stable orbit at ``frequency`` (Hz) farthest from ``amplitude``
    (where the fin lands after the jump), by linear interpolation along the curve."""
    f, a, s = curve.frequency_hz, curve.amplitude, curve.stable
    found = []
    for k in range(len(f) - 1):
        if s[k] and s[k + 1] and (f[k] - frequency) * (f[k + 1] - frequency) <= 0 \
                and f[k] != f[k + 1]:
            found.append(a[k] + (a[k + 1] - a[k]) * (frequency - f[k]) / (f[k + 1] - f[k]))
    return max(found, key=lambda v: abs(v - amplitude)) if found else None


def designer_text(fig: ResponseFigure) -> str:
    """What the curves mean for a designer: the drive frequencies with one steady motion, the
    band with two (and the jumps at its ends), a drive that reaches the well's edge.

    Parameters
    ----------
    fig : ResponseFigure
        The curves.

    Returns
    -------
    str
        Plain-text paragraphs.
    """
    damp = (f"Q = {fig.damping_ratio:g} (assumed: the design states no damping, and without "
            "damping there is no steady response)" if fig.assumed else
            f"the design's damping Q = {fig.damping_ratio:g}")
    text = [f"Driven by F0 cos(2 pi f t) on the fin magnet with {damp}, the fin resonates near "
            f"its small-amplitude natural frequency {fig.natural_hz:.4g} Hz; the magnets soften "
            "the spring, so a larger drive leans the resonance along the backbone to lower "
            "frequencies."]
    for c in fig.curves:
        force = f"F0 = {1e3 * c.force:.2g} mN"
        if not len(c.frequency_hz):
            text.append(f"At {force} no steady orbit was found even at the lowest frequency "
                        "drawn: this drive is too strong for the well.")
        elif c.end != "end":
            text.append(f"At {force} the steady orbit reaches the edge of the well near "
                        f"{c.frequency_hz[-1]:.4g} Hz: the fin escapes to a magnet; no drive "
                        "frequency near there is safe at this force.")
        elif len(c.jumps) >= 2:
            (fa, aa, da), (fb, ab, ub) = sorted(c.jumps)[:2]
            text.append(
                f"At {force} two stable motions coexist between {fa:.4g} and {fb:.4g} Hz (an "
                "unstable one between them): there the amplitude depends on the history, and a "
                "disturbance can switch it. Sweeping the drive up, the amplitude jumps up at "
                f"{fb:.4g} Hz from {1e3 * ab:.3g} mm to about {1e3 * ub:.2g} mm; sweeping down, "
                f"it jumps down at {fa:.4g} Hz from {1e3 * aa:.3g} mm to about {1e3 * da:.2g} mm. "
                f"Outside {fa:.4g} to {fb:.4g} Hz the steady motion is unique.")
        else:
            k = int(np.argmax(c.amplitude))
            where = (f"peak {1e3 * c.amplitude[k]:.3g} mm at {c.frequency_hz[k]:.4g} Hz"
                     if 0 < k < len(c.amplitude) - 1 else
                     f"largest {1e3 * c.amplitude[k]:.3g} mm at the end of the range drawn, "
                     f"{c.frequency_hz[k]:.4g} Hz")
            text.append(f"At {force} the steady motion is unique at every drive frequency "
                        f"drawn ({where}): any of them is safe.")
    text.append(f"The largest bounded release is {1e3 * fig.reach:.3g} mm from the center: a "
                "steady amplitude near it leaves no margin against an escape over a saddle.")
    return " ".join(text)
