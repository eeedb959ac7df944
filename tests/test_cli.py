"""The command line: output formats, files written, and one-line errors with exit code 2.

Runs use the smallest case (1 car x 1 magnet, 3 modes, uncoupled, v/v_c >= 0.3): each takes
well under a second once the kernels are compiled.
"""

import importlib
import json
import subprocess
import sys

import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.cli import run as cli_run
from maglevsim.config.case import apply_overrides, load_case

#: the module `maglevsim run` takes simulate() from when it runs (imported there, not at the top)
sim_module = importlib.import_module("maglevsim.runs.steady")

FAST = ["--cars", "1", "--magnets", "1", "--coupling", "uncoupled", "--modes", "3"]
SUMMARY_KEYS = ("speed", "speed_ratio", "critical_speed", "static_deflection",
                "max_deflection_ratio", "max_car_accel", "car_accel_peak_to_peak",
                "max_magnet_accel", "units_simulated", "steady_state", "dt", "coupling")


def invoke(args):
    result = CliRunner().invoke(cli, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


@pytest.fixture(scope="module")
def json_run():
    # corrected: Table 1 as printed would add its plausibility warning to stderr
    res = invoke(["run", "--preset", "cai-chen-corrected", *FAST, "--speed-ratio", "0.3",
                  "--json"])
    assert res.exit_code == 0, res.stderr
    return res


def test_run_json_has_the_summary_keys(json_run):
    data = json.loads(json_run.stdout)  # exactly one JSON object, nothing else on stdout
    assert isinstance(data, dict)
    for key in SUMMARY_KEYS:
        assert key in data
    # moving-force value 1.367 at v/v_c = 0.3, zeta = 3 % (DESIGN.md section 6); the vehicle
    # is uncoupled and 3 modes are kept, so only a loose band is asserted here
    assert 1.3 < data["max_deflection_ratio"]["0.5"] < 1.45
    assert data["steady_state"] is True
    assert data["speed_ratio"] == pytest.approx(0.3, rel=1e-12)
    assert (data["coupling"], data["n_modes"], data["n_cars"]) == ("uncoupled", 3, 1)
    assert json_run.stderr == ""


def test_run_table_output():
    res = invoke(["run", "--preset", "cai-chen", *FAST, "--speed", "80"])
    assert res.exit_code == 0, res.stderr
    for text in ("speed v", "max deflection / y_m at x/L = 0.5", "max car-body acceleration",
                 "steady state", "cai-chen"):
        assert text in res.stdout


def test_demo_runs_the_default_case_at_100_m_s(monkeypatch):
    seen = {}
    real = sim_module.simulate

    def fake(case, **kwargs):
        seen["case"], seen["kwargs"] = case, kwargs
        small = apply_overrides(case, n_cars=1, n_magnets=1, n_modes=3)
        return real(small, **{**kwargs, "coupling": "uncoupled"})

    monkeypatch.setattr(sim_module, "simulate", fake)
    res = invoke(["run", "--json"])
    assert res.exit_code == 0, res.stderr
    assert seen["case"] == ms.presets.cai_chen_corrected(n_cars=2, n_magnets=8)
    assert seen["kwargs"]["speed"] == 100.0 and seen["kwargs"]["speed_ratio"] is None
    assert json.loads(res.stdout)["speed"] == 100.0


def test_case_file_with_overrides(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('preset = "cai-chen"\n[preset_options]\nn_magnets = 2\n'
                    '[guideway]\nn_modes = 5\n')
    res = invoke(["run", path, "--magnets", "1", "--modes", "3", "--coupling", "uncoupled",
                  "--speed-ratio", "0.4", "--json"])
    assert res.exit_code == 0, res.stderr
    data = json.loads(res.stdout)
    assert (data["n_magnets"], data["n_modes"]) == (1, 3)


def _png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_out_writes_summary_case_and_plots(tmp_path):
    out = tmp_path / "res" / "a"
    res = invoke(["run", "--preset", "cai-chen", *FAST, "--speed-ratio", "0.3", "--json",
                  "--out", out])
    assert res.exit_code == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads(res.stdout)
    assert load_case(out / "case.toml") == ms.presets.cai_chen(n_modes=3)
    assert _png(out / "midspan_deflection.png")
    assert _png(out / "car_acceleration.png")
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left


def test_no_plot(tmp_path):
    res = invoke(["run", "--preset", "cai-chen", *FAST, "--speed-ratio", "0.3", "--out",
                  tmp_path, "--no-plot"])
    assert res.exit_code == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "histories.csv",
                                                          "result.nc", "summary.json"]


def test_broken_plotting_only_skips_the_plots(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "maglevsim.plotting", None)  # import raises ImportError
    monkeypatch.delattr(ms, "plotting", raising=False)
    res = invoke(["run", "--preset", "cai-chen", *FAST, "--speed-ratio", "0.3", "--json",
                  "--out", tmp_path])
    assert res.exit_code == 0, res.stderr
    assert "warning: plots not written" in res.stderr
    assert (tmp_path / "summary.json").exists()
    assert not list(tmp_path.glob("*.png"))
    json.loads(res.stdout)


def test_presets_and_version():
    res = invoke(["presets"])
    assert res.exit_code == 0
    for name in ms.presets.PRESETS:
        assert name in res.stdout
    res = invoke(["--version"])
    assert res.exit_code == 0 and res.stdout.strip() == f"maglevsim {ms.__version__}"


def test_help_documents_the_demo():
    res = invoke(["run", "--help"])
    assert res.exit_code == 0
    assert "100 m/s" in res.stdout and "--speed-ratio" in res.stdout


def test_progress_callback():
    with cli_run._progress(True, 10) as callback:
        callback(1, 10, 0.5)
        callback(2, 10, 1e-6)
    with cli_run._progress(False, 10) as callback:
        assert callback is None


# ------------------------------------------------------------------------------ bad input
PRE = 'preset = "cai-chen"\n'
GOOD_TOML = PRE + '[guideway]\nn_modes = 3\n'
RUN = [*FAST, "--speed-ratio", "0.3"]

BAD = [
    # (id, case-file text or None, arguments after `run` ({case} = the file), message fragment)
    ("negative mass", PRE + '[vehicle]\ncar_body_mass = -45700.0\n', ["{case}", *RUN],
     "vehicle.car_body_mass=-45700.0 is not allowed: expected a finite number > 0 (kg)"),
    ("zero mass", PRE + '[vehicle]\nmagnet_mass = 0.0\n', ["{case}", *RUN],
     "vehicle.magnet_mass=0.0 is not allowed: expected a finite number > 0"),
    ("zero stiffness", PRE + '[vehicle]\nsecondary_stiffness = 0\n', ["{case}", *RUN],
     "vehicle.secondary_stiffness=0 is not allowed: expected a finite number > 0"),
    ("zero span", PRE + '[guideway]\nspan_length = 0.0\n', ["{case}", *RUN],
     "guideway.span_length=0.0 is not allowed: expected a finite number > 0 (m)"),
    ("nan in file", PRE + '[guideway]\nbending_stiffness = nan\n', ["{case}", *RUN],
     "guideway.bending_stiffness=nan is not allowed"),
    ("magnet outside its car",
     PRE + '[preset_options]\nn_magnets = 2\n[vehicle]\nmagnet_positions = [5.0, 26.0]\n',
     ["{case}", "--coupling", "uncoupled", "--speed-ratio", "0.3"],
     "vehicle.magnet_positions=[5.0, 26.0] is not allowed: expected positions in "
     "[0, car_length=25] m"),
    ("unknown key", PRE + '[vehicle]\ncar_body_mas = 45700.0\n', ["{case}", *RUN],
     "vehicle.car_body_mas=45700.0 is not allowed: expected a known key "
     "(did you mean 'car_body_mass'?)"),
    ("unknown table", PRE + '[vehicel]\n', ["{case}", *RUN], "(did you mean 'vehicle'?)"),
    ("unknown preset in file", 'preset = "cai-chn"\n', ["{case}", *RUN],
     "preset='cai-chn' is not allowed: expected one of 'cai-chen', 'cai-chen-corrected' "
     "(did you mean 'cai-chen'?)"),
    ("toml syntax", "[vehicle\n", ["{case}", *RUN], "valid TOML"),
    ("missing file", None, ["nope/none.toml", *RUN],
     "case file='nope/none.toml' is not allowed: expected a readable TOML file"),
    ("nan speed", None, ["--preset", "cai-chen", *FAST, "--speed", "nan"],
     "--speed=nan is not allowed: expected a finite number"),
    ("zero speed", None, ["--preset", "cai-chen", *FAST, "--speed", "0"],
     "--speed=0.0 is not allowed: expected a finite number > 0"),
    ("negative speed ratio", None, ["--preset", "cai-chen", *FAST, "--speed-ratio", "-0.5"],
     "--speed-ratio=-0.5 is not allowed: expected a finite number > 0"),
    ("both speeds", None, ["--preset", "cai-chen", *FAST, "--speed", "100", "--speed-ratio",
                           "0.3"],
     "--speed=100.0 is not allowed: expected exactly one of --speed (m/s) and --speed-ratio"),
    ("no speed with a case", None, ["--preset", "cai-chen", *FAST],
     "--speed=<missing> is not allowed: expected exactly one of --speed"),
    ("zero modes", None, ["--preset", "cai-chen", "--modes", "0", "--speed", "100"],
     "--modes=0 is not allowed: expected an integer >= 1"),
    ("zero cars", None, ["--preset", "cai-chen", "--cars", "0", "--speed", "100"],
     "--cars=0 is not allowed: expected an integer >= 1"),
    ("damping ratio", None, ["--preset", "cai-chen", "--damping-ratio", "1", "--speed", "100"],
     "--damping-ratio=1.0 is not allowed: expected a finite number >= 0 and < 1"),
    ("unstable dt", None, ["--preset", "cai-chen", "--coupling", "uncoupled", "--speed-ratio",
                           "0.3", "--dt", "0.01"],
     "--dt=0.01 is not allowed: expected a step <="),
    ("unknown preset", None, ["--preset", "cai-chenn", "--speed", "100"],
     "Invalid value for '--preset'"),
    ("unknown coupling", None, ["--preset", "cai-chen", "--coupling", "loose", "--speed", "1"],
     "Invalid value for '--coupling'"),
    ("unknown option", None, ["--preset", "cai-chen", "--sped", "100"],
     "No such option '--sped'"),
    ("not an integer", None, ["--preset", "cai-chen", "--cars", "1.5", "--speed", "100"],
     "Invalid value for '--cars'"),
    ("case file and preset", GOOD_TOML, ["{case}", "--preset", "cai-chen", "--speed", "100"],
     "either a case file or --preset, not both"),
    ("unwritable out dir", None, ["--preset", "cai-chen", *RUN, "--out", "{file}/sub"],
     "is not allowed: expected a writable directory"),
]
@pytest.mark.parametrize("text,args,fragment", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_and_exit_2(text, args, fragment, tmp_path):
    case = tmp_path / "case.toml"
    if text is not None:
        case.write_text(text)
    plain = tmp_path / "plain_file"
    plain.write_text("x")
    argv = ["run"] + [a.format(case=case, file=plain) for a in args]
    res = invoke(argv)
    assert res.exit_code == 2, (res.stdout, res.stderr)
    lines = res.stderr.splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: ")
    assert fragment in lines[0]
    assert "Traceback" not in res.output
    assert res.stdout == ""


def test_bad_input_in_a_real_process():
    """The installed entry point: ``python -m maglevsim`` exits 2 with one line, no traceback."""
    out = subprocess.run([sys.executable, "-m", "maglevsim", "run", "--preset", "cai-chen",
                          "--speed", "-3"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip() == ("error: --speed=-3.0 is not allowed: expected a finite "
                                  "number > 0")
    assert out.stdout == ""


def test_divergence_is_one_line_and_exit_1(monkeypatch):
    def diverge(case, **kwargs):
        raise ms.SimulationDiverged("non-finite state at t = 1.2 s")

    monkeypatch.setattr(sim_module, "simulate", diverge)
    res = invoke(["run", "--preset", "cai-chen", "--speed", "100"])
    assert res.exit_code == 1
    assert res.stderr == "error: simulation diverged: non-finite state at t = 1.2 s\n"
