"""Bounded work: bad inputs refused before the run, naming the parameter that drives the cost;
the estimates against what a run allocates; recording that grows with what is kept.

One table of bad inputs (issue 8, section 1), each run through the Python API and, where the
value can be written there, a case file (:func:`maglevsim.config.case.load_case`) and the CLI
(in-process, exit code 2, one ``error:`` line).
"""

from __future__ import annotations

import re
import time
import tracemalloc
import warnings

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.config.case import case_to_toml, load_case
from maglevsim.errors import BudgetExceeded, ParameterError
from maglevsim.model.params import PLAUSIBLE
from maglevsim.runs.steady import LagWarning
from maglevsim.solver import System, budget, choose_step, get_scheme, slots_needed

BASE = ms.presets.cai_chen


def _case(**changes):
    """cai_chen() with vehicle / guideway fields changed."""
    case = BASE(n_cars=changes.pop("n_cars", 1))
    veh = {k: v for k, v in changes.items() if hasattr(case.vehicle, k)}
    gw = {k: v for k, v in changes.items() if k not in veh}
    return case.with_vehicle(**veh).with_guideway(**gw) if veh or gw else case


# id, case builder, simulate kwargs, expected exception, fragment of the message
API_BAD = [
    ("EI 1000x too small", lambda: _case(bending_stiffness=7.16e6), {"speed": 200.0},
     BudgetExceeded, "bending_stiffness=7160000.0 is not allowed: expected a run within "
     "max_steps"),
    ("speed 1e9", BASE, {"speed": 1e9}, ParameterError,
     "speed=1000000000.0 is not allowed: expected a plausible value >= 0.1 and <= 1000"),
    ("speed 1e-6", BASE, {"speed": 1e-6}, ParameterError, "speed=1e-06 is not allowed"),
    ("speed_ratio 1e6", BASE, {"speed_ratio": 1e6}, ParameterError,
     "speed_ratio=1000000.0 is not allowed: expected a ratio giving a plausible speed"),
    ("dt 1e-12", BASE, {"speed": 100.0, "dt": 1e-12}, BudgetExceeded,
     "dt=1e-12 is not allowed: expected a run within max_steps"),
    ("cars x magnets 1000 x 1000", lambda: BASE(n_cars=1000, n_magnets=1000),
     {"speed": 100.0}, BudgetExceeded, "max_units=100 is not allowed: expected >= 1001"),
    ("cars x magnets, set-up memory",
     lambda: BASE(n_cars=1000, n_magnets=1000).with_solver(max_units=5000), {"speed": 100.0},
     BudgetExceeded, "n_magnets=1000 is not allowed: expected a smaller model"),
    ("undamped guideway above v_c", lambda: _case(damping_ratio=0.0), {"speed": 300.0},
     BudgetExceeded, "damping_ratio=0.0 is not allowed"),
    ("intercar_damping 1e158", lambda: _case(n_cars=2, intercar_damping=1e158),
     {"speed": 100.0}, BudgetExceeded, "intercar_damping=1e+158 is not allowed"),
    ("200-car train, max_units", lambda: BASE(n_cars=200), {"speed": 100.0}, BudgetExceeded,
     "max_units=100 is not allowed: expected >= 200 for this train"),
    ("step budget, max_units", lambda: BASE().with_solver(max_units=100000, max_steps=10**6),
     {"speed": 100.0}, BudgetExceeded, "max_units=100000 is not allowed: expected at most"),
    ("memory budget", lambda: BASE(n_modes=40).with_solver(max_memory=1e6), {"speed": 100.0},
     BudgetExceeded, "n_modes=40 is not allowed: expected a run within max_memory"),
    ("memory budget with keep_history",
     lambda: BASE(n_cars=3, n_magnets=4).with_solver(keep_history=True, max_units=2000,
                                                    max_memory=1e8), {"speed": 100.0},
     BudgetExceeded, "keep_history keeps every unit"),
]

# field, value, fragment: plausibility refused by the model classes and the case files alike
FIELD_BAD = [
    ("magnet_mass", 1e-9, "magnet_mass=1e-09 is not allowed: expected a plausible value "
     ">= 0.001"),
    ("car_body_mass", 1e250, "car_body_mass=1e+250 is not allowed: expected a plausible value "
     "<= 1e+07"),
    ("magnet_mass", 1e9, "magnet_mass=1000000000.0 is not allowed"),
]


@pytest.mark.parametrize("label, make, kwargs, exc, fragment", API_BAD,
                         ids=[r[0] for r in API_BAD])
def test_api_refuses_before_running(label, make, kwargs, exc, fragment):
    case = make()
    t = time.perf_counter()
    with pytest.raises(exc) as info:
        ms.simulate(case, **kwargs)
    assert fragment in str(info.value), str(info.value)
    assert "\n" not in str(info.value)
    assert time.perf_counter() - t < 5.0  # refused before any integration


@pytest.mark.parametrize("field, value, fragment", FIELD_BAD)
def test_api_refuses_implausible_fields(field, value, fragment):
    with pytest.raises(ParameterError, match=re.escape(fragment)):
        BASE().with_vehicle(**{field: value})


def _case_file(tmp_path, case, **replace) -> str:
    text = case_to_toml(case)
    for key, value in replace.items():
        text, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
        assert n == 1, key
    path = tmp_path / "case.toml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("field, value, fragment", FIELD_BAD)
def test_case_file_refuses_implausible_fields(tmp_path, field, value, fragment):
    path = _case_file(tmp_path, BASE(), **{field: repr(value)})
    with pytest.raises(ParameterError) as info:
        load_case(path)
    assert f"vehicle.{fragment}" in str(info.value)


def _cli(args):
    return CliRunner().invoke(cli, [str(a) for a in args])


# CLI arguments (a case file where marked), fragment of the one error line
CLI_BAD = [
    (["--speed", "1e9"], "--speed=1000000000.0 is not allowed: expected a plausible value"),
    (["--speed", "1e-6"], "--speed=1e-06 is not allowed"),
    (["--speed-ratio", "1e6"], "--speed-ratio=1000000.0 is not allowed"),
    (["--speed", "100", "--dt", "1e-12"], "--dt=1e-12 is not allowed: expected a run within"),
    (["--cars", "1000", "--magnets", "1000", "--speed", "100"], "max_units=100 is not allowed"),
    (["--cars", "200", "--speed", "100"], "expected >= 200 for this train"),
    (["--speed", "100", "--max-steps", "1000"], "is not allowed: expected a run within "
     "max_steps = 1e+03"),
    (["--speed", "100", "--max-memory", "1e5"], "expected a run within max_memory"),
    (["--speed", "100", "--max-memory", "0"], "--max-memory=0.0 is not allowed"),
    # issue 9's bug: an undamped guideway above v_c (4.5e9 steps per unit), named at the CLI
    (["--damping-ratio", "0", "--speed", "300"],
     "--damping-ratio=0.0 is not allowed: expected a run within max_steps"),
    ({"bending_stiffness": "7.16e6"}, "bending_stiffness=7160000.0 is not allowed"),
    ({"magnet_mass": "1e-9"}, "vehicle.magnet_mass=1e-09 is not allowed"),
    ({"car_body_mass": "1e250"}, "vehicle.car_body_mass=1e+250 is not allowed"),
]


@pytest.mark.parametrize("args, fragment", CLI_BAD, ids=[str(a[0]) for a in CLI_BAD])
def test_cli_refuses_with_one_line(tmp_path, args, fragment):
    if isinstance(args, dict):
        args = [_case_file(tmp_path, BASE(), **args), "--speed", "200"]
    else:
        args = ["--preset", "cai-chen", "--cars", "1", "--magnets", "1", *args]
    res = _cli(["run", *args])
    assert res.exit_code == 2, (res.exit_code, res.output, res.exception)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert fragment in lines[0], lines[0]


def test_plausibility_table_gives_a_reason_for_every_bound():
    for name, rng in PLAUSIBLE.items():
        assert rng.reason and rng.units, name
        assert rng.lo is not None or rng.hi is not None, name


def test_max_units_refusal_names_the_values():
    with pytest.raises(BudgetExceeded) as info:
        ms.simulate(BASE(n_cars=200), speed=100.0)
    msg = str(info.value)
    assert "D = 4975 m" in msg and "L_u = 25 m" in msg and "200 units" in msg


# ------------------------------------------------------------------ estimates vs the run
#: a run's traced peak lies within [1/FACTOR, 1] x the estimate (the estimate bounds it from
#: above by at most this factor); measured 1.3-2.5 on these cases
FACTOR = 3.0

ESTIMATED = [
    ("2x8", lambda: BASE(n_cars=2, n_magnets=8), 100.0),
    ("3x4 keep_history", lambda: BASE(n_cars=3, n_magnets=4).with_solver(keep_history=True,
                                                                         max_units=30), 100.0),
    ("1x1 20 modes", lambda: BASE(n_modes=20), 60.0),
    ("1x1 undamped", lambda: BASE(damping_ratio=0.0), 100.0),
]


@pytest.mark.parametrize("label, make, speed", ESTIMATED, ids=[e[0] for e in ESTIMATED])
def test_estimate_bounds_the_run(label, make, speed):
    case = make()
    ms.simulate(case, speed=speed)  # compiled, caches warm
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, speed)
    est = budget.estimate(case, step, speed)
    tracemalloc.start()
    try:
        res = ms.simulate(case, speed=speed)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert est.steps_per_unit == res.steps_per_unit
    assert res.steps == res.units_simulated * res.steps_per_unit <= est.total_steps
    assert est.peak_bytes >= peak, (est.peak_bytes, peak)
    assert est.peak_bytes <= FACTOR * peak, (est.peak_bytes, peak, est.parts)


def test_memory_does_not_grow_with_units():
    """Without keep_history the traced peak of 40 units is that of 12 (no per-unit growth)."""
    case = BASE(n_cars=2, n_magnets=2).with_solver(accelerate=False, steady_tol=1e-300)
    peaks = []
    for units in (12, 40):
        c = case.with_solver(max_units=units)
        ms.simulate(c, speed=100.0)
        tracemalloc.start()
        try:
            ms.simulate(c, speed=100.0)
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
    assert peaks[1] < 1.2 * peaks[0], peaks


def test_record_every_keeps_every_kth_step_of_the_same_run():
    case = BASE(n_cars=2, n_magnets=2)
    full = ms.simulate(case, speed=100.0)
    dec = ms.simulate(case.with_solver(record_every=7), speed=100.0)
    assert np.array_equal(dec.max_deflection, full.max_deflection)
    assert dec.units_simulated == full.units_simulated
    idx = np.searchsorted(full.time, dec.time)
    assert np.array_equal(full.time[idx], dec.time)
    assert np.all(np.diff(idx) == 7)
    assert np.array_equal(full.displacement[:, idx], dec.displacement)
    assert np.array_equal(full.magnet_force[:, idx], dec.magnet_force)
    uidx = np.searchsorted(full.unit_time, dec.unit_time)
    assert np.array_equal(full.unit_time[uidx], dec.unit_time)
    assert np.array_equal(full.unit_modal[:, uidx], dec.unit_modal)


# ------------------------------------------------------------------ staggered near its limit
def test_staggered_with_a_very_stiff_primary_warns():
    case = ms.presets.cai_chen_corrected().with_vehicle(primary_stiffness=1e12)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, 100.0, dt=0.9 * choose_step(system, 100.0).stability_limit)
    msg = budget.lag_warning(case, step, get_scheme("staggered"))
    assert msg is not None and "'iterated'" in msg and "primary_stiffness" in msg
    assert budget.lag_warning(case, step, get_scheme("coupled")) is None
    assert budget.lag_warning(case, step, get_scheme("iterated")) is None
    with pytest.warns(LagWarning, match="one-step lag"):
        ms.simulate(case.with_solver(max_units=3), speed=100.0, coupling="staggered",
                    dt=step.dt)


def test_paper_cases_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", LagWarning)
        for case in (BASE(n_modes=3), ms.presets.cai_chen_corrected(n_modes=3)):
            ms.simulate(case, speed_ratio=0.3, coupling="staggered")
