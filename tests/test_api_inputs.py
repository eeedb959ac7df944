"""Bad inputs to the Python API: each one raises ParameterError naming the parameter.

One table, one process, no long runs: the only simulations are two short uncoupled runs of
``cai_chen(n_modes=2)`` (module fixtures) for the checks on results.
"""

from __future__ import annotations

import dataclasses
import decimal
import importlib
import math
import pickle
import time

import numpy as np
import pytest

import maglevsim as ms

sweep_module = importlib.import_module("maglevsim.batch.sweep")  # ms.sweep is the function
runner_module = importlib.import_module("maglevsim.batch.runner")

CASE = ms.presets.cai_chen(n_modes=2)
V, G, S = CASE.vehicle, CASE.guideway, CASE.solver


def vehicle(**changes):
    return dataclasses.replace(V, **changes)


def two_magnets(positions):
    return vehicle(n_magnets=2, magnet_positions=positions)


def _module_metrics(res):  # picklable: module level
    return {"speed_again": res.speed}


@pytest.fixture(scope="module")
def result():
    return ms.simulate(CASE, 100.0, coupling="uncoupled")


@pytest.fixture(scope="module")
def sweep_result():
    return ms.sweep(CASE, [100.0, 120.0], coupling="uncoupled")


# (id, call, fragment of the message naming the parameter); ``call`` takes the fixtures
# ``result`` and ``sweep_result`` (most ignore them)
BAD = [
    # --- Case
    ("case-vehicle-str", lambda r, s: ms.Case("abc", G), "vehicle='abc'"),
    ("case-guideway-str", lambda r, s: ms.Case(V, "x"), "guideway='x'"),
    ("case-swapped", lambda r, s: ms.Case(G, V), "vehicle=<Guideway>"),
    ("case-solver-str", lambda r, s: ms.Case(V, G, solver="fast"), "solver='fast'"),
    ("case-solver-dict", lambda r, s: ms.Case(V, G, solver={"dt": 1e-3}), "solver=<dict>"),
    ("case-name-int", lambda r, s: ms.Case(V, G, name=3), "name=3"),
    ("case-with-vehicle-typo", lambda r, s: CASE.with_vehicle(car_mass=1.0),
     "car_mass=<unknown keyword>"),
    ("case-with-guideway-typo", lambda r, s: CASE.with_guideway(n_mode=3),
     "did you mean 'n_modes'?"),
    ("case-with-solver-typo", lambda r, s: CASE.with_solver(dtt=1e-3), "dtt="),
    # --- Vehicle: numbers are numbers
    ("vehicle-mass-str", lambda r, s: vehicle(car_body_mass="45700"), "car_body_mass='45700'"),
    ("vehicle-mass-bool", lambda r, s: vehicle(car_body_mass=True), "car_body_mass=True"),
    ("vehicle-mass-decimal", lambda r, s: vehicle(car_body_mass=decimal.Decimal("45700")),
     "car_body_mass="),
    ("vehicle-mass-0d-array", lambda r, s: vehicle(car_body_mass=np.array(45700.0)),
     "car_body_mass=<array of shape ()"),
    ("vehicle-mass-complex", lambda r, s: vehicle(car_body_mass=1 + 0j), "car_body_mass="),
    ("vehicle-mass-nan", lambda r, s: vehicle(car_body_mass=math.nan), "car_body_mass=nan"),
    ("vehicle-ncars-str", lambda r, s: vehicle(n_cars="2"), "n_cars='2'"),
    ("vehicle-ncars-bool", lambda r, s: vehicle(n_cars=True), "n_cars=True"),
    ("vehicle-pitch-int", lambda r, s: vehicle(pitch=1), "pitch=1"),
    ("vehicle-positions-str", lambda r, s: vehicle(magnet_positions="12"),
     "magnet_positions='12'"),
    ("vehicle-positions-str-items", lambda r, s: two_magnets(["1", "2"]),
     "magnet_positions[0]='1'"),
    ("vehicle-positions-bool", lambda r, s: vehicle(magnet_positions=[True]),
     "magnet_positions[0]=True"),
    ("vehicle-positions-duplicate", lambda r, s: two_magnets([5.0, 5.0]),
     "magnet_positions=[5.0, 5.0] is not allowed: expected distinct positions"),
    ("vehicle-positions-duplicate-np", lambda r, s: two_magnets(np.array([7.5, 7.5])),
     "two magnets cannot share a point"),
    # --- simulate
    ("simulate-case-str", lambda r, s: ms.simulate("cai-chen", 100.0),
     "case='cai-chen' is not allowed: expected a maglevsim.Case"),
    ("simulate-case-none", lambda r, s: ms.simulate(None, 100.0), "case=None"),
    ("simulate-coupling-int", lambda r, s: ms.simulate(CASE, 100.0, coupling=3), "coupling=3"),
    ("simulate-coupling-typo", lambda r, s: ms.simulate(CASE, 100.0, coupling="coupld"),
     "did you mean 'coupled'?"),
    ("simulate-speed-bool", lambda r, s: ms.simulate(CASE, True), "speed=True"),
    ("simulate-speed-str", lambda r, s: ms.simulate(CASE, "100"), "speed='100'"),
    ("simulate-speed-negative", lambda r, s: ms.simulate(CASE, -5.0), "speed=-5.0"),
    ("simulate-speed-and-ratio", lambda r, s: ms.simulate(CASE, 100.0, speed_ratio=0.3),
     "exactly one of speed"),
    ("simulate-ratio-str", lambda r, s: ms.simulate(CASE, speed_ratio="0.3"),
     "speed_ratio='0.3'"),
    ("simulate-dt-str", lambda r, s: ms.simulate(CASE, 100.0, dt="1e-3"), "dt='1e-3'"),
    ("simulate-dt-bool", lambda r, s: ms.simulate(CASE, 100.0, dt=True), "dt=True"),
    ("simulate-progress-int", lambda r, s: ms.simulate(CASE, 100.0, progress=5),
     "progress=5 is not allowed: expected a function"),
    # --- sweep
    ("sweep-case-str", lambda r, s: ms.sweep("cai-chen", [100.0]), "case='cai-chen'"),
    ("sweep-speed-str", lambda r, s: ms.sweep(CASE, "100"), "speed='100'"),
    ("sweep-speed-str-items", lambda r, s: ms.sweep(CASE, ["100", "120"]),
     "speed='100' is not allowed: expected a list or array"),
    ("sweep-speed-nan", lambda r, s: ms.sweep(CASE, [100.0, math.nan]), "speed=nan"),
    ("sweep-speed-negative", lambda r, s: ms.sweep(CASE, [-1.0]), "speed=-1.0"),
    ("sweep-speed-empty", lambda r, s: ms.sweep(CASE, []), "speed=[]"),
    ("sweep-speed-2d", lambda r, s: ms.sweep(CASE, np.ones((2, 2))), "speed=<array"),
    ("sweep-speed-dict", lambda r, s: ms.sweep(CASE, {100.0: 1}), "speed="),
    ("sweep-speed-nested", lambda r, s: ms.sweep(CASE, [[100.0]]), "speed=[100.0]"),
    ("sweep-ratio-bool", lambda r, s: ms.sweep(CASE, speed_ratio=[True]), "speed_ratio=True"),
    ("sweep-ratio-bool-array", lambda r, s: ms.sweep(CASE, speed_ratio=np.array([True])),
     "speed_ratio=True"),
    ("sweep-ratio-zero", lambda r, s: ms.sweep(CASE, speed_ratio=[0.3, 0.0]),
     "speed_ratio=0.0"),
    ("sweep-neither", lambda r, s: ms.sweep(CASE), "exactly one of speed"),
    ("sweep-workers-zero", lambda r, s: ms.sweep(CASE, [100.0], workers=0), "workers=0"),
    ("sweep-workers-float", lambda r, s: ms.sweep(CASE, [100.0], workers=1.5), "workers=1.5"),
    ("sweep-workers-str", lambda r, s: ms.sweep(CASE, [100.0], workers="2"), "workers='2'"),
    ("sweep-workers-bool", lambda r, s: ms.sweep(CASE, [100.0], workers=True), "workers=True"),
    ("sweep-coupling-int", lambda r, s: ms.sweep(CASE, [100.0], coupling=3), "coupling=3"),
    ("sweep-scheduler", lambda r, s: ms.sweep(CASE, [100.0], scheduler="threads"),
     "scheduler='threads'"),
    ("sweep-progress-int", lambda r, s: ms.sweep(CASE, [100.0], progress=1), "progress=1"),
    ("sweep-checkpoint-int", lambda r, s: ms.sweep(CASE, [100.0], checkpoint=3),
     "checkpoint=3"),
    ("sweep-metrics-not-callable", lambda r, s: ms.sweep(CASE, [100.0], metrics="max"),
     "metrics='max'"),
    ("sweep-metrics-lambda-workers", lambda r, s: ms.sweep(
        CASE, [100.0, 120.0], workers=2, metrics=lambda res: {"v": res.speed}),
     "<lambda>> is not allowed: expected a module-level function when workers > 1"),
    # --- presets
    ("presets-get-unknown", lambda r, s: ms.presets.get("caichen"), "preset='caichen'"),
    ("presets-get-not-str", lambda r, s: ms.presets.get(3), "preset=3"),
    ("presets-get-typo", lambda r, s: ms.presets.get("cai-chen", n_mode=2),
     "n_mode=<unknown keyword> is not allowed: expected a keyword of cai-chen"),
    ("presets-get-corrected-twice", lambda r, s: ms.presets.get("cai-chen-corrected",
                                                                corrected=False),
     "corrected=<unknown keyword>"),
    ("presets-get-modes-str", lambda r, s: ms.presets.get("cai-chen", n_modes="2"),
     "n_modes='2'"),
    ("presets-damping-str", lambda r, s: ms.presets.cai_chen(damping_ratio="0.03"),
     "damping_ratio='0.03'"),
    ("presets-corrected-str", lambda r, s: ms.presets.cai_chen(corrected="yes"),
     "corrected='yes'"),
    ("presets-solver-str", lambda r, s: ms.presets.cai_chen(solver="x"), "solver='x'"),
    ("presets-corrected-typo", lambda r, s: ms.presets.cai_chen_corrected(n_mode=2),
     "n_mode=<unknown keyword>"),
    # --- results
    ("result-comfort-duration-str", lambda r, s: r.comfort(duration="20"), "duration='20'"),
    ("result-comfort-duration-nan", lambda r, s: r.comfort(duration=math.nan),
     "duration=nan"),
    ("result-comfort-criteria-str", lambda r, s: r.comfort(criteria="iso2631"),
     "criteria='iso2631' is not allowed: expected None or a list"),
    ("result-comfort-criteria-item", lambda r, s: r.comfort(criteria=[3]), "criteria[0]=3"),
    ("result-periodic-duration-neg", lambda r, s: r.periodic_car_acceleration(-1.0),
     "duration=-1.0"),
    ("result-deflection-str", lambda r, s: r.deflection("0.5"), "xi='0.5'"),
    ("result-plot-kind", lambda r, s: r.plot("bogus"), "kind='bogus'"),
    ("sweep-metric-unknown", lambda r, s: s.metric("deflection_rato"),
     "did you mean 'deflection_ratio'?"),
    ("sweep-metric-list", lambda r, s: s.metric(["deflection_ratio"]), "metric=["),
    ("sweep-metric-xi-str", lambda r, s: s.metric("deflection_ratio", xi="0.5"), "xi='0.5'"),
    ("sweep-metric-xi-absent", lambda r, s: s.metric("deflection_ratio", xi=0.7), "xi=0.7"),
    ("sweep-at-index", lambda r, s: s.at(5), "index=5"),
    ("sweep-peak-int", lambda r, s: s.peak(3), "metric=3"),
]


def test_table_is_large_enough():
    assert len(BAD) >= 35
    assert len({b[0] for b in BAD}) == len(BAD)


@pytest.mark.parametrize("call, fragment", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input(call, fragment, result, sweep_result):
    t0 = time.perf_counter()
    with pytest.raises(ms.ParameterError) as info:
        call(result, sweep_result)
    assert time.perf_counter() - t0 < 5.0  # refused before anything long runs
    err = info.value
    message = str(err)
    assert fragment in message
    assert message.startswith(f"{err.name}=")  # names the parameter first
    assert "is not allowed: expected " in message
    assert pickle.loads(pickle.dumps(err)).args == err.args  # reaches the parent of a worker


def test_lambda_with_workers_starts_no_pool():
    runner_module._shutdown_pool()
    with pytest.raises(ms.ParameterError, match="metrics="):
        ms.sweep(CASE, [100.0, 120.0], workers=2, metrics=lambda res: {})
    assert "executor" not in runner_module._POOL


# numpy scalars, integral floats and arrays are numbers; these are accepted as before
def test_numpy_scalars_are_numbers():
    v = vehicle(car_body_mass=np.float32(45700.0), magnet_mass=np.float64(1016.0),
                n_cars=np.int64(2), pitch=np.bool_(False))
    assert v.n_cars == 2 and type(v.n_cars) is int
    w = two_magnets(np.array([5.0, 20.0], dtype=np.float32))
    assert w.magnet_positions == (5.0, 20.0)
    assert all(type(p) is float for p in w.magnet_positions)
    assert vehicle(n_cars=2.0).n_cars == 2


def test_numbers_unchanged_by_the_checks(result):
    # a numpy speed, an integer speed and a float give the same run
    for speed in (np.float64(100.0), 100):
        again = ms.simulate(CASE, speed, coupling="uncoupled")
        assert again.speed == result.speed
        np.testing.assert_array_equal(again.max_deflection, result.max_deflection)


def test_sweep_speed_forms(sweep_result):
    a = ms.sweep(CASE, np.array([100.0, 120.0], dtype=np.float32), coupling="uncoupled")
    b = ms.sweep(CASE, (100, 120.0), coupling="uncoupled")
    assert a == sweep_result and b == sweep_result
    assert ms.sweep(CASE, 100.0, coupling="uncoupled").n_speed == 1  # one number: one speed


def test_module_level_metrics_pass_the_check():
    sweep_module._check_metrics(_module_metrics, 2, "processes")
    sweep_module._check_metrics(lambda r: {}, 1, "processes")  # serial: no pickling


def test_criteria_list_and_distinct_positions_accepted(result):
    out = result.comfort(duration=0.0, criteria=("iso2631",))
    assert len(out) == 1
    assert two_magnets([5.0, 20.0]).magnet_positions == (5.0, 20.0)
    assert ms.presets.get("cai-chen-corrected", n_modes=2).name == "cai-chen-corrected"
