"""The paper's route to the backbone (Fig. 4): simulate, window, power spectrum, main peak.

Simulate the undamped orbit, take the power spectrum of x(t) under a Hann window and read its main
component, refined between bins. A record of length T_sim resolves 1/T_sim: the highest bin alone
lands within half a bin of the true frequency; the interpolation brings it much closer (see
:class:`Spectrum`). :func:`magfin.dynamics.period.exact_period` is the reference it is compared
with.

The undamped orbit released at rest is periodic (an autonomous conservative system), so the
record is built from one simulated period, x(t) = x(t mod T) with T the quadrature period of
:func:`~magfin.dynamics.period.exact_period` (``record="periodic"``, the default): the same
samples as the long run to the integration's accuracy, at 1/(T_sim f) of its cost. The period
is checked against the run itself (the orbit must return to its release within
:data:`CLOSURE_RTOL` of the amplitude, and touch no magnet), else the whole record is simulated
(``record="simulate"``, always available).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.dynamics.equilibria import EquilibriumAnalysis, analyse
from magfin.dynamics.period import exact_period
from magfin.dynamics.simulate import DEFAULT_CONTACT, simulate
from magfin.physics.contact import Contact
from magfin.physics.model import Model

FloatArray = NDArray[np.float64]

#: Largest |x(T) - x(0)| / |A| of the one simulated period before the record falls back to the
#: long run: 1e4 times the DOP853 tolerance of a period, and ~1e-9 of a bin of phase drift over
#: the record's ~40 periods (T's quadrature error is ~1e-13 relative).
CLOSURE_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Main frequency of simulated orbits from their power spectra (the paper's Fig. 4).

    Parameters
    ----------
    amplitude : ndarray, m
        Release displacements from the center (m), shape (n,).
    frequency_hz : ndarray, Hz
        Main component, refined between bins by the Hann-window amplitude ratio (Hz).
    peak_bin_hz : ndarray, Hz
        Frequency of the highest bin alone (Hz): within half a bin of the truth.
    exact_hz : ndarray, Hz
        :func:`natural_frequency` of the same orbits (Hz).
    resolution_hz : float, Hz
        Bin spacing 1/T_sim (Hz).
    t_sim : float, s
        Record length (s).
    freqs : ndarray
        Frequencies of the spectrum (Hz), shape (m,).
    power : ndarray
        One-sided power spectral density of x - mean(x), Hann window (m^2/Hz), shape (n, m).
    """

    amplitude: FloatArray
    frequency_hz: FloatArray
    peak_bin_hz: FloatArray
    exact_hz: FloatArray
    resolution_hz: float
    t_sim: float
    freqs: FloatArray
    power: FloatArray

    @property
    def error_hz(self) -> FloatArray:
        """Interpolated spectral estimate minus the exact frequency (Hz)."""
        return np.asarray(self.frequency_hz - self.exact_hz)

    def to_dict(self) -> dict[str, Any]:
        """Points in the order given, with the exact value and the resolution 1/T_sim.

        Returns
        -------
        dict of str to Any
            t_sim (s), resolution_hz (Hz) and points: amplitude (m), period (s), frequencies (Hz).
        """
        return {"method": "spectral", "t_sim": self.t_sim, "resolution_hz": self.resolution_hz,
                "points": [{"amplitude": float(a), "period": float(1 / f), "frequency_hz": float(f),
                            "peak_bin_hz": float(fb), "exact_frequency_hz": float(fe),
                            "error_hz": float(f - fe)}
                           for a, f, fb, fe in zip(self.amplitude, self.frequency_hz,
                                                   self.peak_bin_hz, self.exact_hz, strict=True)]}


def _peak(freqs: FloatArray, mag: FloatArray) -> tuple[float, float]:
    """Highest bin (DC excluded) and its refinement for a Hann window.

    For one tone at bin k + d the Hann window gives |X_(k+1)|/|X_k| = (1+d)/(2-d) exactly, so
    d = (2r - 1)/(1 + r); what remains is leakage from the mirror frequency and the harmonics, at
    least 2 f/df bins away, where Hann's side lobes have fallen like 1/distance^3.
    """
    k = 1 + int(np.argmax(mag[1:-1]))
    df = freqs[1] - freqs[0]
    left, mid, right = mag[k - 1], mag[k], mag[k + 1]
    if right >= left:
        d = (2 * right - mid) / (mid + right)
    else:
        d = -(2 * left - mid) / (mid + left)
    return float(freqs[k]), float(freqs[k] + d * df)


def spectral_frequency(model: Model, amplitudes: ArrayLike, *, t_sim: float = 20.0,
                       sample_rate: float | None = None, rtol: float = 1e-10,
                       contact_distance: Contact = DEFAULT_CONTACT,
                       analysis: EquilibriumAnalysis | None = None,
                       record: str = "periodic") -> Spectrum:
    """The paper's method: simulate, window, power spectrum, interpolated main peak.

    Parameters
    ----------
    model : Model
        Model constants (damping ignored: the undamped orbit, as in the paper's Fig. 4).
    amplitudes : array_like, m
        Release displacements A from the center (m), at rest; inside the separatrix.
    t_sim : float
        Record length (s); the spectrum's resolution is 1/t_sim (Hz).
    sample_rate : float or None, Hz
        Samples per second (Hz); default 64 samples per small-amplitude period (at least 64 Hz),
        far above the few harmonics that carry power.
    rtol : float
        Relative tolerance of the DOP853 integration.
    contact_distance : float or (float, float), m
        Contact distance of the fin magnet (m), passed to the simulator.
    analysis : EquilibriumAnalysis or None
        ``analyse(model)``, if already at hand (saves the fixed-point search).
    record : str
        ``"periodic"``: simulate one period and repeat it over the record (module notes);
        ``"simulate"``: integrate the whole record (the paper's literal route, ~40x the cost).

    Returns
    -------
    Spectrum
    """
    if record not in ("periodic", "simulate"):
        raise MagfinError("record", record, "'periodic' or 'simulate'")
    t_sim = check_finite("t-sim", t_sim, positive=True, unit="s")
    an = analyse(model.replace(gamma=0.0)) if analysis is None else analysis
    exact = exact_period(model, amplitudes, analysis=an)
    undamped = model.replace(gamma=0.0)
    f0 = 1 / exact_period(model, [0.0], analysis=an).period[0]
    fs = max(64.0, 64 * f0) if sample_rate is None else check_finite(
        "sample-rate", sample_rate, positive=True, unit="Hz")
    f_lo = min(f0, float(exact.frequency_hz.min()))
    f_hi = max(f0, float(exact.frequency_hz.max()))
    if fs < 4 * f_hi:
        raise MagfinError("sample-rate", fs, f"at least 4 samples per period: >= {4 * f_hi:.6g} Hz")
    n = round(t_sim * fs)
    if t_sim * f_lo < 4:
        raise MagfinError("t-sim", t_sim, f"a record of at least 4 periods: >= {4 / f_lo:.6g} s")
    if np.any(exact.amplitude == 0):
        raise MagfinError("amplitude", 0.0, "nonzero release displacements (m): the orbit at "
                          "rest has no spectrum")
    t = np.arange(n) / fs
    win = np.hanning(n + 1)[:-1]  # periodic Hann: the exact ratio formula of _peak holds for it
    freqs = np.fft.rfftfreq(n, 1 / fs)
    power = np.empty((exact.amplitude.size, freqs.size))
    main = np.empty(exact.amplitude.size)
    peak_bin = np.empty(exact.amplitude.size)
    for i, a in enumerate(exact.amplitude):
        x = None
        if record == "periodic":
            x = _periodic_record(undamped, exact.center, float(a), float(exact.period[i]), t,
                                 rtol, contact_distance)
        if x is None:
            tr = simulate(undamped, exact.center + float(a), 0.0, t[-1] + 1 / fs, t_eval=t,
                          rtol=rtol, atol=1e-9 * abs(float(a)),
                          contact_distance=contact_distance, detect_escape=False)
            x = tr.x[:n]
        x = x - x.mean()
        spec = np.fft.rfft(x * win)
        power[i] = 2 * np.abs(spec) ** 2 / (fs * np.sum(win**2))
        peak_bin[i], main[i] = _peak(freqs, np.abs(spec))
    return Spectrum(amplitude=exact.amplitude, frequency_hz=main, peak_bin_hz=peak_bin,
                    exact_hz=exact.frequency_hz, resolution_hz=1 / (n / fs), t_sim=n / fs,
                    freqs=freqs, power=power)


def _periodic_record(undamped: Model, center: float, a: float, period: float, t: FloatArray,
                     rtol: float, contact_distance: Contact) -> FloatArray | None:
    """x at the times ``t`` (s) from one simulated period ``period`` (s) of the orbit released
    at rest from center + a (m), or None if that run touches a magnet or does not close."""
    phase, back = np.unique(np.mod(t, period), return_inverse=True)
    te = np.append(phase[phase < period], period)
    tr = simulate(undamped, center + a, 0.0, period, t_eval=te, rtol=rtol, atol=1e-9 * abs(a),
                  contact_distance=contact_distance, detect_escape=False)
    if tr.events or tr.x.size != te.size or abs(tr.x[-1] - tr.x[0]) > CLOSURE_RTOL * abs(a):
        return None
    return np.asarray(tr.x[:-1][back] if te.size == phase.size + 1 else tr.x[back])


# --------------------------------------------------------------------------- lookup table

