"""The Python API: errors at the boundary, result contents, module boundaries."""

import subprocess
import sys

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.solver import System, choose_step, run_steady, slots_needed


@pytest.mark.parametrize("make,fragment", [
    (lambda: ms.presets.cai_chen().with_vehicle(car_body_mass=-1.0), "car_body_mass=-1.0"),
    (lambda: ms.presets.cai_chen().with_vehicle(magnet_mass=0.0), "magnet_mass=0.0"),
    (lambda: ms.presets.cai_chen().with_vehicle(primary_stiffness=float("nan")),
     "primary_stiffness=nan"),
    (lambda: ms.presets.cai_chen().with_guideway(span_length=0.0), "span_length=0.0"),
    (lambda: ms.presets.cai_chen().with_guideway(n_modes=0), "n_modes=0"),
    (lambda: ms.presets.cai_chen().with_guideway(span_type="triple"), "span_type='triple'"),
    (lambda: ms.presets.cai_chen().with_vehicle(n_magnets=2, magnet_positions=(1.0, 30.0)),
     "magnet_positions"),
    (lambda: ms.presets.get("cai-chenn"), "did you mean 'cai-chen'"),
    (lambda: ms.simulate(ms.presets.cai_chen(), speed=0.0), "speed=0.0"),
    (lambda: ms.simulate(ms.presets.cai_chen(), speed=10.0, speed_ratio=0.1), "exactly one"),
    (lambda: ms.simulate(ms.presets.cai_chen(), speed=10.0, coupling="loose"), "coupling"),
    (lambda: ms.simulate(ms.presets.cai_chen(), speed=100.0, dt=0.01), "stability"),
])
def test_bad_input_raises_parameter_error(make, fragment):
    with pytest.raises(ms.ParameterError) as exc:
        make()
    assert isinstance(exc.value, ValueError)
    assert fragment in str(exc.value)
    assert "\n" not in str(exc.value)


def test_summary_has_the_documented_keys_and_no_nan():
    res = ms.simulate(ms.presets.cai_chen(n_cars=2, n_magnets=2, guideway="two-span",
                                          n_modes=4), speed=100.0)
    s = res.summary()
    for key in ("speed", "speed_ratio", "critical_speed", "static_deflection",
                "max_deflection_ratio", "max_car_acceleration", "car_acceleration_peak_to_peak",
                "max_magnet_acceleration", "units_simulated", "steady_state", "dt", "coupling"):
        assert key in s
    assert set(s["max_deflection_ratio"]) == {0.5, 1.5}  # xi as floats; "0.5" in JSON
    assert len(s["car_acceleration_peak_to_peak"]) == 2
    for arr in (res.displacement, res.acceleration, res.unit_modal, res.magnet_force):
        assert np.all(np.isfinite(arr))
    assert res.displacement.shape == (2 + 4, res.time.size)  # time is the last axis
    assert res.speed_ratio == pytest.approx(100.0 / res.critical_speed)


#: every key of Result.summary() (= `maglevsim run --json`) before the vocabulary became one
JSON_KEYS_BEFORE = {
    "speed", "speed_ratio", "critical_speed", "crossing_frequency", "static_deflection",
    "max_deflection", "max_deflection_ratio", "max_car_accel", "max_car_accel_g",
    "car_accel_peak_to_peak", "max_magnet_accel", "max_magnet_accel_g", "units_simulated",
    "steady_state", "dt", "dt_criterion", "coupling", "n_cars", "n_magnets", "guideway",
    "n_modes", "extrapolations", "rhs_evals", "passes_max", "passes_mean"}


def test_json_keys_are_only_ever_added():
    import json

    res = ms.simulate(ms.presets.cai_chen(n_modes=3, guideway="two-span"), speed=100.0,
                      coupling="uncoupled")
    doc = json.loads(json.dumps(res.summary()))
    assert JSON_KEYS_BEFORE <= set(doc)
    assert set(doc["max_deflection_ratio"]) == {"0.5", "1.5"}  # as before: f"{xi:g}"
    from maglevsim.runs import schema

    for old, new in schema.JSON_ALIASES.items():
        assert doc[old] == doc[new]
    assert doc["message"] == res.solver.message


def test_peak_includes_free_vibration_after_exit():
    # at alpha = 1 the undamped single-span maximum occurs after the load has left
    case = ms.presets.cai_chen(damping_ratio=0.0, n_modes=6)
    res = ms.simulate(case, speed_ratio=1.0, coupling="uncoupled")
    w = np.abs(res.deflection(0.5)[0])
    n_pass = res.time.size
    assert w[n_pass:].max() > w[:n_pass].max()
    assert res.max_deflection[0] == pytest.approx(w.max(), rel=1e-6)


def test_divergence_is_detected():
    case = ms.presets.cai_chen(n_modes=2)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, 100.0)
    # negative modal damping: exponential growth, overflow in < 1 s
    system.guideway_model.nc2[:] = 3000.0
    with pytest.raises(ms.SimulationDiverged, match="diverged"):
        run_steady(system, 100.0, "coupled", step, case.solver, np.array([0.5]))


def test_solver_does_not_import_plotting_or_cli():
    # lazy packages: importing them imports none of their heavy parts either (numba on the
    # first run, scipy where used); what a run imports is checked below
    code = ("import sys, maglevsim.solver, maglevsim; "
            "bad = [m for m in ('matplotlib', 'maglevsim.plotting', 'maglevsim.cli', "
            "'maglevsim.config.case', 'click', 'pydantic', 'numba', 'scipy', 'xarray') "
            "if m in sys.modules]; "
            "print(','.join(bad)); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_a_run_does_not_import_plotting_config_or_xarray():
    code = ("import sys, maglevsim as ms; "
            "ms.simulate(ms.presets.cai_chen(n_modes=2), speed=100.0, coupling='uncoupled'); "
            "bad = [m for m in ('matplotlib', 'maglevsim.plotting', 'maglevsim.cli', "
            "'maglevsim.config.case', 'click', 'pydantic', 'xarray', 'scipy.signal', "
            "'scipy.optimize') if m in sys.modules]; "
            "print(','.join(bad)); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_result_plot_writes_a_figure(tmp_path):
    res = ms.simulate(ms.presets.cai_chen(n_modes=3), speed=100.0)
    for kind in ("midspan_deflection", "car_acceleration", "magnet_acceleration"):
        ax = res.plot(kind)
        path = tmp_path / f"{kind}.png"
        ax.figure.savefig(path)
        assert path.stat().st_size > 1000
    # the plotted midspan line is the result's deflection history (in mm)
    ax = res.plot("midspan_deflection")
    np.testing.assert_allclose(ax.lines[0].get_ydata(), res.deflection(0.5)[0] * 1e3)
