"""Data of the paper's Figs. 3 and 4: undamped orbits, their spectra, and the release amplitudes.

Computing only; drawing is :func:`magfin.plotting.fig3.plot_fig3` and
:func:`magfin.plotting.fig4.plot_fig4`, which take these results.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.dynamics.equilibria import EquilibriumAnalysis
from magfin.dynamics.period import Backbone, center_and_limits, exact_period
from magfin.dynamics.simulate import DEFAULT_CONTACT, simulate
from magfin.dynamics.spectral import Spectrum, spectral_frequency
from magfin.physics.contact import Contact, contact_positions
from magfin.physics.energetics import potential
from magfin.physics.model import Model

FloatArray = NDArray[np.float64]


#: The release amplitudes of Figs. 3-4 (m): the paper does not give them; 1, 2 and 3 mm span the
#: paper design's well (saddles at +-3.48 mm) from nearly linear to strongly softened.
PAPER_AMPLITUDES = (1e-3, 2e-3, 3e-3)


def contact_free(model: Model, amplitudes: ArrayLike,
                 contact_distance: Contact = DEFAULT_CONTACT, *,
                 analysis: EquilibriumAnalysis | None = None) -> NDArray[np.bool_]:
    """Which releases (m from the center, at rest) swing clear of the magnets' contact zones.

    An orbit can lie inside the separatrix and still reach a magnet's body when the contact
    distance (m) exceeds the saddle's distance from the magnet; such releases cannot be simulated.
    ``analysis`` is ``analyse(model)`` if already at hand.

    Parameters
    ----------
    model : Model
        The model.
    amplitudes : array_like, m
        Releases from the center, any shape.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).
    analysis : EquilibriumAnalysis or None
        ``analyse(model)`` if at hand.

    Returns
    -------
    ndarray of bool
        The shape of ``amplitudes`` (at least 1-d).
    """
    a = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    bb = exact_period(model, a, analysis=analysis)
    left, right = contact_positions(model, contact_distance)
    return np.asarray((bb.turning_left > left) & (bb.turning_right < right))


def bounded_reach(model: Model, contact_distance: Contact = DEFAULT_CONTACT, *,
                  points: int = 400) -> tuple[float, float]:
    """(negative, positive) largest release at rest from the center (m) whose orbit stays inside
    the separatrix (or short of the magnets, without saddles) and clear of both magnets' contact
    zones, to 1/points of the separatrix distance (from below: never past it).

    Parameters
    ----------
    model : Model
        The model.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).
    points : int
        Resolution: fractions of the separatrix distance tried.

    Returns
    -------
    (float, float), m
    """
    an, _, limits = center_and_limits(model)
    fractions = np.linspace(0.999, 1.0 / points, points)
    out = []
    for lim in limits:
        ok = contact_free(model, fractions * lim, contact_distance, analysis=an)
        out.append(float(fractions[np.argmax(ok)] * lim) if ok.any() else 0.0)
    return out[0], out[1]


def figure_amplitudes(model: Model, contact_distance: Contact = DEFAULT_CONTACT
                      ) -> tuple[float, ...]:
    """:data:`PAPER_AMPLITUDES` if they fit inside the separatrix on the +x side and clear of the
    magnets, otherwise 0.3, 0.6 and 0.9 of the largest such reach (m).

    Parameters
    ----------
    model : Model
        The model.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).

    Returns
    -------
    tuple of float, m
    """
    an, _, limits = center_and_limits(model)
    if PAPER_AMPLITUDES[-1] < limits[1] and contact_free(model, PAPER_AMPLITUDES,
                                                         contact_distance, analysis=an).all():
        return PAPER_AMPLITUDES
    reach = min(-limits[0], limits[1])
    fractions = np.linspace(0.999, 0.01, 200)
    ok = contact_free(model, fractions * reach, contact_distance, analysis=an)
    reach *= float(fractions[np.argmax(ok)]) if ok.any() else 0.0
    if reach <= 0:
        raise MagfinError("contact_distance", contact_distance,
                          "a contact distance that leaves room for an orbit around the center")
    return (0.3 * reach, 0.6 * reach, 0.9 * reach)


@dataclass(frozen=True, eq=False)
class Fig3Data:
    """Phase-space trajectories and time series of the undamped fin (paper Fig. 3).

    Parameters
    ----------
    amplitudes : ndarray, m
        Release displacements from the center (m), at rest, shape (n,).
    t : ndarray
        Sample times (s), shape (m,).
    x, v : ndarray
        Positions (m) and velocities (m/s), shape (n, m).
    frequency_hz : ndarray, Hz
        Exact natural frequency of each orbit (Hz).
    center : float, m
        Center x* (m).
    saddles : tuple of float, m
        Positions of the saddles bounding the well (m).
    separatrix_x, separatrix_v : ndarray
        The separatrix through the lower saddle: positions (m) and upper-branch velocities (m/s).
    """

    amplitudes: FloatArray
    t: FloatArray
    x: FloatArray
    v: FloatArray
    frequency_hz: FloatArray
    center: float
    saddles: tuple[float, ...]
    separatrix_x: FloatArray
    separatrix_v: FloatArray



def fig3_data(model: Model, amplitudes: ArrayLike = (1e-3, 2e-3, 3e-3), *, t_end: float = 2.0,
              contact_distance: Contact = DEFAULT_CONTACT) -> Fig3Data:
    """Simulate the undamped orbits released at rest from ``x* + A`` for ``t_end`` (s).

    Default amplitudes 1, 2 and 3 mm (:data:`PAPER_AMPLITUDES`): for the paper's design they span
    the well from nearly linear (2.23 Hz) to strongly softened (1.61 Hz).

    Parameters
    ----------
    model : Model
        The model.
    amplitudes : array_like, m
        Releases from the center.
    t_end : float, s
        Duration of each run.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).

    Returns
    -------
    Fig3Data
    """
    t_end = check_finite("t_end", t_end, positive=True, unit="s")
    an, xc, limits = center_and_limits(model)
    exact = exact_period(model, amplitudes, analysis=an)
    undamped = model.replace(gamma=0.0)
    t = np.linspace(0.0, t_end, 2001)
    xs, vs = [], []
    for a in exact.amplitude:
        tr = simulate(undamped, xc + float(a), 0.0, t_end, t_eval=t,
                      contact_distance=contact_distance, detect_escape=False)
        xs.append(tr.x)
        vs.append(tr.v)
    saddles = tuple(s.x for s in (an.saddle_left, an.saddle_right) if s is not None)
    if an.barrier is None:  # no saddles, no separatrix: every orbit short of a magnet closes
        sx = sv = np.empty(0)
    else:
        sx = xc + np.linspace(limits[0], limits[1], 801)
        ev = an.barrier + float(potential(model, xc))
        sv = np.sqrt(np.maximum(2 * (ev - potential(model, sx)), 0.0))
    return Fig3Data(exact.amplitude, t, np.array(xs), np.array(vs), exact.frequency_hz, xc,
                    saddles, sx, sv)


@dataclass(frozen=True, eq=False)
class Fig4Data:
    """Power spectra of the Fig. 3 orbits and the backbone (paper Fig. 4 and its inset).

    Parameters
    ----------
    spectra : Spectrum
        Spectra of the main orbits (the Fig. 3 amplitudes).
    inset : Spectrum
        Spectral main frequencies at more amplitudes (for the inset).
    backbone : Backbone
        :func:`exact_period` on a dense amplitude grid across the well (the inset's curve).
    limits : (float, float), m
        Separatrix distances (negative, positive) from the center (m).
    """

    spectra: Spectrum
    inset: Spectrum
    backbone: Backbone
    limits: tuple[float, float]



def fig4_data(model: Model, amplitudes: ArrayLike = (1e-3, 2e-3, 3e-3), *, t_sim: float = 20.0,
              inset_points: int = 8, contact_distance: Contact = DEFAULT_CONTACT,
              record: str = "periodic") -> Fig4Data:
    """Spectra of the orbits released at ``amplitudes`` (m) over ``t_sim`` (s), and the inset.

    The inset has ``inset_points`` spectral estimates spread over (0, 0.97) of the positive-side
    separatrix distance and the exact backbone on 400 amplitudes across both sides.

    Both are of the model's conservative part (:meth:`Model.conservative`: no damping, no drag):
    the backbone is the free orbits' frequency, and a spectral peak of a drag-damped orbit (a
    fin in water) measures something else, a decaying amplitude's mean frequency.

    Parameters
    ----------
    model : Model
        The model.
    amplitudes : array_like, m
        Releases from the center.
    t_sim : float, s
        Record length of each spectrum.
    inset_points : int
        Spectral estimates in the inset.
    contact_distance : float or (float, float), m
        One for both sides or (left, right).
    record : str
        How each record is made (:func:`~magfin.dynamics.spectral.spectral_frequency`):
        ``"periodic"`` (one simulated period repeated) or ``"simulate"`` (the whole record).

    Returns
    -------
    Fig4Data
    """
    if isinstance(inset_points, bool) or not isinstance(inset_points, int) or inset_points < 1:
        raise MagfinError("inset-points", inset_points, "an integer >= 1")
    model = model.conservative()
    an, _, limits = center_and_limits(model)
    spectra = spectral_frequency(model, amplitudes, t_sim=t_sim,
                                 contact_distance=contact_distance, analysis=an, record=record)
    ia = limits[1] * np.linspace(0.97 / inset_points, 0.97, inset_points)
    ia = ia[contact_free(model, ia, contact_distance, analysis=an)]
    inset = spectral_frequency(model, ia, t_sim=t_sim, contact_distance=contact_distance,
                               analysis=an, record=record)
    grid = np.concatenate([limits[0] * (1 - np.geomspace(1e-4, 1, 200)),
                           limits[1] * (1 - np.geomspace(1, 1e-4, 200))])
    grid = grid[contact_free(model, grid, contact_distance, analysis=an)]
    return Fig4Data(spectra, inset, exact_period(model, grid, analysis=an), limits)
