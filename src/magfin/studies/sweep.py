"""Sweeps over initial conditions and designs, as labelled xarray Datasets; here, on a process
pool, or on Dask.

A sweep is the outer product of design (or model) parameters with a grid of initial positions
and velocities. Parameters of a :class:`~magfin.design.Design` go through
:func:`magfin.design.families.design_family` (the one design -> model path: a damping ratio stays a
ratio, a new beam thickness gives a new stiffness, magnet geometry new magnet constants and contact
distance); a bare :class:`~magfin.physics.model.Model` varies its constants through
:func:`magfin.design.families.model_family`. Each member gets the per-design quantities asked for
(:mod:`magfin.studies.sweep_points`: equilibria, frequencies, backbone, control metrics, turns) and,
with ``final_state``, its trajectories, cut into chunks of at most ``chunk_size`` initial
conditions; every chunk is one :func:`magfin.integrate.batch.integrate_batch` call. The tasks run
here in turn (the compiled kernel then uses all threads), on a ``concurrent.futures`` executor (the
process pool of :func:`scheduler_client`) or on a ``dask.distributed`` client (each task then
runs serially, the pool providing the parallelism). Each trajectory is integrated on its own, so
the numbers depend neither on the chunking nor on the scheduler.

:func:`sweep` returns an xarray Dataset; :func:`sweep_table` the same results as numpy arrays
(:class:`~magfin.studies.sweep_table.SweepTable`), for callers that only summarise or plot them:
xarray (and the dask it probes) is then never imported, nor numba without trajectories, nor
with trajectories whose tasks each fit one lock-step block when the install compiled the serial
kernel ahead of time (:mod:`magfin.integrate.aot`).

Memory: the kernel keeps nothing per step, so a chunk needs its summaries only (~150 bytes per
trajectory; 100,000 endpoints are ~15 MB); the optional time grid is checked against
``memory_budget`` for the whole sweep before anything runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.core.progress import ProgressCallback
from magfin.dynamics.budget import Limits, Work, simulate_work
from magfin.dynamics.equilibria import EquilibriumAnalysis
from magfin.dynamics.simulate import DEFAULT_CONTACT
from magfin.dynamics.start_speed import check_start_speeds
from magfin.physics.contact import Contact
from magfin.physics.model import Model
from magfin.studies.schedulers import _Counter, _workers, map_tasks
from magfin.studies.sweep_grid import (
    MIN_STEPS_PER_TRAJECTORY,
    SWEEP_STEP_FACTOR,
    _coords,
    design_grid,
    parameter_grid,
)
from magfin.studies.sweep_points import (
    QUANTITIES,
    PointSettings,
    check_quantities,
    point_quantities,
)
from magfin.studies.sweep_table import (  # noqa: F401  (VARIABLES: re-exported)
    IC_DIMS,
    VARIABLES,
    SweepTable,
    add_points,
    trajectory_table,
)

if TYPE_CHECKING:
    import xarray as xr

    from magfin.design import Design
    from magfin.integrate.batch import BatchResult


def _chunks(n_models: int, n_ic: int, chunk_size: int) -> list[tuple[int, int, int]]:
    return [(m, a, min(a + chunk_size, n_ic)) for m in range(n_models)
            for a in range(0, n_ic, chunk_size)]


def run_chunk(model: Model, analysis: EquilibriumAnalysis, x0: NDArray[np.float64],
              v0: NDArray[np.float64], t_end: float, options: Mapping[str, Any]) -> BatchResult:
    """One task of a sweep: :func:`integrate_batch` on a slice of the initial conditions.

    Parameters
    ----------
    model : Model
        The member's model.
    analysis : EquilibriumAnalysis
        Its equilibria (from :func:`run_point`), reused by the integrator.
    x0 : ndarray, shape (n,), m
        Initial positions of the slice.
    v0 : ndarray, shape (n,), m/s
        Initial velocities, paired with ``x0``.
    t_end : float, s
        Duration of each trajectory.
    options : mapping of str to object
        Further keyword arguments of :func:`magfin.integrate.batch.integrate_batch`.

    Returns
    -------
    BatchResult
        The slice's trajectory summaries.
    """
    from magfin.integrate.batch import integrate_batch  # numba: only for trajectories

    return integrate_batch(model, x0, v0, t_end, analysis=analysis, **options)


def run_point(model: Model, design: Design | None, quantities: tuple[str, ...],
              settings: PointSettings) -> tuple[EquilibriumAnalysis, dict[str, Any]]:
    """One task of a sweep: :func:`magfin.studies.sweep_points.point_quantities` of one member.

    Parameters
    ----------
    model : Model
        The member's model.
    design : Design or None
        The member's design; None for a bare model (no control or turns groups).
    quantities : tuple of str
        The per-design groups asked for (checked).
    settings : PointSettings
        Amplitudes and control settings of the groups.

    Returns
    -------
    analysis : EquilibriumAnalysis
        The member's equilibria.
    values : dict of str to object
        Variable -> value of the groups (SI).
    """
    return point_quantities(model, design, quantities, settings)


def sweep(target: Design | Model | Sequence[Model], initial_position: ArrayLike | None = None,
          initial_velocity: ArrayLike = 0.0, t_end: float = 1.0, *,
          parameters: Mapping[str, ArrayLike] | None = None,
          quantities: Sequence[str] = ("final_state",), settings: PointSettings | None = None,
          tolerance: float = 1e-9, step_tolerance: float | None = None,
          contact_distance: Contact | None = None,
          detect_escape: bool = True, t_grid: ArrayLike | None = None, orbit: bool = True,
          chunk_size: int = 20_000, memory_budget: float | None = None,
          client: Any = None, progress: ProgressCallback | None = None) -> xr.Dataset:
    """:func:`sweep_table` as an xarray Dataset (same parameters, same numbers).

    Parameters
    ----------
    target : Design, Model or sequence of Model
        What is swept (:func:`sweep_table`).
    initial_position : array_like or None, m
        Grid of the trajectories' initial positions (needed with ``final_state``).
    initial_velocity : array_like, m/s
        Grid of their initial velocities.
    t_end : float, s
        Duration of each trajectory.
    parameters : mapping of str to array_like or None
        Parameter -> values (SI), one dimension each.
    quantities : sequence of str
        Quantity groups (:data:`magfin.studies.sweep_points.QUANTITIES`).
    settings : PointSettings or None
        Settings of the per-design groups; None: PointSettings().
    tolerance : float, m
        Error allowed in each trajectory's reported values.
    step_tolerance : float or None, m
        Instead: one run at this per-step tolerance, without an error estimate.
    contact_distance : Contact or None, m
        Contact distance; None: each design's own.
    detect_escape : bool
        Record the first outward crossing of a saddle.
    t_grid : array_like or None, s
        Output times of each trajectory.
    orbit : bool
        Locate the turning points and crossings (amplitude, period, frequency).
    chunk_size : int
        Initial conditions per task, >= 1.
    memory_budget : float or None, bytes
        Ceiling on the time-grid output; None: the default.
    client : Executor, distributed.Client or None
        Where the tasks run; None: here.
    progress : ProgressCallback or None
        Called after each task.

    Returns
    -------
    xarray.Dataset
        :meth:`~magfin.studies.sweep_table.SweepTable.to_dataset` of :func:`sweep_table`'s table.
    """
    return sweep_table(target, initial_position, initial_velocity, t_end,
                       parameters=parameters, quantities=quantities, settings=settings,
                       tolerance=tolerance, step_tolerance=step_tolerance,
                       contact_distance=contact_distance, detect_escape=detect_escape,
                       t_grid=t_grid, orbit=orbit, chunk_size=chunk_size,
                       memory_budget=memory_budget, client=client,
                       progress=progress).to_dataset()


def sweep_table(target: Design | Model | Sequence[Model],
                initial_position: ArrayLike | None = None, initial_velocity: ArrayLike = 0.0,
                t_end: float = 1.0, *, parameters: Mapping[str, ArrayLike] | None = None,
                quantities: Sequence[str] = ("final_state",),
                settings: PointSettings | None = None, tolerance: float = 1e-9,
                step_tolerance: float | None = None, contact_distance: Contact | None = None,
                detect_escape: bool = True, t_grid: ArrayLike | None = None,
                orbit: bool = True, chunk_size: int = 20_000,
                memory_budget: float | None = None, client: Any = None,
                progress: ProgressCallback | None = None) -> SweepTable:
    """Per-design quantities and trajectories over a grid of designs and initial conditions.

    Parameters
    ----------
    target : Design, Model or sequence of Model
        A design (its parameters :data:`~magfin.design.families.DESIGN_PARAMETERS` can be varied), a
        bare model (:data:`PARAMETERS`), or a list of models (dimension ``param``, coordinate
        0..n-1, each model's constants in the attribute ``models``).
    initial_position, initial_velocity : array_like, m and m/s
        Grids (m, m/s) of the ``final_state`` trajectories; the sweep takes their outer product
        (dimensions ``initial_position``, ``initial_velocity``). Needed with ``final_state``.
    t_end : float, s
        Duration (s).
    parameters : mapping of str to array_like or None
        Parameter -> values (SI), one dimension each, outer product.
    quantities : sequence of str or str
        Groups (names, or one comma-separated string) from
        :data:`magfin.studies.sweep_points.QUANTITIES`: ``final_state`` (per trajectory,
        :data:`VARIABLES`) and per-design ``equilibria``, ``frequency``, ``backbone``,
        ``control``, ``turns`` (:data:`magfin.studies.sweep_points.POINT_VARIABLES`).
    settings : PointSettings or None
        Amplitudes and control settings of the per-design groups (default PointSettings()).
    tolerance : float, m
        Error allowed in each trajectory's reported values (as in
        :func:`magfin.integrate.batch.integrate_batch`).
    step_tolerance : float or None, m
        Instead: one run at this per-step tolerance on x, without an error estimate.
    detect_escape : bool
        Record the first outward crossing of a saddle of the center's well.
    t_grid : array_like or None, s
        Output times of each trajectory, increasing in [0, t_end].
    orbit : bool
        Locate turning points and crossings; False leaves ``x_min``, ``x_max``, ``period``,
        ``frequency``, ``amplitude`` NaN, in about three quarters of the time.
    contact_distance : Contact or None, m
        Contact distance (m); None: each design's own (``Design.contact``), or
        :data:`magfin.dynamics.simulate.DEFAULT_CONTACT` for models.
    chunk_size : int
        Initial conditions per task (>= 1); on a parallel scheduler at most a quarter of a
        worker's share, so that each worker gets about four tasks or more.
    memory_budget : float or None, bytes
        Ceiling (bytes) on the time-grid output of the whole sweep; None:
        :data:`magfin.integrate.batch.DEFAULT_MEMORY_BUDGET` (256 MB).
    client : Executor, distributed.Client or None
        None (run here), a ``concurrent.futures.Executor`` (e.g. :func:`scheduler_client`'s
        process pool) or a ``dask.distributed.Client``.
    progress : ProgressCallback or None
        Called with a :class:`~magfin.core.progress.ProgressEvent` after each task (label
        ``"tasks"``: one per design, then the chunks).

    Returns
    -------
    SweepTable
        Its :meth:`~magfin.studies.sweep_table.SweepTable.to_dataset` (what :func:`sweep`
        returns) has the dimensions: the parameters (or ``param``), then ``initial_position``,
        ``initial_velocity`` for the per-trajectory variables, ``amplitude`` and
        ``backbone_fraction`` for the frequency and backbone groups; units in each variable's
        attributes; the run's settings, the base model and (for a design) its TOML in the
        Dataset's.
    """
    t_end = check_finite("t_end", t_end, positive=True, unit="s")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise MagfinError("chunk_size", chunk_size, "an integer >= 1")
    from magfin.design import Design

    is_design = isinstance(target, Design)
    names = quantities.split(",") if isinstance(quantities, str) else quantities
    qs = check_quantities(tuple(q.strip() for q in names), has_design=is_design)
    if not qs:
        raise MagfinError("quantities", quantities, f"one or more of {', '.join(QUANTITIES)}")
    settings = PointSettings() if settings is None else settings
    designs: list[Any]
    if isinstance(target, Design):
        designs, pcoords = design_grid(target, parameters or {})
        models = [d.model() for d in designs]
        contacts = [d.contact for d in designs]
    elif isinstance(target, Model):
        models, pcoords = parameter_grid(target, parameters or {})
        designs, contacts = [None] * len(models), [DEFAULT_CONTACT] * len(models)
    else:
        if parameters:
            raise MagfinError("parameters", list(parameters), "none with a list of models")
        models = list(target)
        if not models:
            raise MagfinError("model", models, "a design, a model or a non-empty list of models")
        pcoords = {"param": np.arange(len(models))}
        designs, contacts = [None] * len(models), [DEFAULT_CONTACT] * len(models)
    if contact_distance is not None:
        contacts = [check_finite("contact_distance", contact_distance, positive=True, unit="m")
                    ] * len(models)
    trajectories = "final_state" in qs
    if trajectories and initial_position is None:
        raise MagfinError("initial_position", None, "a grid of initial positions (m) with the "
                          "final_state quantity")
    xs = np.atleast_1d(np.asarray(0.0 if initial_position is None else initial_position,
                                  dtype=float))
    vs = np.atleast_1d(np.asarray(initial_velocity, dtype=float))
    xg, vg = (a.ravel() for a in np.meshgrid(xs, vs, indexing="ij"))
    n_ic = xg.size if trajectories else 0
    grid = None if t_grid is None else np.atleast_1d(np.asarray(t_grid, dtype=float))
    budget, block = 0.0, 0
    if trajectories:  # every start against every design, before any task runs
        # the batch integrator only when there are trajectories
        from magfin.integrate.batch import DEFAULT_MEMORY_BUDGET, check_starts, grid_bytes
        from magfin.integrate.kernel_layout import BLOCK

        budget = DEFAULT_MEMORY_BUDGET if memory_budget is None else memory_budget
        block = BLOCK
        for m, c in zip(models, contacts, strict=True):
            check_starts(m, xg, vg, c)
        check_start_speeds(models, contacts, vs)
        need = 0 if grid is None else grid_bytes(len(models) * n_ic, grid.size)
        if grid is not None and need > budget:
            raise MagfinError("t_grid", f"{grid.size} times x {len(models) * n_ic} trajectories "
                              f"= {need / 1e6:.1f} MB", f"output within memory_budget = "
                              f"{budget / 1e6:.1f} MB: fewer times or trajectories, or a "
                              "larger memory_budget")
    options = {"tolerance": tolerance, "step_tolerance": step_tolerance,
               "detect_escape": detect_escape, "t_grid": grid,
               "memory_budget": budget, "orbit": bool(orbit)}
    workers = _workers(client)
    if workers > 1 and n_ic:
        # about four tasks per worker, so that unequal tasks still end close together
        chunk_size = min(chunk_size, max(1, math.ceil(n_ic * len(models) / (4 * workers))))
    tasks = _chunks(len(models), n_ic, chunk_size) if trajectories else []
    total = len(models) + len(tasks)
    counter = _Counter(progress, total)
    points = map_tasks(run_point,
                       [(m, d, qs, settings) for m, d in zip(models, designs, strict=True)],
                       {}, client, counter)
    serial = client is not None
    # a task of at most one lock-step block is one chunk: the serial kernel, no thread start
    chunk_args = [(models[m], points[m][0], xg[a:b], vg[a:b], t_end,
                   {**options, "contact_distance": contacts[m],
                    "parallel": not serial and b - a > block})
                  for m, a, b in tasks]
    results = map_tasks(run_chunk, chunk_args, {}, client, counter)
    base = (target if isinstance(target, Model) else target.model()
            if isinstance(target, Design) else models[0])
    ds = trajectory_table(results, models, base, pcoords, xs, vs, grid, t_end, options, contacts)
    add_points(ds, [p[1] for p in points], qs, settings, pcoords)
    ds.attrs["quantities"] = ",".join(qs)
    if isinstance(target, Design):
        from magfin.design.files import design_to_toml

        ds.attrs["design"] = design_to_toml(target)
    return ds


#: Memory per trajectory (bytes): its summaries (~150 bytes a run) in the two runs of the error
#: estimate, the refinements and the dataset.
BYTES_PER_TRAJECTORY = 1000.0


def _corners(grids: Mapping[str, NDArray[np.float64]]) -> dict[str, NDArray[np.float64]]:
    """Each parameter's smallest and largest value: their outer product holds the grid's
    stiffest and softest members (the steps per second grow with k, c, remanence, a magnet's
    size and a thinner gap, each monotonic in one parameter)."""
    return {n: np.unique([np.min(v), np.max(v)]) for n, v in grids.items() if np.size(v)}


def sweep_budget(target: Design | Model, grids: Mapping[str, ArrayLike], t_end: float, *,
                 quantities: Sequence[str] = ("final_state",),
                 contact_distance: Contact | None = None, option: str = "--vary",
                 limits: Limits | None = None) -> Work:
    """Refuse, before any work (no scheduler started), a sweep beyond its budgets.

    Checked: the trajectories' integrator steps (``simulate_work`` of each trajectory at the
    stiffest corner of the parameter box, at least :data:`MIN_STEPS_PER_TRAJECTORY`) against
    :data:`SWEEP_STEP_FACTOR` times ``MAGFIN_MAX_STEPS``; their memory
    (:data:`BYTES_PER_TRAJECTORY`) against ``MAGFIN_MAX_MEMORY``; the number of designs against
    ``MAGFIN_MAX_POINTS``; and the start velocities against
    :func:`magfin.dynamics.start_speed.start_speed_limit` at every corner.

    Parameters
    ----------
    target : Design or Model
        The design (or bare model) swept.
    grids : mapping of str to array_like
        Name -> values (SI) of every ``--vary`` (initial_position and initial_velocity included).
    t_end : float, s
        Duration of each trajectory (s).
    quantities : sequence of str
        The quantities asked for (the trajectories count only with ``final_state``).
    contact_distance : Contact or None, m
        Contact distance (m); None: each design's own.
    option : str
        The option to name in messages.
    limits : Limits or None
        The budget (default :meth:`magfin.dynamics.budget.Limits.from_env`).

    Returns
    -------
    Work
        The estimate (within the limits).
    """
    from magfin.design import Design

    lim = Limits.from_env() if limits is None else limits
    t_end = check_finite("--t-end", t_end, positive=True, unit="s")
    coords = _coords(grids)
    params = {n: v for n, v in coords.items() if n not in IC_DIMS}
    designs_n = math.prod(v.size for v in params.values())
    ics = math.prod(coords[n].size for n in IC_DIMS if n in coords)
    trajectories = "final_state" in quantities
    count = float(designs_n) * float(ics) if trajectories else 0.0
    corner = _corners(params)
    if isinstance(target, Design):
        members, _ = design_grid(target, corner)
        models = [d.model() for d in members]
        contacts = [d.contact if contact_distance is None else contact_distance
                    for d in members]
    else:
        models, _ = parameter_grid(target, corner)
        contacts = [DEFAULT_CONTACT if contact_distance is None else contact_distance
                    ] * len(models)
    per_run = max(max(simulate_work(m, t_end, 2).steps for m in models),
                  MIN_STEPS_PER_TRAJECTORY)
    what = f"{count:.0f} trajectories x {t_end:g} s" if trajectories else f"{designs_n} designs"
    step_why = (f" ({per_run:.3g} per trajectory at the stiffest design; {SWEEP_STEP_FACTOR} x "
                "MAGFIN_MAX_STEPS for a sweep)")
    work = Work(steps=count * per_run, points=float(designs_n),
                memory=count * BYTES_PER_TRAJECTORY,
                blame={"steps": (option, what, step_why),
                       "memory": (option, what, f" ({BYTES_PER_TRAJECTORY:g} bytes a "
                                                "trajectory)"),
                       "points": (option, f"{designs_n} designs", " (designs of one sweep)")})
    work.check(dataclasses.replace(lim, steps=SWEEP_STEP_FACTOR * lim.steps))
    if trajectories and "initial_velocity" in coords:
        vs = coords["initial_velocity"]
        fastest = float(np.max(np.abs(vs)))
        check_start_speeds(models, contacts, vs, option=option,
                           value=f"initial_velocity={fastest:g}", limits=lim)
    return work


