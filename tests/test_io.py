"""Result files: xarray layout, netCDF (h5netcdf) save/load round trips, atomic writes, and
re-running a run from its file.

Round trips are exact (float64 stored as float64, ``np.array_equal`` with dtypes checked): a
file must give back the very numbers that were saved.
"""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import maglevsim as ms
from maglevsim import io
from maglevsim.batch.sweep import SweepResult, sweep
from maglevsim.errors import ParameterError


def assert_results_equal(a: ms.Result, b: ms.Result) -> None:
    for f in dataclasses.fields(ms.Result):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray) and x.dtype == y.dtype, f.name
            assert np.array_equal(x, y), f.name
        else:
            assert x == y, f.name


@pytest.fixture(scope="module")
def result():
    case = ms.presets.cai_chen(n_cars=2, n_modes=3, guideway="two-span")
    return ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")


def cube(res):
    """An extra metric with two values per speed."""
    return {"car_rms": np.sqrt(np.mean(res.car_acceleration ** 2, axis=1))}


@pytest.fixture(scope="module")
def sweep_result():
    case = ms.presets.cai_chen(n_cars=2, n_modes=3, guideway="two-span")
    return sweep(case, speed_ratio=[0.3, 0.4, 0.5], coupling="uncoupled", metrics=cube)


def test_result_dataset_layout(result):
    ds = io.to_xarray(result)
    assert ds["displacement"].dims == ("dof", "time")
    assert ds["acceleration"].dims == ("dof", "time")
    assert ds["magnet_force"].dims == ("magnet", "time")
    assert ds["unit_modal"].dims == ("mode", "unit_time")
    assert ds["max_deflection"].dims == ("xi",)
    assert list(ds["dof"].values) == list(result.dof_labels)
    assert ds.sizes["magnet"] == result.magnet_force.shape[0]
    for name in (*ds.data_vars, *ds.coords):
        assert "units" in ds[name].attrs and ds[name].attrs["long_name"], name
    assert ds["magnet_force"].attrs["units"] == "N"
    assert ds.attrs["coupling"] == "uncoupled"
    assert ds.attrs["maglevsim_version"] == ms.__version__
    assert ds.attrs["speed"] == result.speed
    from maglevsim.config.case import case_to_toml
    assert ds.attrs["case_toml"] == case_to_toml(result.case)
    assert np.array_equal(ds["max_deflection_ratio"].values,
                          result.max_deflection / result.static_deflection)


def test_result_round_trip_in_memory(result):
    back = io.from_xarray(io.to_xarray(result))
    assert_results_equal(back, result)
    assert back == result


def test_result_save_load(result, tmp_path):
    path = tmp_path / "run.nc"
    assert io.save(result, path) == path
    back = io.load(path)
    assert isinstance(back, ms.Result)
    assert_results_equal(back, result)
    assert back == result
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]  # no temp file left
    with xr.open_dataset(path, engine="h5netcdf") as ds:  # a plain netCDF-4 file
        assert ds["displacement"].shape == result.displacement.shape


def test_a_file_can_be_rerun(result, tmp_path):
    path = tmp_path / "run.nc"
    io.save(result, path)
    back = io.load(path)
    again = ms.simulate(back.case, speed=back.speed, coupling=back.coupling)
    assert_results_equal(again, result)


def test_sweep_dataset_layout(sweep_result):
    ds = io.to_xarray(sweep_result)
    assert ds["max_deflection_ratio"].dims == ("speed", "xi")
    assert ds["car_acceleration_peak_to_peak"].dims == ("speed", "car")
    assert ds["max_car_acceleration"].dims == ("speed",)
    assert set(ds.sizes) >= {"speed", "xi", "car"}
    assert np.array_equal(ds["speed_ratio"].values, sweep_result.speed_ratio)
    assert ds["max_car_acceleration"].attrs["units"] == "m/s^2"
    for name in (*ds.data_vars, *ds.coords):
        assert "units" in ds[name].attrs and ds[name].attrs["long_name"], name
    assert ds.attrs["coupling"] == "uncoupled"
    assert ds.attrs["maglevsim_version"] == ms.__version__
    assert "[vehicle]" in ds.attrs["case_toml"]
    assert ds["extra_car_rms"].dims == ("speed", "car_rms_dim1")


def test_sweep_round_trip(sweep_result, tmp_path):
    assert io.from_xarray(io.to_xarray(sweep_result)) == sweep_result
    path = tmp_path / "sweep.nc"
    io.save(sweep_result, path)
    back = io.load(path)
    assert isinstance(back, SweepResult)
    assert back == sweep_result
    assert back.case == sweep_result.case
    for name in ("speed", "max_deflection", "max_car_acceleration",
                 "car_acceleration_peak_to_peak", "units_simulated", "steady_state",
                 "max_car_acceleration_car_idx"):
        assert getattr(back, name).dtype == getattr(sweep_result, name).dtype, name
    assert back.dt_criterion == sweep_result.dt_criterion
    assert np.array_equal(back.extra["car_rms"], sweep_result.extra["car_rms"])


def test_save_replaces_atomically(result, sweep_result, tmp_path, monkeypatch):
    path = tmp_path / "out.nc"
    io.save(sweep_result, path)
    old = path.read_bytes()

    def broken(fd):  # the disk fills while the temporary file is written
        raise OSError("disk full")

    # the file is built in memory and reaches the disk through files.atomic_write
    monkeypatch.setattr("maglevsim.files.os.fsync", broken)
    with pytest.raises(OSError, match="disk full"):
        io.save(result, path)
    assert path.read_bytes() == old  # the previous file is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc"]  # temp file removed


def test_load_refuses_other_files(tmp_path):
    with pytest.raises(ParameterError, match="an existing maglevsim result file"):
        io.load(tmp_path / "none.nc")
    text = tmp_path / "text.nc"
    text.write_text("not netCDF")
    with pytest.raises(ParameterError, match="a netCDF-4 file written by maglevsim"):
        io.load(text)
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(foreign, engine="h5netcdf")
    with pytest.raises(ParameterError, match="maglevsim_kind=None"):
        io.load(foreign)


def test_newer_format_is_refused(sweep_result):
    ds = io.to_xarray(sweep_result)
    ds.attrs["maglevsim_format"] = io.FORMAT + 1
    with pytest.raises(ParameterError, match="upgrade maglevsim"):
        io.from_xarray(ds)


def test_save_refuses_other_objects(tmp_path):
    with pytest.raises(ParameterError, match="a maglevsim Result or SweepResult"):
        io.save({"a": 1}, tmp_path / "x.nc")


def test_results_module_imports_neither_xarray_nor_config():
    code = ("import sys, maglevsim.runs.schema, maglevsim.runs.result, maglevsim.sweep; "
            "print('xarray' in sys.modules, 'maglevsim.config.case' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.split() == ["False", "False"]


# (no circle results -> io -> results: tests/test_layers.py checks every import of src/)


# ---------------------------------------------------------------------------------- layout 1
# tests/data/format1-*.nc were written by maglevsim at commit 0ec4857 (layout 1: names such as
# peak_deflection and max_car_accel, the step facts in extra_json) with
#   case = ms.presets.cai_chen(n_cars=2, n_magnets=1, n_modes=3, guideway="two-span")
#   io.save(ms.simulate(case, speed_ratio=0.3, coupling="uncoupled"), "format1-result.nc")
#   io.save(sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled", metrics=car_rms), ...)
# with car_rms(res) = {"car_rms": rms of res.car_acceleration over time, per car}.
DATA = Path(__file__).parent / "data"
# files written before SolverSettings.support_record hold the entering span's record at the
# support instants, and load with support_record = "entering" (io._case)
OLD_CASE = ms.presets.cai_chen(n_cars=2, n_magnets=1, n_modes=3,
                               guideway="two-span").with_solver(support_record="entering")


#: a fresh run against an old file: counters exactly, floats within the golden tolerance
#: (rtol 1e-9 of each array's scale: tests/golden/cases.py says why; the file was written on
#: another CPU, so the last bits may differ)
RTOL = 1e-9


def assert_close_to_scale(a, b, name: str) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, name
    scale = max(np.abs(a).max(initial=0.0), np.abs(b).max(initial=0.0))
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * scale, err_msg=name)


RESULT_ARRAYS = {"displacement": "displacement", "velocity": "velocity",
                 "acceleration": "acceleration", "magnet_force": "magnet_force",
                 "guideway_input": "guideway_input", "unit_modal": "unit_modal",
                 "max_deflection": "peak_deflection", "unit_peaks": "unit_peaks"}


def test_a_layout_1_result_file_loads_its_stored_arrays_exactly():
    with xr.open_dataset(DATA / "format1-result.nc", engine="h5netcdf") as raw:
        assert raw.attrs["maglevsim_format"] == 1 and "peak_deflection" in raw
        stored = {name: raw[var].values for name, var in RESULT_ARRAYS.items()}
        stored["time"] = raw["time"].values
    old = io.load(DATA / "format1-result.nc")
    assert isinstance(old, ms.Result) and old.case == OLD_CASE
    for name, values in stored.items():
        got = getattr(old, name)
        assert got.dtype == values.dtype and np.array_equal(got, values), name


def test_a_layout_1_result_file_agrees_with_a_fresh_run():
    old = io.load(DATA / "format1-result.nc")
    new = ms.simulate(OLD_CASE, speed_ratio=0.3, coupling="uncoupled")
    for name in ("time", *RESULT_ARRAYS):
        assert_close_to_scale(getattr(old, name), getattr(new, name), name)
    assert old.deflection_ratio.keys() == new.deflection_ratio.keys()
    for key, value in old.deflection_ratio.items():
        assert_close_to_scale(value, new.deflection_ratio[key], f"deflection_ratio {key}")
    assert_close_to_scale(old.solver.dt, new.solver.dt, "dt")
    assert old.solver.dt_aligned == new.solver.dt_aligned
    assert old.solver.n_slots == new.solver.n_slots
    assert old.solver.message == new.solver.message == "steady state after 10 units"


def test_a_layout_1_sweep_file_loads_its_stored_arrays_exactly():
    with xr.open_dataset(DATA / "format1-sweep.nc", engine="h5netcdf") as raw:
        assert raw.attrs["maglevsim_format"] == 1 and "max_car_accel" in raw
        stored = {"max_car_acceleration": raw["max_car_accel"].values,
                  "max_deflection": raw["max_deflection"].values,
                  "a_w": raw["a_w"].values, "dt": raw["dt"].values,
                  "units_simulated": raw["units_simulated"].values}
        car_rms = raw["extra_car_rms"].values
    old = io.load(DATA / "format1-sweep.nc")
    assert isinstance(old, SweepResult) and old.case == OLD_CASE
    assert np.array_equal(old.max_car_acceleration, stored.pop("max_car_acceleration"))
    for name, values in stored.items():
        assert np.array_equal(old.data[name], values), name
    assert old.extra["car_rms"].shape == (2, 2)
    assert np.array_equal(old.extra["car_rms"], car_rms)


def test_a_layout_1_sweep_file_agrees_with_a_fresh_sweep():
    old = io.load(DATA / "format1-sweep.nc")
    new = sweep(OLD_CASE, speed_ratio=[0.3, 0.5], coupling="uncoupled")
    for name in ("max_magnet_acceleration_magnet_idx", "units_simulated"):
        assert np.array_equal(old.data[name], new.data[name]), name  # integers: exactly
    for name in ("max_deflection", "max_car_acceleration", "a_w", "dt"):
        assert_close_to_scale(old.data[name], new.data[name], name)
    assert old.dt_criterion == new.dt_criterion
    # the peak to peak is now taken over the last (steady) unit period only (issue 9), not
    # over the whole reported passage: never larger, and the same to the steady-state
    # tolerance (measured: 8.5e-8 relative at most for these points)
    p_old, p_new = (r.data["car_acceleration_peak_to_peak"] for r in (old, new))
    assert np.all(p_new <= p_old * (1 + RTOL)) and np.allclose(p_new, p_old, rtol=1e-4,
                                                               atol=0.0)


def test_the_schema_tables_match_the_classes():
    from maglevsim.runs import schema
    from maglevsim.runs.result import SolverInfo

    names = [f.name for f in dataclasses.fields(ms.Result)]
    assert set(names) == {"case", "solver", "stability",
                          *(f.name for f in schema.RESULT_FIELDS)}
    assert [f.name for f in dataclasses.fields(SolverInfo)] == [
        f.name for f in schema.SOLVER_FIELDS]
    assert set(f.name for f in dataclasses.fields(SweepResult)) == {
        "case", *(f.name for f in schema.SWEEP_HEADER), "data", "extra"}
