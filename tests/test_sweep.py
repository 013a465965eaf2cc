"""Labelled sweeps (magfin.studies.sweep): layout, labels, files, Dask = process pool = local."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from conftest import run_cli
from magfin.cli.command_bodies import sweep_command
from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.integrate.batch import integrate_batch
from magfin.io.datasets import netcdf_engine, write_dataset
from magfin.physics.model import Model
from magfin.studies.schedulers import process_pool, scheduler_client
from magfin.studies.sweep import sweep, sweep_table
from magfin.studies.sweep_grid import parameter_grid, parse_vary
from magfin.studies.sweep_points import PointSettings

X0 = np.array([-2e-3, 1e-3, 2.5e-3])
V0 = np.array([0.0, 0.02])


def test_initial_condition_grid_is_labelled(model: Model) -> None:
    ds = sweep(model, X0, V0, 2.0, tolerance=1e-10, chunk_size=4)
    assert ds["x_final"].dims == ("initial_position", "initial_velocity")
    assert ds["x_final"].attrs["units"] == "m"
    # each labelled cell is the single run from that start (independent call, same kernel)
    for x in X0:
        for v in V0:
            one = integrate_batch(model, x, v, 2.0, tolerance=1e-10)
            cell = ds.sel(initial_position=x, initial_velocity=v)
            assert float(cell["x_final"]) == one.x_final[0]
            assert float(cell["period"]) == one.period[0] or np.isnan(one.period[0])
    assert json.loads(ds.attrs["model"]) == model.to_dict()


def test_parameter_grid_dimensions(model: Model) -> None:
    ks = [400.0, 450.0]
    gammas = [0.0, 2.0, 4.0]
    ds = sweep(model, X0, 0.0, 1.0, parameters={"k": ks, "gamma": gammas}, tolerance=1e-9)
    assert ds["x_final"].dims == ("k", "gamma", "initial_position", "initial_velocity")
    assert ds["x_final"].shape == (2, 3, 3, 1)
    cell = ds.sel(k=450.0, gamma=4.0, initial_position=1e-3).isel(initial_velocity=0)
    one = integrate_batch(model.replace(k=450.0, gamma=4.0), 1e-3, 0.0, 1.0, tolerance=1e-9)
    assert float(cell["x_final"]) == one.x_final[0]


def test_list_of_models(model: Model) -> None:
    models = [model, model.replace(bias=1e-10)]
    ds = sweep(models, X0, 0.0, 1.0)
    assert ds["x_final"].dims == ("param", "initial_position", "initial_velocity")
    assert [m["bias"] for m in json.loads(ds.attrs["models"])] == [0.0, 1e-10]


def test_symmetric_spacing_parameter(model: Model) -> None:
    models, coords = parameter_grid(model, {"x0": [0.009, 0.011]})
    assert [m.positions for m in models] == [(-0.009, 0.009), (-0.011, 0.011)]
    assert coords["x0"].tolist() == [0.009, 0.011]


def test_netcdf_round_trip(model: Model, tmp_path: Path) -> None:
    ds = sweep(model, X0, V0, 1.0, t_grid=np.linspace(0, 1.0, 5))
    path = write_dataset(ds, tmp_path / "s.nc")
    back = xr.load_dataset(path, engine=netcdf_engine())
    xr.testing.assert_identical(back, ds)
    assert back["x"].dims[-1] == "time"


def test_zarr_or_named_refusal(model: Model, tmp_path: Path) -> None:
    ds = sweep(model, X0, 0.0, 0.5)
    try:
        import zarr  # noqa: F401
    except ImportError:
        with pytest.raises(MagfinError, match="zarr is not installed"):
            write_dataset(ds, tmp_path / "s.zarr")
        return
    write_dataset(ds, tmp_path / "s.zarr")
    xr.testing.assert_identical(xr.open_zarr(tmp_path / "s.zarr", consolidated=False).load(), ds)


def test_bad_suffix(model: Model, tmp_path: Path) -> None:
    with pytest.raises(MagfinError, match="out"):
        write_dataset(sweep(model, X0, 0.0, 0.1), tmp_path / "s.csv")


def test_sweep_memory_refusal(model: Model) -> None:
    with pytest.raises(MagfinError, match="memory_budget"):
        sweep(model, np.linspace(-1e-3, 1e-3, 100), np.linspace(0, 0.01, 100), 1.0,
              t_grid=np.linspace(0, 1, 1000), memory_budget=1e7)


def test_parse_vary() -> None:
    name, values = parse_vary("k=400:500:3")
    assert name == "k" and values.tolist() == [400.0, 450.0, 500.0]
    assert parse_vary("gamma=0,1.5")[1].tolist() == [0.0, 1.5]
    for bad in ("k", "k=1:2", "k=a,b", "k=1:2:0"):
        with pytest.raises(MagfinError, match="--vary"):
            parse_vary(bad)


def test_sweep_command(model: Model, tmp_path: Path) -> None:
    ds, summary = sweep_command(model, ["initial_position=-3e-3:3e-3:4", "k=400,440"],
                                t_end=0.5, out=str(tmp_path / "a.nc"))
    assert summary["dims"] == {"k": 2, "initial_position": 4, "initial_velocity": 1}
    assert summary["finished"] + summary["contact"] + summary["failed"] == 8
    assert summary["contact"] == int((ds["status"] == 1).sum())
    assert Path(summary["out"]).exists()
    with pytest.raises(MagfinError, match="vary"):
        sweep_command(model, ["nonsense=1,2", "initial_position=0,1e-3"])


def test_dask_equals_local(model: Model) -> None:
    distributed = pytest.importorskip("distributed")
    seen: list[tuple[int, int]] = []
    local = sweep(model, X0, V0, 1.0, parameters={"gamma": [0.0, 3.0]}, chunk_size=2,
                  progress=lambda e: seen.append((e.done, e.total)))
    # 2 designs (one task each) + 2 models x 6 starts in chunks of 2: 8 tasks, in order
    assert seen == [(i, 8) for i in range(1, 9)]
    seen.clear()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = sweep(model, X0, V0, 1.0, parameters={"gamma": [0.0, 3.0]}, chunk_size=2,
                       client=client, progress=lambda e: seen.append((e.done, e.total)))
    assert seen == [(i, 8) for i in range(1, 9)]
    # same kernel on the same starts: identical, not merely close
    xr.testing.assert_identical(remote, local)


def test_scheduler_names() -> None:
    with scheduler_client("local") as client:
        assert client is None
    with pytest.raises(MagfinError, match="--scheduler"), scheduler_client("mpi"):
        pass
    with pytest.raises(MagfinError, match="workers"):
        process_pool(0)


def test_process_pool_equals_local(paper: Design) -> None:
    kwargs: dict[str, Any] = {"parameters": {"damping_ratio": [0.0, 0.1]},
                              "quantities": ("final_state", "equilibria", "frequency")}
    local = sweep(paper, X0, V0, 1.0, **kwargs)
    with process_pool(1) as pool:
        pooled = sweep(paper, X0, V0, 1.0, client=pool, **kwargs)
    # each task is a pure function of its member and starts: identical, not merely close
    xr.testing.assert_identical(pooled, local)


def test_design_parameters_go_through_the_design(paper: Design) -> None:
    thick = np.array([0.45e-3, 0.5e-3, 0.55e-3])
    ds = sweep(paper, parameters={"fin.thickness": thick}, quantities=("equilibria",))
    assert ds["frequency_small"].dims == ("fin.thickness",)
    assert ds["fin.thickness"].attrs["units"] == "m"
    # by hand: K = E w t^3 / (4 L^3) (clamped-guided beam), so k = K/m scales as t^3 at the
    # paper's fixed mass; the magnets' stiffness at x = 0 is sum alpha c_i / |x_i|^(alpha+1)
    # (alpha = 4, c_i = 2.9186e-9 at +-10 mm), and f0 = sqrt(k - that) / (2 pi). Only
    # rounding separates the two routes.
    k = 439.3480075567857 * (thick / 0.5e-3) ** 3
    magnets = 2 * 4 * 2.9185943064351716e-9 / 0.01**5
    assert np.allclose(ds["frequency_small"].values, np.sqrt(k - magnets) / (2 * np.pi),
                       rtol=1e-12, atol=0)
    assert toml_design(ds.attrs["design"]) == paper


def toml_design(text: str) -> Design:
    import tomllib

    from magfin.design.files import design_from_dict
    return design_from_dict(tomllib.loads(text))


def test_missing_saddles_are_nan_with_a_flag(paper: Design) -> None:
    # c < 0: magnets that repel near the fin, V rises towards them, there is no saddle; by hand
    # Det(0) = k + 2 * 4 |c| / x0^5 with the paper's k and |c|
    ds = sweep(paper, parameters={"c": [2.9185943064351716e-9, -2.9185943064351716e-9]},
               quantities=("equilibria",))
    assert ds["has_saddle_right"].values.tolist() == [1, 0]
    assert np.isnan(float(ds["saddle_right"][1])) and np.isnan(float(ds["barrier"][1]))
    assert float(ds["saddle_right"][0]) > 0
    det = 439.3480075567857 + 8 * 2.9185943064351716e-9 / 0.01**5
    assert float(ds["frequency_small"][1]) == pytest.approx(np.sqrt(det) / (2 * np.pi),
                                                            rel=1e-12)


def test_frequency_at_amplitudes_against_trajectories(paper: Design, model: Model) -> None:
    amps = (0.5e-3, 2e-3, 9e-3)  # the last beyond the saddles (3.48 mm): no orbit
    ds = sweep(paper, quantities=("frequency",), settings=PointSettings(amplitudes=amps))
    assert ds["frequency_valid"].values.tolist() == [1, 1, 0]
    assert np.isnan(float(ds["frequency_at"][2]))
    # a second method: the upward center crossings of an integrated undamped orbit released
    # at rest from A, 20 s (~45 periods); crossings located on the 7th-order dense output at
    # tolerance 1e-12 m, so the mean period is good to ~1e-9 relative; allow 1e-7.
    r = integrate_batch(model, np.array(amps[:2]), 0.0, 20.0, tolerance=1e-12)
    assert np.allclose(ds["frequency_at"].values[:2], r.frequency, rtol=1e-7, atol=0)


def test_control_and_turns_cells(paper: Design) -> None:
    from magfin.studies.solenoid import turns_versus_damping

    ds = sweep(paper, parameters={"damping_ratio": [0.1]}, quantities=("turns",),
               settings=PointSettings(control_amplitude=2e-3))
    row = turns_versus_damping(paper, 2e-3, damping_ratios=[0.1], starts=[1.0]).rows[0]
    assert int(ds["control_status"][0]) == 0
    # the labelled cell is the solenoid table's run at that damping ratio
    assert float(ds["turns_safe"][0]) == pytest.approx(row.sizing.turns_safe, rel=1e-9)
    assert float(ds["coil_power_mean"][0]) == pytest.approx(
        row.sizing.drives[0].electrical_power_mean, rel=1e-9)
    with pytest.raises(MagfinError, match="quantities"):
        sweep(paper.model(), quantities=("control",))
    with pytest.raises(MagfinError, match="quantities"):
        sweep(paper, quantities=("nonsense",))


def test_cli_sweep(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = run_cli(capsys, "sweep", "--vary", "fin.thickness=0.45e-3,0.5e-3",
                             "--vary", "initial_position=1e-3", "--quantities",
                             "final_state,equilibria", "--scheduler", "local", "--t-end", "0.5",
                             "--out", str(tmp_path / "s.nc"), "--json")
    assert code == 0 and "4/4 tasks" in err  # 2 designs, then 2 chunks
    summary = json.loads(out)
    assert summary["dims"]["fin.thickness"] == 2 and summary["designs_with_saddle_left"] == 2
    back = xr.load_dataset(tmp_path / "s.nc", engine=netcdf_engine())
    assert back["frequency_small"].dims == ("fin.thickness",)
    assert "thickness = 0.0005" in back.attrs["design"]


def test_cli_sweep_bad_start_before_any_task(capsys: pytest.CaptureFixture[str]) -> None:
    # a start on a magnet is refused before the first task runs: one line, no progress lines
    code, out, err = run_cli(capsys, "sweep", "--vary", "initial_position=0.001:0.009:3",
                             "--t-end", "1", "--scheduler", "local")
    assert code == 2 and "initial position" in err and out == ""
    assert len(err.strip().splitlines()) == 1


def test_grid_values_read_back_as_written() -> None:
    # issue 30: linspace stored 1.2999999999999998, so ds.sel(k=1.3) failed. Independent: the
    # nearest double of each decimal i/10 is float(f"1.{i}")
    _, v = parse_vary("k=1:2:11")
    assert v.tolist() == [float(f"1.{i}") for i in range(10)] + [2.0]
    _, v = parse_vary("fin.thickness=0.2e-3:0.5e-3:31")
    assert v.tolist() == [float(f"{200 + 10 * i}e-6") for i in range(31)]
    with pytest.raises(MagfinError, match="--vary"):
        parse_vary("k=1e999999:2:3")


def test_auto_scheduler_by_the_size_of_the_work(capsys: pytest.CaptureFixture[str]) -> None:
    # issue 26: the default (a process pool) took 7 s for 10 trajectories against 3.7 s local;
    # auto stays in this process unless there is per-design Python work to spread
    from conftest import run_cli
    from magfin.studies.schedulers import (
        AUTO_POOL_SECONDS,
        POINT_SECONDS,
        choose_scheduler,
    )
    assert choose_scheduler("auto", 10**6, ["final_state"], cores=2) == "local"
    # equilibria of 100 designs (~1 s here) never pay for a pool's 2-3 s start
    assert choose_scheduler("auto", 100, ["final_state", "equilibria"], cores=2) == "local"
    # PID runs: the pool exactly from the design whose estimate reaches the threshold
    n = math.ceil(AUTO_POOL_SECONDS / POINT_SECONDS["control"])
    assert choose_scheduler("auto", n - 1, ["control"], cores=2) == "local"
    assert choose_scheduler("auto", n, ["control"], cores=2) == "processes"
    assert choose_scheduler("auto", n, ["control"], cores=1) == "local"  # nothing to spread on
    assert choose_scheduler("dask", 1, ["final_state"]) == "dask"
    code, out, _ = run_cli(capsys, "sweep", "--vary", "initial_position=0.001:0.002:10",
                           "--t-end", "0.5", "--json")
    assert code == 0 and json.loads(out)["scheduler"] == "local"


def test_dataset_is_the_one_xarray_builds_from_the_table(model: Model) -> None:
    # to_dataset builds its variables on xarray's fast path (no probe of other array types):
    # the same Dataset as xarray's own construction from (dims, values, attrs), dtypes included,
    # and dask.array not imported for it (checked in a fresh process, where nothing else has)
    table = sweep_table(model, np.linspace(-2e-3, 2e-3, 3), [0.0, 0.1], 0.2,
                        parameters={"k": [model.k, 1.2 * model.k]}, quantities="final_state,"
                        "equilibria,frequency", tolerance=1e-6)
    built = xr.Dataset({n: (d, v, {"units": u}) for n, (d, v, u) in table.data.items()},
                       coords={n: (n, v, {"units": u}) for n, (v, u) in table.coords.items()},
                       attrs=dict(table.attrs))
    got = table.to_dataset()
    xr.testing.assert_identical(got, built)
    assert {n: got[n].dtype for n in got.variables} == {n: built[n].dtype
                                                        for n in built.variables}
    script = ("import sys, numpy as np\n"
              "from magfin.design.files import paper_design\n"
              "from magfin.studies.sweep import sweep_table\n"
              "t = sweep_table(paper_design(), np.array([1e-3]), [0.0], 0.05, tolerance=1e-6)\n"
              "t.to_dataset()\n"
              "print('dask.array' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=600, check=True).stdout
    assert out.strip() == "False"
