"""Results that get out: ``run --out`` files, figure formats, DataFrames, reprs, overlays.

Runs use 1 car x 2 magnets (or 2 cars x 1 magnet), 3 modes, uncoupled: well under a second
each once the kernels are compiled.
"""

import csv
import importlib
import io as stdio
import json
import struct

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim import io
from maglevsim.batch.sweep import sweep
from maglevsim.cli import cli
from maglevsim.cli import run as cli_run
from maglevsim.config.case import default_case_path, load_case

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SMALL = ["--preset", "cai-chen", "--cars", "1", "--magnets", "2", "--modes", "3",
         "--coupling", "uncoupled", "--speed-ratio", "0.3"]


def invoke(args):
    result = CliRunner().invoke(cli, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


@pytest.fixture(scope="module")
def result():
    return ms.simulate(ms.presets.cai_chen(1, 2, n_modes=3), speed_ratio=0.3,
                       coupling="uncoupled", stability=True)  # as `run` (on by default)


@pytest.fixture(scope="module")
def swept():
    return sweep(ms.presets.cai_chen(2, 1, n_modes=3), speed_ratio=[0.4, 0.2, 0.3],
                 coupling="uncoupled")


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "res"
    res = invoke(["run", *SMALL, "--json", "--out", out])
    assert res.exit_code == 0, res.stderr
    return out


# ---------------------------------------------------------------------------------- run --out
def test_run_out_writes_result_nc_equal_to_the_run(out_dir, result):
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == ["car_acceleration.png", "case.toml", "histories.csv",
                     "midspan_deflection.png", "result.nc", "summary.json"]
    loaded = io.load(out_dir / "result.nc")
    assert loaded == result  # the same file io.save writes, every field exact
    assert json.loads((out_dir / "summary.json").read_text())["n_magnets"] == 2


def test_histories_csv_header_and_exact_values(out_dir, result):
    rows = list(csv.reader(stdio.StringIO((out_dir / "histories.csv").read_text())))
    header, body = rows[0], rows[1:]
    assert header == ["time_s", "w_xi0.5_m", "car1_acc_m_s2", "magnet1.1_acc_m_s2",
                      "magnet1.2_acc_m_s2"]
    t = np.union1d(result.time, result.unit_time)
    assert len(body) == t.size
    assert np.array_equal([float(r[0]) for r in body], t)
    # the passage has every column; the free vibration only the deflection
    n = result.time.size
    assert result.unit_time.size > n and np.array_equal(result.unit_time[:n], result.time)
    acc = np.array([[float(v) for v in r[2:]] for r in body[:n]])
    assert np.array_equal(acc[:, 0], result.car_acceleration[0])
    assert np.array_equal(acc[:, 1:].T, result.magnet_acceleration)
    w = np.array([float(r[1]) for r in body])
    assert np.array_equal(w, result.deflection(0.5)[0])
    assert all(r[2:] == ["", "", ""] for r in body[n:])


def test_histories_csv_with_the_whole_history():
    case = ms.presets.cai_chen(1, 1, n_modes=3).with_solver(keep_history=True)
    res = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")
    rows = cli_run.histories_csv(res).splitlines()
    t = np.union1d(res.time, res.unit_time)
    assert len(rows) == 1 + t.size
    first = rows[1].split(",")
    assert first[1] == "" and first[2] != ""  # before the reported unit: no deflection


def test_plot_works_on_a_cli_made_file(out_dir, tmp_path):
    for kind in ("midspan_deflection", "car_acceleration", "magnet_acceleration"):
        res = invoke(["plot", out_dir / "result.nc", "--kind", kind, "--out",
                      tmp_path / f"{kind}.png"])
        assert res.exit_code == 0, res.stderr
        assert (tmp_path / f"{kind}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------------- formats
def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_plot_writes_the_format_of_the_suffix(out_dir, tmp_path):
    nc = out_dir / "result.nc"
    for suffix in ("png", "pdf", "svg", "PDF"):
        res = invoke(["plot", nc, "--out", tmp_path / f"x.{suffix}"])
        assert res.exit_code == 0, res.stderr
    pdf = (tmp_path / "x.pdf").read_bytes()
    assert pdf[:5] == b"%PDF-"
    assert b"/Type3" not in pdf and b"/FontFile2" in pdf  # TrueType fonts embedded
    assert (tmp_path / "x.PDF").read_bytes()[:5] == b"%PDF-"
    svg = (tmp_path / "x.svg").read_text()
    assert "<svg" in svg[:1000]
    assert _png_size(tmp_path / "x.png")[0] > 0


def test_plot_dpi(out_dir, tmp_path):
    nc = out_dir / "result.nc"
    assert invoke(["plot", nc, "--out", tmp_path / "a.png", "--dpi", "50"]).exit_code == 0
    assert invoke(["plot", nc, "--out", tmp_path / "b.png", "--dpi", "100"]).exit_code == 0
    (wa, ha), (wb, hb) = _png_size(tmp_path / "a.png"), _png_size(tmp_path / "b.png")
    assert (wb, hb) == (2 * wa, 2 * ha)
    res = invoke(["plot", nc, "--out", tmp_path / "c.png", "--dpi", "0"])
    assert res.exit_code == 2 and "--dpi" in res.stderr


@pytest.mark.parametrize("name", ["x.jpg", "x", "x.png.txt"])
def test_unknown_figure_suffix_is_one_line(out_dir, tmp_path, name):
    res = invoke(["plot", out_dir / "result.nc", "--out", tmp_path / name])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --out=")
    assert ".png, .pdf, .svg" in lines[0]
    assert not (tmp_path / name).exists()


# ---------------------------------------------------------------------------------- pandas
def test_result_to_dataframe(result):
    df = result.to_dataframe()
    assert df.index.name == "time" and np.array_equal(df.index.to_numpy(), result.time)
    labels = result.dof_labels
    assert list(df.columns[:3]) == [f"{labels[0]}_{q}" for q in
                                    ("displacement", "velocity", "acceleration")]
    for i, lab in enumerate(labels):
        assert np.array_equal(df[f"{lab}_displacement"].to_numpy(), result.displacement[i])
        assert np.array_equal(df[f"{lab}_velocity"].to_numpy(), result.velocity[i])
        assert np.array_equal(df[f"{lab}_acceleration"].to_numpy(), result.acceleration[i])
    assert np.array_equal(df["magnet1.2_force"].to_numpy(), result.magnet_force[1])
    assert np.array_equal(df["magnet1.1_guideway_input"].to_numpy(), result.guideway_input[0])
    units = df.attrs["units"]
    assert set(units) == {"time", *df.columns}
    assert (units["time"], units["car1_acceleration"], units["magnet1.1_force"],
            units["magnet1.1_velocity"]) == ("s", "m/s^2", "N", "m/s")
    dfw = result.to_dataframe("deflection")
    assert dfw.index.name == "unit_time" and list(dfw.columns) == ["w_xi0.5"]
    assert np.array_equal(dfw["w_xi0.5"].to_numpy(), result.deflection(0.5)[0])
    assert dfw.attrs["units"] == {"unit_time": "s", "w_xi0.5": "m"}
    with pytest.raises(ms.ParameterError, match="which='bogus'"):
        result.to_dataframe("bogus")


def test_result_to_dataframe_pitch_units():
    case = ms.presets.cai_chen(1, 2, n_modes=3, pitch=True)
    res = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")
    units = res.to_dataframe().attrs["units"]
    assert (units["pitch1_displacement"], units["pitch1_acceleration"]) == ("rad", "rad/s^2")


def test_sweep_to_dataframe(swept):
    df = swept.to_dataframe()
    assert len(df) == 3 and df.index.name == "speed"
    assert np.array_equal(df.index.to_numpy(), swept.speed)  # the order of the sweep
    assert np.array_equal(df["speed_ratio"].to_numpy(), swept.speed_ratio)
    assert np.array_equal(df["max_deflection_xi0.5"].to_numpy(), swept.max_deflection[:, 0])
    assert np.array_equal(df["max_deflection_ratio_xi0.5"].to_numpy(),
                          swept.max_deflection_ratio[:, 0])
    for k in range(2):
        assert np.array_equal(df[f"a_w_car{k + 1}"].to_numpy(), swept.a_w[:, k])
        assert np.array_equal(df[f"sperling_wz_car{k + 1}"].to_numpy(), swept.sperling_wz[:, k])
        assert np.array_equal(df[f"car_acceleration_peak_to_peak_car{k + 1}"].to_numpy(),
                              swept.car_acceleration_peak_to_peak[:, k])
    for name in ("max_car_acceleration", "max_magnet_acceleration", "units_simulated",
                 "steady_state", "dt", "max_car_acceleration_car_idx"):
        assert np.array_equal(df[name].to_numpy(), swept.data[name])
    assert list(df["dt_criterion"]) == list(swept.dt_criterion)
    units = df.attrs["units"]
    assert set(units) == {"speed", *df.columns}
    assert (units["speed"], units["a_w_car1"], units["max_deflection_xi0.5"],
            units["max_deflection_ratio_xi0.5"]) == ("m/s", "m/s^2", "m", "1")


# ---------------------------------------------------------------------------------- reprs
def test_reprs_are_short(result, swept):
    text = repr(result)
    assert len(text) < 1000 and text.count("\n") <= 10
    for part in ("Result", "1 car x 2 magnets", "uncoupled", "v/v_c = 0.3", "xi = 0.5",
                 "steady state"):
        assert part in text
    text = repr(swept)
    assert len(text) < 1000 and text.count("\n") <= 10
    for part in ("SweepResult", "2 cars x 1 magnet", "3:", "steady state: 3 of 3"):
        assert part in text
    text = repr(result.solver)
    assert len(text) < 1000 and "SolverInfo" in text and str(result.steps) in text
    for obj in (result, swept, result.solver):
        html = obj._repr_html_()
        assert html.count("<table>") == 1 and len(html) < 3000 and "<tr>" in html


# ---------------------------------------------------------------------------------- overlays
def _legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_two_runs_overlay_on_one_axes(result):
    other = ms.simulate(result.case, speed_ratio=0.4, coupling="uncoupled")
    ax = result.plot(label="v/v_c = 0.3")
    assert other.plot(ax=ax, label="v/v_c = 0.4", color="k", linestyle="--") is ax
    fig = ax.figure
    data = [ln for ln in ax.lines if not ln.get_label().startswith("rear")]
    assert len(data) == 2 and data[1].get_color() == "k" and data[1].get_linestyle() == "--"
    assert _legend_texts(ax) == ["v/v_c = 0.3", "rear magnet leaves", "v/v_c = 0.4"]
    assert len(fig.axes) == 1 and len(fig.legends) == 0
    plt.close(fig)
    ax = result.plot("car_acceleration", label="A")
    other.plot("car_acceleration", ax=ax, label="B")
    assert _legend_texts(ax) == ["A", "B"] and len(ax.lines) == 2
    plt.close(ax.figure)


def test_two_sweeps_overlay_on_one_axes(swept):
    ax = swept.plot(label="A")
    swept.plot(ax=ax, label="B", color="k")
    assert len(ax.lines) == 2 and _legend_texts(ax) == ["A", "B"]
    assert len(ax.figure.axes) == 1 and len(ax.child_axes) == 1  # one top speed axis
    plt.close(ax.figure)
    ax = swept.plot("comfort", label="A")
    swept.plot("comfort", ax=ax, label="B")
    assert len(ax.figure.axes) == 2  # the axes and one right axis (Sperling Wz)
    assert len(ax.child_axes) == 1
    assert _legend_texts(ax) == ["A, a_w, car 1", "A, a_w, car 2", "B, a_w, car 1",
                                 "B, a_w, car 2"]
    plt.close(ax.figure)


def test_sweeps_of_different_critical_speed_drop_the_top_axis(swept):
    other = sweep(ms.presets.cai_chen(2, 1, n_modes=3).with_guideway(span_length=20.0),
                  speed_ratio=[0.3], coupling="uncoupled")
    ax = swept.plot(label="L = 25 m")
    other.plot(ax=ax, label="L = 20 m")
    assert len(ax.child_axes) == 0
    plt.close(ax.figure)


# ---------------------------------------------------------------------------------- default
def test_preset_alone_is_the_default_vehicle(monkeypatch):
    cases = []

    def capture(case, **kwargs):
        cases.append(case)
        raise ms.SimulationDiverged("stop")

    import importlib

    # the command imports simulate when it runs: replace it where it is defined
    monkeypatch.setattr(importlib.import_module("maglevsim.runs.steady"), "simulate", capture)
    invoke(["run"])
    invoke(["run", "--preset", "cai-chen-corrected", "--speed", "100"])
    invoke(["run", "--preset", "cai-chen-corrected", "--cars", "3", "--speed", "100"])
    default, preset, three = cases
    assert default.vehicle == preset.vehicle and default.guideway == preset.guideway
    assert default == load_case(default_case_path())
    shape = (default.vehicle.n_cars, default.vehicle.n_magnets)
    assert shape == cli_run.PRESET_SHAPE == (2, 8)
    assert (three.vehicle.n_cars, three.vehicle.n_magnets) == (3, 8)
    for command in ("run", "sweep"):  # one default shape, stated in every --help
        text = " ".join(invoke([command, "--help"]).stdout.split())
        assert "2 cars x 8 magnets" in text and "1 car x 1" not in text, command


def test_sweep_preset_is_the_default_vehicle(monkeypatch, tmp_path):
    """``sweep --preset cai-chen-corrected`` (the default case's preset) without
    --cars/--magnets sweeps the vehicle of ``sweep`` without a case (the shipped default
    case), as ``run`` does."""
    cases = []

    def capture(case, *args, **kwargs):
        cases.append(case)
        raise SystemExit(0)

    monkeypatch.setattr(importlib.import_module("maglevsim.batch.sweep"), "sweep", capture)
    for extra in ([], ["--preset", "cai-chen-corrected"]):
        invoke(["sweep", *extra, "--speed", "50:100:2", "--out", tmp_path / "unused.nc"])
    default, preset = cases
    assert default.vehicle == preset.vehicle and default.guideway == preset.guideway


def test_sweep_refuses_an_unknown_plot_suffix_before_running(tmp_path):
    from click.testing import CliRunner

    from maglevsim.cli import cli

    res = CliRunner().invoke(cli, ["sweep", "--preset", "cai-chen", "--modes", "2", "--speed",
                                   "50:60:2", "--out", str(tmp_path / "s.nc"), "--plot",
                                   str(tmp_path / "s.jpg")])
    assert res.exit_code == 2
    assert "--plot=" in res.output and ".png, .pdf, .svg" in res.output
    assert not (tmp_path / "s.nc").exists()  # refused before the sweep ran
