"""A sweep's results as plain labelled arrays, and the xarray Dataset built from them on demand.

:class:`SweepTable` holds what :func:`magfin.studies.sweep.sweep` puts in its Dataset (the
coordinates, the variables with their dimensions and units, the attributes) as numpy arrays, so
that a sweep whose results are only summarised or plotted never imports xarray (and, through
xarray's probe of array types, dask): about 1.5 s of a cold process. :meth:`SweepTable.to_dataset`
gives the Dataset, the same one either way.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.design.families import DESIGN_PARAMETERS
from magfin.physics.contact import Contact, contact_sides
from magfin.physics.model import Model
from magfin.studies.sweep_points import (
    AMPLITUDE_DIM,
    FLAG_MEANINGS,
    FRACTION_DIM,
    PointSettings,
    point_variables,
)

if TYPE_CHECKING:
    import xarray as xr

    from magfin.integrate.batch import BatchResult

#: Per-trajectory variables of the Dataset (quantity ``final_state``), with their units.
VARIABLES: dict[str, str] = {
    "x_final": "m", "v_final": "m/s", "t_final": "s", "status": "1", "contact_time": "s",
    "contact_x": "m", "escape_time": "s", "x_min": "m", "x_max": "m", "energy_drift": "J/kg",
    "period": "s", "frequency": "Hz", "amplitude": "m", "crossings": "1", "steps": "1",
    "x_final_error": "m", "v_final_error": "m/s", "period_error": "s", "extremes_error": "m",
    "tolerance_met": "1", "step_tolerance": "m",
}

#: The initial-condition dimensions of the per-trajectory variables.
IC_DIMS = ("initial_position", "initial_velocity")


@dataclass
class SweepTable:
    """Coordinates, variables and attributes of a sweep, as numpy arrays.

    Parameters
    ----------
    coords : dict of str to (ndarray, str)
        Dimension name -> (values in SI, units), in the order of the dimensions.
    data : dict of str to (tuple of str, ndarray, str)
        Variable name -> (dimension names, values in SI, units).
    attrs : dict of str to object
        The run's settings (as the Dataset's attributes).
    """

    coords: dict[str, tuple[NDArray[Any], str]] = field(default_factory=dict)
    data: dict[str, tuple[tuple[str, ...], NDArray[Any], str]] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)

    def __contains__(self, name: object) -> bool:
        return name in self.data

    def __getitem__(self, name: str) -> NDArray[Any]:
        """A variable's (or a coordinate's) values."""
        if name in self.data:
            return self.data[name][1]
        return self.coords[name][0]

    def __iter__(self) -> Iterator[str]:
        return iter(self.data)

    @property
    def data_vars(self) -> list[str]:
        """The variables' names."""
        return list(self.data)

    @property
    def sizes(self) -> dict[str, int]:
        """Dimension -> length."""
        return {name: int(values.size) for name, (values, _) in self.coords.items()}

    def dims_of(self, name: str) -> tuple[str, ...]:
        """The dimensions of variable ``name``.

        Parameters
        ----------
        name : str
            A variable of the table.

        Returns
        -------
        tuple of str
            Its dimension names, in the order of its array's axes.
        """
        return self.data[name][0]

    def units(self, name: str) -> str:
        """The units of a variable or a coordinate.

        Parameters
        ----------
        name : str
            A variable or a coordinate (dimension) of the table.

        Returns
        -------
        str
            Its SI unit (``"1"``: dimensionless).
        """
        return self.data[name][2] if name in self.data else self.coords[name][1]

    def to_dataset(self) -> xr.Dataset:
        """The xarray Dataset (imports xarray).

        Returns
        -------
        xarray.Dataset
            The variables and coordinates with ``units`` attributes, and :attr:`attrs`.
        """
        import xarray as xr

        def variable(dims: str | tuple[str, ...], values: NDArray[Any], units: str
                     ) -> xr.Variable:
            # plain numpy arrays, as xarray keeps them: its fast path skips the check for other
            # array types, whose probe of dask imports dask.array (0.4-0.8 s of a cold process)
            return xr.Variable(dims, np.asarray(values), {"units": units}, fastpath=True)

        coords = {n: variable(n, v, u) for n, (v, u) in self.coords.items()}
        data = {n: variable(d, v, u) for n, (d, v, u) in self.data.items()}
        return xr.Dataset(data, coords=coords, attrs=dict(self.attrs))


def trajectory_table(results: list[BatchResult], models: list[Model], base: Model,
                     pcoords: Mapping[str, NDArray[np.float64]], xs: NDArray[np.float64],
                     vs: NDArray[np.float64], grid: NDArray[np.float64] | None, t_end: float,
                     options: Mapping[str, Any], contacts: list[Contact]) -> SweepTable:
    """The parameter coordinates, the per-trajectory variables (if any) and the attributes.

    Parameters
    ----------
    results : list of BatchResult
        The trajectory chunks in task order (model-major, then initial conditions); empty
        without ``final_state``.
    models : list of Model
        The sweep's members, in C order of the parameter grid.
    base : Model
        The model the sweep varies (its constants in the ``model`` attribute).
    pcoords : mapping of str to ndarray
        Parameter -> values (SI), one dimension each (``param`` for a list of models).
    xs : ndarray, shape (n_x,), m
        Grid of initial positions.
    vs : ndarray, shape (n_v,), m/s
        Grid of initial velocities.
    grid : ndarray, shape (n_t,), s, or None
        Output times of the trajectories; None: none.
    t_end : float, s
        Duration of each trajectory.
    options : mapping of str to object
        The integrator's options (``tolerance`` and ``orbit`` are recorded).
    contacts : list of Contact, m
        Each member's contact distance.

    Returns
    -------
    SweepTable
        The coordinates, the ``final_state`` variables (shape (*parameters, n_x, n_v)) and the
        run's attributes.
    """
    pshape = tuple(len(v) for v in pcoords.values())
    shape = (*pshape, xs.size, vs.size)
    dims = (*pcoords, *IC_DIMS)
    table = SweepTable()
    for name, values in pcoords.items():
        table.coords[name] = (np.asarray(values), DESIGN_PARAMETERS.get(name, "1"))
    if results:
        table.coords["initial_position"] = (xs, "m")
        table.coords["initial_velocity"] = (vs, "m/s")
        for name, unit in VARIABLES.items():
            parts = [getattr(r, name) for r in results]
            if any(x is None for x in parts):  # a step tolerance alone: no error estimates
                continue
            a = np.concatenate([np.asarray(x) for x in parts]).reshape(shape)
            # counts as int32: netCDF3 (the fallback writer) has no 64-bit integers, nor bools
            a = a.astype(np.int32) if a.dtype == np.int64 else a
            a = a.astype(np.int8) if a.dtype == np.bool_ else a
            table.data[name] = (dims, a, unit)
        if grid is not None:
            table.coords["time"] = (grid, "s")
            for name, unit in (("x", "m"), ("v", "m/s")):
                g = np.concatenate([getattr(r, f"grid_{name}") for r in results])
                table.data[name] = ((*dims, "time"), g.reshape((*shape, grid.size)), unit)
    table.attrs = {
        "t_end": t_end, "tolerance": options["tolerance"],
        "contact_distance": (contacts[0] if len(set(contacts)) == 1
                             and not isinstance(contacts[0], tuple)
                             else json.dumps([list(contact_sides(c)) for c in contacts])),
        "status_codes": "0 finished, 1 contact, 2 failed",
        "orbit": int(options["orbit"]),
        "backend": results[0].backend if results else "",
        "model": json.dumps(base.to_dict())}
    if "param" in pcoords:
        table.attrs["models"] = json.dumps([m.to_dict() for m in models])
    return table


def add_points(table: SweepTable, values: list[dict[str, Any]], quantities: tuple[str, ...],
               settings: PointSettings, pcoords: Mapping[str, NDArray[np.float64]]) -> None:
    """The per-design variables of ``quantities`` (one dict of values per design, C order).

    Parameters
    ----------
    table : SweepTable
        The table to add to (in place).
    values : list of dict of str to object
        Each design's variables (SI), in C order of the parameter grid.
    quantities : tuple of str
        The per-design groups asked for.
    settings : PointSettings
        The groups' amplitudes (m) and fractions, coordinates of their extra dimensions.
    pcoords : mapping of str to ndarray
        Parameter -> values (SI), one dimension each.
    """
    pshape = tuple(len(v) for v in pcoords.values())
    specs = point_variables(quantities)
    if not specs:
        return
    extra = {AMPLITUDE_DIM: (np.asarray(settings.amplitudes, dtype=float), "m"),
             FRACTION_DIM: (np.asarray(settings.backbone_fractions, dtype=float), "1")}
    for name, (_, unit, dim) in specs.items():
        a = np.array([v[name] for v in values])
        a = a.astype(np.int8) if a.dtype.kind in "iub" else a
        if dim is None:
            table.data[name] = (tuple(pcoords), a.reshape(pshape), unit)
        else:
            if dim not in table.coords:
                # as the Dataset has always had it: the frequency group's dimension "amplitude"
                # replaces the per-trajectory variable of that name
                table.data.pop(dim, None)
                table.coords[dim] = extra[dim]
            table.data[name] = ((*pcoords, dim), a.reshape((*pshape, extra[dim][0].size)), unit)
    table.attrs["flags"] = FLAG_MEANINGS
    if "control" in quantities or "turns" in quantities:
        table.attrs["control_amplitude"] = settings.control_amplitude
        table.attrs["control_start"] = settings.control_start
