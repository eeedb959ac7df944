"""Result and checkpoint files are validated on read (issue 8, section 2).

A table of damaged files, each with the fragment its one-line error (netCDF files, through
``io.load`` and ``maglevsim plot``) or its warning (checkpoints: the point is recomputed) must
contain; then property-based tests (hypothesis): mutated result files and case files either
load or raise a :class:`ParameterError`, never another exception.
"""

import importlib
import json
import shutil
import tempfile
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import maglevsim as ms
from maglevsim import io
from maglevsim.batch.sweep import CheckpointWarning, SweepResult, sweep
from maglevsim.cli import cli
from maglevsim.config.case import case_to_toml, load_case
from maglevsim.errors import ParameterError

sweep_module = importlib.import_module("maglevsim.batch.points")  # its work function

DATA = Path(__file__).parent / "data"
CASE = ms.presets.cai_chen(n_modes=2)
SWEEP_CASE = ms.presets.cai_chen(n_cars=2, n_modes=2)
RATIOS = [0.3, 0.4]


def car_rms(res):
    return {"car_rms": np.sqrt(np.mean(res.car_acceleration ** 2, axis=1))}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A valid result file and a valid sweep file (with an extra metric)."""
    d = tmp_path_factory.mktemp("valid")
    res = ms.simulate(CASE, speed_ratio=0.3, coupling="uncoupled")
    sw = sweep(SWEEP_CASE, speed_ratio=RATIOS, coupling="uncoupled", metrics=car_rms)
    return {"result": io.save(res, d / "result.nc"), "sweep": io.save(sw, d / "sweep.nc"),
            "format1-result": DATA / "format1-result.nc",
            "format1-sweep": DATA / "format1-sweep.nc"}


# ------------------------------------------------------------------------- damaged netCDF
def _attr(name, value):
    def edit(ds):
        ds.attrs[name] = value
        return ds
    return edit


def _drop_attr(name):
    def edit(ds):
        del ds.attrs[name]
        return ds
    return edit


def _drop_var(name):
    return lambda ds: ds.drop_vars(name)


def _put(name, index, value):
    def edit(ds):
        values = ds[name].values.copy()
        values[index] = value
        ds[name] = (ds[name].dims, values, ds[name].attrs)
        return ds
    return edit


def _truncate(dim, n):
    return lambda ds: ds.isel({dim: slice(0, n)})


def _case_edit(old, new):
    def edit(ds):
        assert old in ds.attrs["case_toml"]
        ds.attrs["case_toml"] = ds.attrs["case_toml"].replace(old, new)
        return ds
    return edit


def _flat_var(name):
    """``name`` over its first dimension only."""
    def edit(ds):
        var = ds[name]
        return ds.assign({name: ((var.dims[0],), var.values[:, 0])})
    return edit


def _max_deflection_off(ds):
    ds["max_deflection"] = ds["max_deflection"] * 1.5
    return ds


NETCDF = [
    # (id, base file, edit of the dataset, fragment of the error)
    ("no displacement", "result", _drop_var("displacement"), "displacement=<missing>"),
    ("no change_history", "result", _drop_var("change_history"), "change_history=<missing>"),
    ("no time coordinate", "result", _drop_var("time"), "time=<missing>"),
    ("no dt attribute", "result", _drop_attr("dt"), "dt=<missing>"),
    ("no message attribute", "result", _drop_attr("message"), "message=<missing>"),
    ("no case_toml", "result", _drop_attr("case_toml"), "case_toml=<missing>"),
    ("no format attribute", "result", _drop_attr("maglevsim_format"),
     "maglevsim_format=<missing>"),
    ("format 'x'", "result", _attr("maglevsim_format", "x"), "maglevsim_format='x'"),
    ("format 1.5", "result", _attr("maglevsim_format", 1.5), "maglevsim_format=1.5"),
    ("format from the future", "result", _attr("maglevsim_format", io.FORMAT + 1),
     "upgrade maglevsim"),
    ("foreign kind", "result", _attr("maglevsim_kind", "Other"), "maglevsim_kind='Other'"),
    ("NaN in displacement", "result", _put("displacement", (0, 3), np.nan),
     "displacement=<1 NaN or infinite of"),
    ("inf in unit_peaks", "result", _put("unit_peaks", (0, 0), np.inf),
     "unit_peaks=<1 NaN or infinite"),
    ("NaN speed attribute", "result", _attr("speed", np.nan), "speed=nan"),
    ("text steps_per_unit", "result", _attr("steps_per_unit", "many"), "steps_per_unit='many'"),
    ("steady_state 2", "result", _attr("steady_state", 2), "steady_state=2"),
    ("mode dimension truncated", "result", _truncate("mode", 1), "dimension mode=<length 1>"),
    ("dof dimension truncated", "result", _truncate("dof", 1), "dimension dof=<length 1>"),
    ("unit_change truncated", "result", _truncate("unit_change", 2),
     "dimension unit_change=<length 2>"),
    ("displacement without time", "result", _flat_var("displacement"),
     "displacement=<a variable over (dof)>"),
    ("case disagrees with the modes", "result", _case_edit("n_modes = 2", "n_modes = 3"),
     "dimension mode=<length 2> is not allowed: expected length 3"),
    ("case_toml not TOML", "result", _attr("case_toml", "[[[vehicle"), "case_toml="),
    ("max_deflection not the last unit's", "result", _max_deflection_off,
     "the last row of unit_peaks"),
    ("sweep: no a_w", "sweep", _drop_var("a_w"), "a_w=<missing>"),
    ("sweep: no coupling", "sweep", _drop_attr("coupling"), "coupling=<missing>"),
    ("sweep: NaN metric", "sweep", _put("max_car_acceleration", 1, np.nan),
     "max_car_acceleration=<1 NaN or infinite of 2 values>"),
    ("sweep: car truncated", "sweep", _truncate("car", 1), "dimension car=<length 1>"),
    ("sweep: xi emptied", "sweep", _truncate("xi", 0), "dimension xi=<length 0>"),
    ("sweep: flags not 0/1", "sweep", _put("steady_state", 0, 3), "flags, 0 or 1"),
    ("sweep: format 'x'", "sweep", _attr("maglevsim_format", "x"), "maglevsim_format='x'"),
    ("sweep: extra_names not JSON", "sweep", _attr("extra_names", "[car"), "extra_names='[car'"),
    ("sweep: extra metric dropped", "sweep", _drop_var("extra_car_rms"),
     "extra_car_rms=<missing>"),
    ("layout 1: peak_deflection dropped", "format1-result", _drop_var("peak_deflection"),
     "max_deflection=<missing>"),
    ("layout 1: extra_json broken", "format1-result", _attr("extra_json", "{"), "extra_json="),
    ("layout 1 sweep: NaN", "format1-sweep", _put("max_car_accel", 0, np.nan),
     "max_car_acceleration=<1 NaN"),
]


def _foreign_hdf5(path, valid):
    with h5py.File(path, "w") as f:
        f["a"] = np.arange(3)


def _foreign_netcdf(path, valid):
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(path, engine="h5netcdf")


def _half_file(path, valid):
    data = valid["result"].read_bytes()
    path.write_bytes(data[: len(data) // 2])


OTHER = [
    # (id, writer of the file, fragment)
    ("foreign HDF5 file", _foreign_hdf5, "maglevsim_kind=None"),
    ("foreign netCDF file", _foreign_netcdf, "maglevsim_kind=None"),
    ("text file named .nc", lambda p, v: p.write_text("time,x\n0,1\n"),
     "a netCDF-4 file written by maglevsim"),
    ("empty file", lambda p, v: p.write_bytes(b""), "a netCDF-4 file written by maglevsim"),
    ("half a file", _half_file, "a netCDF-4 file written by maglevsim"),
]


def _damaged(files, tmp_path, case_id):
    for name, base, edit, fragment in NETCDF:
        if name == case_id:
            ds = xr.load_dataset(files[base], engine="h5netcdf")
            path = tmp_path / "damaged.nc"
            edit(ds).to_netcdf(path, engine="h5netcdf")
            return path, fragment
    for name, write, fragment in OTHER:
        if name == case_id:
            path = tmp_path / "damaged.nc"
            write(path, files)
            return path, fragment
    raise AssertionError(case_id)  # pragma: no cover


ALL_IDS = [row[0] for row in NETCDF] + [row[0] for row in OTHER]


@pytest.mark.parametrize("case_id", ALL_IDS)
def test_damaged_file_is_one_error(files, tmp_path, case_id):
    path, fragment = _damaged(files, tmp_path, case_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning escapes io.load
        with pytest.raises(ParameterError) as info:
            io.load(path)
    message = str(info.value)
    assert fragment in message
    assert str(path) in message and "\n" not in message

    res = CliRunner().invoke(cli, ["plot", str(path), "--out", str(tmp_path / "x.png")])
    assert res.exit_code == 2, (res.stdout, res.stderr)
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert fragment in lines[0] and str(path) in lines[0]
    assert "Traceback" not in res.stdout + res.stderr
    assert not (tmp_path / "x.png").exists()


def test_valid_files_still_load_and_plot(files, tmp_path):
    for name in ("result", "sweep", "format1-result", "format1-sweep"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            io.load(files[name])
    res = CliRunner().invoke(cli, ["plot", str(files["sweep"]), "--out",
                                   str(tmp_path / "s.png")])
    assert res.exit_code == 0, res.stderr
    assert (tmp_path / "s.png").exists()


def test_a_new_field_is_checked_without_new_code(files, monkeypatch):
    """The checks come from the schema tables: a field added there is required in a file."""
    from maglevsim.runs import schema

    ds = xr.load_dataset(files["result"], engine="h5netcdf")
    monkeypatch.setattr(schema, "SOLVER_FIELDS", (*schema.SOLVER_FIELDS,
                                                  schema.Field("budget", (), "s", "a budget")))
    with pytest.raises(io.ResultFileError, match="budget=<missing>"):
        io.check_dataset(ds, CASE)


# ---------------------------------------------------------------------------- checkpoints
@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory):
    """A checkpoint directory of a two-point sweep, and that sweep."""
    d = tmp_path_factory.mktemp("ckpt")
    return d, sweep(CASE, speed_ratio=RATIOS, coupling="uncoupled", checkpoint=d)


def _forge(doc):
    """``doc`` with a checksum that matches its (edited) content."""
    payload = {k: v for k, v in doc.items() if k != "sha256"}
    return {**payload, "sha256": sweep_module._checksum(payload)}


def _edit(change, forge=False):
    def edit(text):
        doc = json.loads(text)
        change(doc)
        return json.dumps(_forge(doc) if forge else doc)
    return edit


def _set(name, value):
    return lambda doc: doc["metrics"].__setitem__(name, value)


def _drop(name):
    return lambda doc: doc["metrics"].pop(name)


CHECKPOINTS = [
    # (id, edit of the file's text, fragment of the warning)
    ("missing metric", _edit(_drop("a_w")), "checksum does not match"),
    ("missing metric, checksum forged", _edit(_drop("a_w"), forge=True),
     "metric a_w is missing"),
    ("edited value", _edit(_set("max_car_acceleration", 1.0)), "checksum does not match"),
    ("NaN", _edit(_set("max_car_acceleration", float("nan"))), "checksum does not match"),
    ("NaN, checksum forged", _edit(_set("max_car_acceleration", float("nan")), forge=True),
     "max_car_acceleration holds nan"),
    ("wrong length", _edit(_set("max_deflection", [0.1, 0.2])), "checksum does not match"),
    ("wrong length, checksum forged", _edit(_set("max_deflection", [0.1, 0.2]), forge=True),
     "max_deflection has 2 values, expected a list of 1"),
    ("wrong type, checksum forged", _edit(_set("steady_state", 1), forge=True),
     "steady_state holds 1, expected bool"),
    ("wrong checksum", _edit(lambda doc: doc.__setitem__("sha256", "0" * 64)),
     "checksum does not match"),
    ("no checksum (older maglevsim)", _edit(lambda doc: doc.pop("sha256")), "no checksum"),
    ("other key", _edit(lambda doc: doc.__setitem__("key", "abc")), "not the checkpoint"),
    ("bad JSON", lambda text: text[: len(text) // 2], "not valid JSON"),
    ("empty file", lambda text: "", "not valid JSON"),
    ("a JSON list", lambda text: "[1, 2]", "not the checkpoint"),
    ("metrics not a table", _edit(lambda doc: doc.__setitem__("metrics", [1]), forge=True),
     "it has no metrics"),
]


@pytest.mark.parametrize("case_id", [row[0] for row in CHECKPOINTS])
def test_damaged_checkpoint_is_recomputed_with_a_warning(checkpointed, tmp_path, monkeypatch,
                                                          case_id):
    source, first = checkpointed
    ckpt = tmp_path / "ckpt"
    shutil.copytree(source, ckpt)
    edit, fragment = next((e, f) for i, e, f in CHECKPOINTS if i == case_id)
    damaged = sorted(ckpt.glob("point-*.json"))[0]
    damaged.write_text(edit(damaged.read_text()))
    calls = []
    real = sweep_module.simulate
    monkeypatch.setattr(sweep_module, "simulate",
                        lambda case, **kw: calls.append(kw["speed"]) or real(case, **kw))
    with pytest.warns(CheckpointWarning) as record:
        again = sweep(CASE, speed_ratio=RATIOS, coupling="uncoupled", checkpoint=ckpt)
    assert again == first
    assert len(calls) == 1  # the damaged point only
    messages = [str(w.message) for w in record if w.category is CheckpointWarning]
    assert len(messages) == 1 and fragment in messages[0] and "\n" not in messages[0]
    assert str(damaged) in messages[0] and "recomputed" in messages[0]
    # the point was written again, with a checksum, and is trusted from now on
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert sweep(CASE, speed_ratio=RATIOS, coupling="uncoupled", checkpoint=ckpt) == first
    assert "sha256" in json.loads(damaged.read_text())


def test_intact_checkpoints_are_trusted_silently(checkpointed, monkeypatch):
    source, first = checkpointed
    monkeypatch.setattr(sweep_module, "simulate", None)  # nothing is computed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert sweep(CASE, speed_ratio=RATIOS, coupling="uncoupled", checkpoint=source) == first


# ---------------------------------------------------------------------------- properties
# few examples, no shrinking (a failure prints its draws): the file stays fast
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True,
                    phases=[Phase.explicit, Phase.generate],
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def _load_outcome(path):
    """Load ``path``: a Result/SweepResult or a ParameterError; anything else fails."""
    try:
        obj = io.load(path)
    except ParameterError as exc:
        assert str(exc).startswith(f"{path}: ") or "file=" in str(exc)
        return exc
    assert isinstance(obj, (ms.Result, SweepResult))
    return obj


@PROPERTY
@given(data=st.data())
def test_mutated_bytes_of_a_result_file(files, data):
    raw = bytearray(files["result"].read_bytes())
    edits = data.draw(st.lists(st.tuples(st.integers(0, len(raw) - 1), st.integers(0, 255)),
                               min_size=1, max_size=8))
    for pos, byte in edits:
        raw[pos] = byte
    if data.draw(st.booleans()):
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "mutated.nc"
        path.write_bytes(bytes(raw))
        _load_outcome(path)


VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 10**6),
                   st.text(max_size=5), st.booleans())


@PROPERTY
@given(data=st.data())
def test_mutated_values_of_a_result_file(files, data):
    base = data.draw(st.sampled_from(["result", "sweep"]))
    ds = xr.load_dataset(files[base], engine="h5netcdf")
    for _ in range(data.draw(st.integers(1, 3))):
        what = data.draw(st.sampled_from(["attr", "var", "drop", "truncate"]))
        if what == "attr":
            ds.attrs[data.draw(st.sampled_from(sorted(ds.attrs)))] = data.draw(VALUES)
        elif what == "var":
            name = data.draw(st.sampled_from(sorted(n for n in ds.data_vars
                                                     if ds[n].dtype.kind in "fiu")))
            values = ds[name].values.astype(float)
            flat = values.reshape(-1)
            if flat.size:
                flat[data.draw(st.integers(0, flat.size - 1))] = data.draw(st.floats())
            ds[name] = (ds[name].dims, values)
        elif what == "drop":
            ds = ds.drop_vars(data.draw(st.sampled_from(sorted(ds.variables))))
        else:
            dim = data.draw(st.sampled_from(sorted(ds.sizes)))
            ds = ds.isel({dim: slice(0, data.draw(st.integers(0, ds.sizes[dim])))})
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "mutated.nc"
        try:
            ds.to_netcdf(path, engine="h5netcdf")
        except Exception:  # a value netCDF (h5netcdf) cannot store: nothing to read
            return
        _load_outcome(path)


CASE_TEXT = case_to_toml(CASE)
PIECES = st.sampled_from(["=", "[", "]", "\"", "'", "\n", "#", "1e999", "nan", "-", ".", "x",
                          "[vehicle]", "n_modes = ", "true", "{", "}", ",", "0", "\\"])


@PROPERTY
@given(data=st.data())
def test_mutated_case_files(data):
    text = CASE_TEXT
    for _ in range(data.draw(st.integers(1, 4))):
        pos = data.draw(st.integers(0, len(text)))
        cut = data.draw(st.integers(0, 12))
        text = text[:pos] + data.draw(st.one_of(PIECES, st.text(max_size=4))) + text[pos + cut:]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "case.toml"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        try:
            case = load_case(path)
        except ParameterError:
            return
        assert isinstance(case, ms.Case)
