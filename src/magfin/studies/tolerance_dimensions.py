"""The sample dimensions of a tolerance study, and a build made through the one design path.

A build is the design with each spread dimension set to its sampled value through the one design
path (:func:`magfin.design.families.design_family` and :meth:`Design.override`).
:func:`dimensions` turns the spreads into one :class:`Dimension` per sampled parameter (a spread
of both magnets gives one each), :func:`build` makes one build from its values, and
:func:`relaxed` takes away the per-build checks for the tables of one parameter at a time.
:mod:`magfin.studies.tolerance_builds` composes many builds' constants at once instead.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.design.families import design_family
from magfin.studies.tolerance_sampling import Spread

if TYPE_CHECKING:
    from magfin.design import Design

FloatArray = NDArray[np.float64]
Setter = Callable[["Design", float], "Design"]


@dataclass(frozen=True)
class Dimension:
    """One independent sample dimension: its label, nominal value and setter on a design.

    Parameters
    ----------
    label : str
        The parameter sampled: a spread's name, or one magnet's of a spread of both (``c1``,
        ``x2``, ``magnets.remanence.left``).
    spread : Spread
        The spread it is drawn from (:mod:`magfin.studies.tolerance_sampling`).
    nominal : float
        The design's own value (SI unit of the parameter).
    setter : callable
        (design, value) -> the design with this parameter set to value, through the one path.
    """

    label: str
    spread: Spread
    nominal: float
    setter: Setter

    def value(self, z: FloatArray) -> FloatArray:
        """Sampled values (units of the parameter) from standard deviates ``z``.

        Parameters
        ----------
        z : ndarray
            Standard deviates (dimensionless), any shape.

        Returns
        -------
        ndarray
            ``nominal (1 + sigma z)`` for a relative spread, else ``nominal + sigma z`` (SI
            unit of the parameter), the shape of ``z``.
        """
        s = self.spread
        return self.nominal * (1 + s.sigma * z) if s.relative else self.nominal + s.sigma * z


def _magnet_setter(index: int, key: str) -> Setter:
    def setter(design: Design, v: float) -> Design:
        mags = list(design.magnets)
        change: dict[str, Any] = {key: v}
        mags[index] = dataclasses.replace(mags[index], **change)
        return design.replace(magnets=tuple(mags))
    return setter


def dimensions(design: Design, spreads: tuple[Spread, ...]) -> tuple[Dimension, ...]:
    """The sample dimensions of ``spreads`` on ``design``, each checked through the one path.

    Parameters
    ----------
    design : Design
        The nominal design.
    spreads : tuple of Spread
        The spreads (:func:`magfin.studies.tolerance_sampling.parse_spreads`); a spread of both
        magnets gives one dimension each.

    Returns
    -------
    tuple of Dimension
        One per sampled parameter: its label, spread, nominal value (SI) and setter.
    """
    out = []
    li, ri = design.left_index, design.right_index
    model = design.model()
    for s in spreads:
        try:
            design_family(design, "x1" if s.name == "magnets.position" else s.name)
        except MagfinError as exc:
            raise MagfinError("--spread", s.name, exc.allowed) from None
        for label in s.dimensions:
            setter: Setter
            if label in ("c1", "c2", "x1", "x2", "k"):
                nominal = {"c1": model.c[li], "c2": model.c[ri], "x1": model.positions[li],
                           "x2": model.positions[ri], "k": model.k}[label]
                setter = _override(label)
            elif label.startswith("magnets."):
                key, side = label.split(".")[1:]
                idx = li if side == "left" else ri
                nominal = getattr(design.magnets[idx], key)
                if nominal is None:
                    raise MagfinError("--spread", s.name, "a design whose magnets next to the "
                                      "fin are given by their geometry (remanence, radius, "
                                      "length)")
                setter = _magnet_setter(idx, key)
            else:
                part, _, key = s.name.partition(".")
                nominal = design.mass if s.name == "mass" else getattr(getattr(design, part), key)
                setter = _family_setter(s.name)
            if s.relative and nominal == 0:
                raise MagfinError("--spread", s.name, "a parameter whose nominal value is not 0 "
                                  "(its SIGMA is a fraction of it)")
            out.append(Dimension(label, s, float(nominal), setter))
    return tuple(out)


def _override(label: str) -> Setter:
    def setter(design: Design, v: float) -> Design:
        change: dict[str, Any] = {label: v}
        return design.override(**change)
    return setter


def _family_setter(name: str) -> Setter:
    return lambda design, v: design_family(design, name)(v)


def build(design: Design, dims: tuple[Dimension, ...], values: FloatArray) -> Design:
    """One build through the one path: ``design`` with each dimension set to ``values[j]``,
    the parts' changes (magnets' positions and sizes, beam, fin magnet, mass) made together in
    one validated :meth:`Design.replace` (so that no intermediate design is refused: a longer
    magnet and a shorter fin magnet may be fine together), then the model constants' overrides
    (k, c1, c2) one by one. On a design whose mass is computed from its parts a ``mass``
    dimension is a factor on the build's own parts' mass (``value / nominal``): a thicker beam
    still weighs more, and the mass's own error (glue, a magnet's density) comes on top.

    Parameters
    ----------
    design : Design
        The nominal design.
    dims : tuple of Dimension
        The sample dimensions.
    values : ndarray, shape (len(dims),), SI
        The build's value of each dimension.

    Returns
    -------
    Design
        The build, validated (MagfinError where the design path refuses it).
    """
    mags = list(design.magnets)
    parts: dict[str, Any] = {}
    rest = []
    for d, v in zip(dims, values, strict=True):
        lab, val = d.label, float(v)
        if lab in ("x1", "x2"):
            i = design.left_index if lab == "x1" else design.right_index
            mags[i] = dataclasses.replace(mags[i], position=val)
        elif lab.startswith("magnets."):
            key, side = lab.split(".")[1:]
            i = design.left_index if side == "left" else design.right_index
            change: dict[str, Any] = {key: val}
            mags[i] = dataclasses.replace(mags[i], **change)
        elif lab.startswith(("fin.", "fin_magnet.")):
            part, _, key = lab.partition(".")
            parts[part] = dataclasses.replace(parts.get(part, getattr(design, part)),
                                              **{key: val})
        elif lab == "mass":
            parts["mass"] = val
        else:
            rest.append((d, val))
    if "mass" in parts and design.mass_parts is not None:
        # a design whose mass is its parts': the sampled mass is that of this build's parts
        # times the spread's factor (the dipole law: the mass alone, no magnet table)
        own = design.replace(force_law="dipole", magnets=tuple(mags),
                             **{k: v for k, v in parts.items() if k != "mass"}).mass
        parts["mass"] = parts["mass"] * own / design.mass
    out = design.replace(magnets=tuple(mags), **parts)
    for d, val in rest:
        out = d.setter(out, val)
    return out


def relaxed(design: Design) -> Design:
    """``design`` with the checks :mod:`magfin.studies.tolerance_fail` makes per build taken
    away (a contact distance of 1 um under the dipole law, a winding far outside every magnet),
    for the tables of one parameter at a time: a magnet moved into the nominal contact distance
    may be fine with a shorter magnet, so only the per-build check may refuse it. The model's
    constants do not depend on either.

    Parameters
    ----------
    design : Design
        The nominal design.

    Returns
    -------
    Design
        The same model constants, without the per-build contact and winding checks.
    """
    coil = dataclasses.replace(design.coil, inner_radius=1.0, outer_radius=2.0, offset=0.0)
    out = design.replace(coil=coil)
    return out.replace(contact_distance=1e-6) if design.force_law == "dipole" else out
