"""Speed sweeps: agreement with single runs, bit-identical parallel execution (processes and
Dask), checkpoint kill/resume, helpers and argument checks.

Cases are the smallest (1 car x 1 magnet, 3 modes, v/v_c 0.3 .. 0.6): one run takes ~0.01 s
once numba's cache is loaded. Every comparison is exact (``==`` / ``np.array_equal``, no
tolerance): a sweep point runs the same compiled code on the same data as a single run, in any
process, and checkpoints store floats as JSON, which reads back bit for bit.
"""

import importlib
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.batch.sweep import METRICS, SweepResult, sweep
from maglevsim.errors import ParameterError

# the module (``maglevsim.sweep`` may also be the function, re-exported by the package)
sweep_module = importlib.import_module("maglevsim.batch.points")  # its work function
RATIOS = [0.3, 0.4, 0.5, 0.6]


@pytest.fixture(scope="module")
def case():
    return ms.presets.cai_chen(n_modes=3)


@pytest.fixture(scope="module")
def serial(case):
    return sweep(case, speed_ratio=RATIOS, coupling="coupled")


def test_sweep_equals_individual_runs(case, serial):
    assert isinstance(serial, SweepResult) and len(serial) == len(RATIOS)
    assert serial.coupling == "coupled" and serial.case == case
    assert serial.critical_speed == case.guideway.critical_speed
    for i, ratio in enumerate(RATIOS):
        res = ms.simulate(case, speed_ratio=ratio, coupling="coupled")
        s = res.summary()
        assert serial.speed[i] == res.speed
        assert np.array_equal(serial.max_deflection[i], res.max_deflection)
        assert serial.max_deflection_ratio[i, 0] == s["max_deflection_ratio"][0.5]
        assert serial.max_car_acceleration[i] == s["max_car_acceleration"]
        assert (serial.car_acceleration_peak_to_peak[i].tolist()
                == s["car_acceleration_peak_to_peak"])
        assert serial.max_magnet_acceleration[i] == s["max_magnet_acceleration"]
        assert serial.units_simulated[i] == s["units_simulated"]
        assert serial.steady_state[i] == s["steady_state"]
        assert serial.dt[i] == s["dt"] and serial.dt_criterion[i] == s["dt_criterion"]
    assert serial.static_deflection == res.static_deflection
    assert np.array_equal(serial.obs_xi, res.obs_xi)
    assert np.allclose(serial.speed_ratio, RATIOS, rtol=1e-14, atol=0)


def test_speed_and_speed_ratio_agree(case, serial):
    by_speed = sweep(case, speed=serial.speed, coupling="coupled")
    assert by_speed == serial


def test_two_span_two_cars_shapes():
    case = ms.presets.cai_chen(n_cars=2, n_modes=3, guideway="two-span")
    sw = sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled")
    assert sw.max_deflection.shape == (2, 2) and sw.obs_xi.tolist() == [0.5, 1.5]
    assert sw.car_acceleration_peak_to_peak.shape == (2, 2)
    for i in range(2):
        res = ms.simulate(case, speed=sw.speed[i], coupling="uncoupled")
        car = np.abs(res.car_acceleration).max(axis=1)
        assert sw.max_car_acceleration_car_idx[i] == np.argmax(car)
        assert sw.max_car_acceleration[i] == car.max()
        mag = np.abs(res.magnet_acceleration).max(axis=1)
        assert sw.max_magnet_acceleration_magnet_idx[i] == np.argmax(mag)


def test_workers_bit_identical_to_serial(case, serial):
    par = sweep(case, speed_ratio=RATIOS, coupling="coupled", workers=2)
    assert par == serial
    for name in ("max_deflection", "max_car_acceleration", "car_acceleration_peak_to_peak",
                 "max_magnet_acceleration", "dt"):
        assert getattr(par, name).tobytes() == getattr(serial, name).tobytes()


def test_worker_errors_arrive_as_parameter_errors(case):
    unstable = case.with_solver(dt=0.05)  # beyond RK4's stability limit, 0.0102 s
    with pytest.raises(ParameterError, match="dt=0.05 is not allowed"):
        sweep(unstable, speed_ratio=[0.3, 0.4], coupling="uncoupled", workers=2)
    with pytest.raises(ParameterError, match="dt=0.05 is not allowed"):
        sweep(unstable, speed_ratio=[0.3], coupling="uncoupled")


def test_dask_local_cluster_bit_identical_to_serial(case, serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        by_address = sweep(case, speed_ratio=RATIOS, coupling="coupled", scheduler="dask",
                           address=cluster.scheduler_address)
        with distributed.Client(cluster) as client:
            by_client = sweep(case, speed_ratio=RATIOS, coupling="coupled", scheduler="dask",
                              address=client)
            assert client.status == "running"  # a client given is not closed
    assert by_address == serial
    assert by_client == serial


def test_dask_needs_an_address(case):
    pytest.importorskip("dask.distributed")
    with pytest.raises(ParameterError, match="address=None is not allowed.*no local cluster"):
        sweep(case, speed_ratio=[0.3], scheduler="dask")


def test_dask_missing_is_a_parameter_error(case, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)  # `import dask...` raises ImportError
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(ParameterError, match=r"install maglevsim\[dask\]"):
        sweep(case, speed_ratio=[0.3], scheduler="dask", address="tcp://127.0.0.1:1")


def test_progress_is_called_with_done_and_total(case):
    calls = []
    sweep(case, speed_ratio=[0.3, 0.4, 0.5], coupling="uncoupled",
          progress=lambda done, total: calls.append((done, total)))
    assert calls == [(0, 3), (1, 3), (2, 3), (3, 3)]


def test_peak_helpers(serial):
    i = int(np.argmax(serial.max_car_acceleration))
    p = serial.peak("car_acceleration")
    assert p["index"] == i == serial.argmax("car_acceleration")
    assert p["value"] == serial.max_car_acceleration[i] == p["max_car_acceleration"]
    assert p["speed"] == serial.speed[i]
    assert p["max_deflection_ratio"][0.5] == serial.max_deflection_ratio[i, 0]
    assert set(serial.peaks()) == set(METRICS)
    j = serial.argmax("deflection_ratio", xi=0.5)
    assert serial.metric("deflection_ratio", xi=0.5)[j] == serial.max_deflection_ratio[:, 0].max()
    assert serial.at(-1)["speed"] == serial.speed[-1]
    with pytest.raises(ParameterError, match="xi=0.7"):
        serial.metric("deflection_ratio", xi=0.7)
    with pytest.raises(ParameterError, match="did you mean 'car_acceleration'"):
        serial.metric("car_acel")
    assert np.array_equal(serial.max_car_acceleration_g, serial.max_car_acceleration / 9.81)


@pytest.mark.parametrize("name", ["max_car_acceleration", "car_accel", "speed", ""])
def test_metric_refuses_an_unknown_name(serial, name):
    """An unknown name is refused, naming it and the allowed names (no fall-through)."""
    with pytest.raises(ParameterError) as info:
        serial.metric(name)
    text = str(info.value)
    assert f"metric={name!r}" in text
    for allowed in METRICS:
        assert repr(allowed) in text


def test_metrics_come_from_the_schema(serial):
    from maglevsim.runs import schema

    assert list(METRICS) == ["deflection_ratio", *(f.metric for f in schema.SWEEP_FIELDS
                                                   if f.metric)]
    for f in schema.SWEEP_FIELDS:
        assert getattr(serial, f.name) is serial.data[f.name]
        if f.metric and len(f.dims) == 1:
            assert serial.metric(f.metric) is serial.data[f.name]
        elif f.metric:
            assert np.array_equal(serial.metric(f.metric), serial.data[f.name].max(axis=1))
    row = serial.at(0)
    assert set(row) >= {f.name for f in schema.SWEEP_FIELDS}
    assert list(row["max_deflection"]) == [0.5]  # xi keys are floats


def mean_car_acceleration(res):
    """A module-level extra metric (picklable by reference)."""
    return {"mean_car_acceleration": float(np.mean(res.car_acceleration)),
            "car_rms": np.sqrt(np.mean(res.car_acceleration ** 2, axis=1))}


def test_extra_metrics(case, tmp_path):
    sw = sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled", metrics=mean_car_acceleration,
               checkpoint=tmp_path)
    assert sw.extra["mean_car_acceleration"].shape == (2,) and sw.extra["car_rms"].shape == (2, 1)
    assert "mean_car_acceleration" in sw.peaks()
    again = sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled", metrics=mean_car_acceleration,
                  checkpoint=tmp_path, workers=2)
    assert again == sw
    plain = sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled", checkpoint=tmp_path)
    assert plain.extra == {}  # a different metrics function is a different point
    assert len(list(tmp_path.glob("point-*.json"))) == 4


@pytest.mark.parametrize("kwargs,fragment", [
    ({}, "exactly one of speed"),
    ({"speed": [100.0], "speed_ratio": [0.3]}, "exactly one of speed"),
    ({"speed": []}, "non-empty"),
    ({"speed": [[1.0, 2.0]]}, "one-dimensional"),
    ({"speed": [100.0, -1.0]}, "speed=-1.0 is not allowed"),
    ({"speed_ratio": [0.3, float("nan")]}, "speed_ratio=nan"),
    ({"speed": "fast"}, "a list or array of numbers"),
    ({"speed": [100.0], "coupling": "loose"}, "coupling='loose'"),
    ({"speed": [100.0], "workers": 0}, "workers=0"),
    ({"speed": [100.0], "scheduler": "threads"}, "scheduler='threads'"),
    ({"speed": [100.0], "address": "tcp://127.0.0.1:1"}, "unless scheduler='dask'"),
    ({"speed": [100.0], "scheduler": "dask", "workers": 2}, "workers=2"),
])
def test_bad_arguments(case, kwargs, fragment):
    with pytest.raises(ParameterError) as info:
        sweep(case, **kwargs)
    assert fragment in str(info.value)


def test_unwritable_checkpoint(case, tmp_path):
    plain = tmp_path / "file"
    plain.write_text("x")
    with pytest.raises(ParameterError, match="checkpoint=.* a writable directory"):
        sweep(case, speed=[100.0], checkpoint=plain / "sub")


# ------------------------------------------------------------------------------ checkpoints
KILLED_SWEEP = textwrap.dedent("""
    import sys, time
    import maglevsim as ms
    from maglevsim.sweep import sweep

    def progress(done, total):
        if done == 2:      # two points are on disk: wait here to be killed
            time.sleep(120)

    sweep(ms.presets.cai_chen(n_modes=3), speed_ratio=[0.3, 0.4, 0.5, 0.6],
          coupling="uncoupled", checkpoint=sys.argv[1], progress=progress)
    print("finished")
""")


def _points(directory: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in directory.glob("point-*.json")}


def test_checkpoint_kill_and_resume(case, tmp_path, monkeypatch):
    ckpt = tmp_path / "ckpt"
    proc = subprocess.Popen([sys.executable, "-c", KILLED_SWEEP, str(ckpt)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while (len(_points(ckpt)) if ckpt.exists() else 0) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the sweep did not write two points in 90 s"
            time.sleep(0.05)
        time.sleep(0.2)  # still two: the subprocess sleeps in its progress callback
        assert len(_points(ckpt)) == 2
    finally:
        proc.kill()
        out, _ = proc.communicate(timeout=30)
    assert "finished" not in out
    before = _points(ckpt)
    assert len(before) == 2
    assert not [p for p in ckpt.iterdir() if p.name.startswith(".")]  # no temp files

    calls = []
    real = sweep_module.simulate

    def counting(case, **kwargs):
        calls.append(kwargs["speed"])
        return real(case, **kwargs)

    monkeypatch.setattr(sweep_module, "simulate", counting)
    ratios = [0.3, 0.4, 0.5, 0.6]
    resumed = sweep(case, speed_ratio=ratios, coupling="uncoupled", checkpoint=ckpt)
    v_c = case.guideway.critical_speed
    assert calls == [0.5 * v_c, 0.6 * v_c]  # only the two missing points were computed
    after = _points(ckpt)
    assert len(after) == 4
    assert {k: after[k] for k in before} == before  # finished points were not rewritten
    calls.clear()
    fresh = sweep(case, speed_ratio=ratios, coupling="uncoupled")
    assert len(calls) == 4
    assert resumed == fresh

    calls.clear()
    assert sweep(case, speed_ratio=ratios, coupling="uncoupled", checkpoint=ckpt) == fresh
    assert calls == []  # everything from the checkpoint
    assert _points(ckpt) == after


def test_corrupt_or_foreign_checkpoint_is_recomputed(case, tmp_path):
    ratios = [0.3, 0.4]
    first = sweep(case, speed_ratio=ratios, coupling="uncoupled", checkpoint=tmp_path)
    files = sorted(tmp_path.glob("point-*.json"))
    files[0].write_text('{"trunc')
    from maglevsim.batch.sweep import CheckpointWarning

    with pytest.warns(CheckpointWarning, match="point-"):
        again = sweep(case, speed_ratio=ratios, coupling="uncoupled", checkpoint=tmp_path)
    assert again == first
    # another case, coupling or speed never reuses a point
    other = sweep(case, speed_ratio=ratios, coupling="coupled", checkpoint=tmp_path)
    assert not np.array_equal(other.max_car_acceleration, first.max_car_acceleration)
    assert len(list(tmp_path.glob("point-*.json"))) == 4
