"""What makes a build impossible as a whole, on arrays: the design path's refusals of a
combination of sampled parameters.

:class:`magfin.design.Design` refuses a design whose fin would sit inside a fixed magnet at rest
(a magnet next to the fin nearer than its contact distance, half the sum of the two magnets'
lengths unless ``contact_distance`` is stated), whose winding is narrower than the magnet it is
wound on (``coil.inner_radius`` below that magnet's radius) or reaches the fin at rest (its inner
face nearer the fin magnet's center than the fin magnet's half length, or the beam's half
thickness when the magnet passes the bore: :func:`magfin.design.adapters.coil_pair`), and under
the exact and the magpylib law a stated contact distance at which the magnets would overlap.
One parameter at a time these are the ranges of :func:`magfin.studies.tolerance_tables.table`;
together (a longer magnet moved nearer the fin, a thicker beam with a longer coil) they are
checked here for every build from its own parameters (:meth:`Geometry.parameters`), and the
contact distances of every build are computed from them (:meth:`Geometry.contact_sides`, the rule of
:attr:`Design.contact_sides`), not composed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from magfin.design import Design
    from magfin.studies.tolerance_builds import Builds
    from magfin.studies.tolerance_dimensions import Dimension

FloatArray = NDArray[np.float64]

#: The parts' sizes a build's failure depends on, by the dimension label that sets each.
GEOMETRY = ("magnets.radius.left", "magnets.radius.right", "magnets.length.left",
            "magnets.length.right", "fin_magnet.radius", "fin_magnet.length", "fin.thickness")

INSIDE = ("the fin would sit inside a magnet (a magnet next to the fin closer than the "
          "contact distance)")
WINDING = ("coil.length: a winding clear of the fin at rest (its inner face nearer the fin than "
           "the fin magnet's half length, or the beam's half thickness)")
BORE = "coil.inner_radius: a bore around the fixed magnet (>= the magnet's radius)"
OVERLAP = ("contact_distance: >= half the sum of the magnets' lengths under the exact or "
           "magpylib law "
           "(closer, the magnets overlap)")


@dataclass(frozen=True)
class Geometry:
    """What the failure checks need of the design (picklable: sent to a scheduler's tasks).

    Parameters
    ----------
    nominal : dict of str to float
        Each of :data:`GEOMETRY` -> its nominal value (m; NaN where the design does not give it).
    columns : dict of str to int
        Each of :data:`GEOMETRY` that is sampled -> its column in the builds' values.
    contact_distance : float or None, m
        The design's stated contact distance; None: from the magnets' lengths.
    exact : bool
        Whether the force law is the exact or magpylib's (its contact must clear the magnets'
        faces).
    coil_offset : float, m
        The winding's offset along the axis (``coil.offset``).
    coil_length : float, m
        The winding's length (``coil.length``).
    coil_inner_radius : float, m
        The winding's bore radius (``coil.inner_radius``).
    """

    nominal: dict[str, float]
    columns: dict[str, int]
    contact_distance: float | None
    exact: bool
    coil_offset: float
    coil_length: float
    coil_inner_radius: float

    @classmethod
    def of(cls, design: Design, dims: tuple[Dimension, ...]) -> Geometry:
        """The geometry of ``design`` with the sampled dimensions ``dims``.

        Parameters
        ----------
        design : Design
            The nominal design.
        dims : tuple of Dimension
            The sample dimensions (those of :data:`GEOMETRY` become columns).

        Returns
        -------
        Geometry
            The nominal sizes, the sampled columns and the coil's geometry.
        """
        li, ri = design.magnets[design.left_index], design.magnets[design.right_index]
        nominal = {"magnets.radius.left": li.radius, "magnets.radius.right": ri.radius,
                   "magnets.length.left": li.length, "magnets.length.right": ri.length,
                   "fin_magnet.radius": design.fin_magnet.radius,
                   "fin_magnet.length": design.fin_magnet.length,
                   "fin.thickness": design.fin.thickness}
        w = design.coil
        return cls({k: math.nan if v is None else float(v) for k, v in nominal.items()},
                   {d.label: j for j, d in enumerate(dims) if d.label in GEOMETRY},
                   None if design.contact_distance is None else float(design.contact_distance),
                   design.force_law in ("exact", "magpylib"), float(w.offset), float(w.length),
                   float(w.inner_radius))

    def parameters(self, values: FloatArray) -> dict[str, FloatArray]:
        """Each of :data:`GEOMETRY` for every build (rows of ``values``): the sampled value
        where a dimension sets it, else the nominal (NaN where the design does not give it).

        Parameters
        ----------
        values : ndarray, shape (rows, dimensions), SI
            The builds' dimension values.

        Returns
        -------
        dict of str to ndarray, shape (rows,), m
            Each part size of :data:`GEOMETRY` for every build.
        """
        out = {k: np.full(values.shape[0], v) for k, v in self.nominal.items()}
        for k, j in self.columns.items():
            out[k] = values[:, j].astype(float)
        return out

    def _magnet_contact(self, length: FloatArray, fin_length: FloatArray) -> FloatArray:
        if self.contact_distance is not None:
            return np.full(length.shape, self.contact_distance)
        return np.where(np.isfinite(length), (length + fin_length) / 2, 3e-3)

    def _winding_contact(self, p: dict[str, FloatArray]) -> FloatArray:
        thick = p["fin.thickness"]
        plunger = (p["fin_magnet.radius"] < self.coil_inner_radius) & np.isfinite(thick)
        block = np.where(plunger, thick / 2, p["fin_magnet.length"] / 2)
        return np.asarray(np.maximum(0.0, self.coil_offset + self.coil_length / 2 + block))

    def contact_sides(self, p: dict[str, FloatArray]) -> FloatArray:
        """(rows, 2) contact distances (m), left and right, of every build.

        Parameters
        ----------
        p : dict of str to ndarray, m
            The builds' part sizes (:meth:`parameters`).

        Returns
        -------
        ndarray, shape (rows, 2), m
            The larger of the magnet's and the winding's contact distance, each side.
        """
        w = self._winding_contact(p)
        fl = p["fin_magnet.length"]
        return np.column_stack([
            np.maximum(self._magnet_contact(p["magnets.length.left"], fl), w),
            np.maximum(self._magnet_contact(p["magnets.length.right"], fl), w)])

    def failures(self, b: Builds, p: dict[str, FloatArray]
                 ) -> list[tuple[str, NDArray[np.bool_]]]:
        """(reason, builds refused for it), in the design path's order of checks.

        Parameters
        ----------
        b : Builds
            The builds' composed constants (their magnets' positions).
        p : dict of str to ndarray, m
            The builds' part sizes (:meth:`parameters`).

        Returns
        -------
        list of (str, ndarray of bool)
            Each check's refusal (:data:`INSIDE`, :data:`BORE`, ...) and the builds it refuses.
        """
        n = b.nominal
        xl, xr = b.pos[:, n.left], b.pos[:, n.right]
        fl = p["fin_magnet.length"]
        out = []
        if self.exact and self.contact_distance is not None:
            touch = np.maximum(p["magnets.length.left"], p["magnets.length.right"]) + fl
            out.append((OVERLAP, np.asarray(self.contact_distance < touch / 2 * (1 - 1e-12))))
        ml = self._magnet_contact(p["magnets.length.left"], fl)
        mr = self._magnet_contact(p["magnets.length.right"], fl)
        out.append((INSIDE, np.asarray((ml >= -xl) | (mr >= xr))))
        r = self.coil_inner_radius
        with np.errstate(invalid="ignore"):
            out.append((BORE, np.asarray((p["magnets.radius.left"] > r)
                                         | (p["magnets.radius.right"] > r))))
        w = self._winding_contact(p)
        out.append((WINDING, np.asarray((w >= -xl) | (w >= xr))))
        return out
