"""The ``sweep``, ``plot`` and ``example`` commands: files written, equality with the API, and
one-line errors with exit code 2.

Sweeps use the smallest case (1 car x 1 magnet, 3 modes, uncoupled, v/v_c 0.3 .. 0.5, three
speeds): each takes a fraction of a second once numba's cache is loaded.
"""

import subprocess
import sys
import tomllib

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim import io, plotting
from maglevsim.batch.sweep import SweepResult, sweep
from maglevsim.cli import cli
from maglevsim.cli import example as cli_example
from maglevsim.cli import sweep as cli_sweep
from maglevsim.config.case import case_from_dict, load_case, load_default_case

FAST = ["--preset", "cai-chen", "--cars", "1", "--magnets", "1", "--modes", "3",
        "--coupling", "uncoupled"]
RANGE = ["--speed-ratio", "0.3:0.5:3"]


def invoke(args):
    result = CliRunner().invoke(cli, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def _png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    out, fig = d / "res" / "sweep.nc", d / "fig" / "y.png"
    res = invoke(["sweep", *FAST, *RANGE, "--out", out, "--plot", fig])
    assert res.exit_code == 0, res.stderr
    return res, out, fig


def test_sweep_writes_the_file_and_the_plot(sweep_file):
    res, out, fig = sweep_file
    got = io.load(out)
    expected = sweep(ms.presets.cai_chen(n_modes=3), speed_ratio=np.linspace(0.3, 0.5, 3),
                     coupling="uncoupled")
    assert isinstance(got, SweepResult) and got == expected
    assert _png(fig)
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]
    for text in ("v/v_c", "Y_g@0.5", "peak max deflection / y_m", "sweep written to"):
        assert text in res.stdout
    assert res.stderr == ""


def test_sweep_speed_range_case_file_and_checkpoint(tmp_path):
    case_path = tmp_path / "case.toml"
    case_path.write_text('preset = "cai-chen"\n[guideway]\nn_modes = 3\n'
                         '[preset_options]\nguideway = "two-span"\n')
    ckpt = tmp_path / "ckpt"
    args = ["sweep", case_path, "--speed", "80:120:3", "--coupling", "uncoupled",
            "--out", tmp_path / "s.nc", "--checkpoint", ckpt]
    res = invoke(args)
    assert res.exit_code == 0, res.stderr
    got = io.load(tmp_path / "s.nc")
    assert got.speed.tolist() == [80.0, 100.0, 120.0]
    assert got.obs_xi.tolist() == [0.5, 1.5]
    assert got.case == load_case(case_path)
    assert len(list(ckpt.glob("point-*.json"))) == 3
    res = invoke(args)  # from the checkpoint
    assert res.exit_code == 0, res.stderr
    assert io.load(tmp_path / "s.nc") == got


def test_sweep_with_workers(tmp_path):
    res = invoke(["sweep", *FAST, *RANGE, "--workers", "2", "--out", tmp_path / "s.nc"])
    assert res.exit_code == 0, res.stderr
    serial = sweep(ms.presets.cai_chen(n_modes=3), speed_ratio=np.linspace(0.3, 0.5, 3),
                   coupling="uncoupled")
    assert io.load(tmp_path / "s.nc") == serial


def test_sweep_with_dask(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        res = invoke(["sweep", *FAST, *RANGE, "--dask", cluster.scheduler_address,
                      "--out", tmp_path / "s.nc"])
    assert res.exit_code == 0, res.stderr
    serial = sweep(ms.presets.cai_chen(n_modes=3), speed_ratio=np.linspace(0.3, 0.5, 3),
                   coupling="uncoupled")
    assert io.load(tmp_path / "s.nc") == serial


@pytest.mark.parametrize("kind", ["deflection_ratio", "car_acceleration", "magnet_acceleration"])
def test_plot_a_sweep_file(sweep_file, tmp_path, kind):
    _, out, _ = sweep_file
    fig = tmp_path / f"{kind}.png"
    res = invoke(["plot", out, "--kind", kind, "--out", fig])
    assert res.exit_code == 0, res.stderr
    assert _png(fig)


@pytest.mark.parametrize("kind", sorted(plotting.KINDS) + [None])
def test_plot_a_result_file(tmp_path, kind):
    res = ms.simulate(ms.presets.cai_chen(n_modes=3), speed_ratio=0.3, coupling="uncoupled")
    path = io.save(res, tmp_path / "run.nc")
    fig = tmp_path / "fig.png"
    args = ["plot", path, "--out", fig] + ([] if kind is None else ["--kind", kind])
    out = invoke(args)
    assert out.exit_code == 0, out.stderr
    assert _png(fig)


@pytest.mark.parametrize("name", sorted(cli_example.EXAMPLES))
def test_example_prints_a_case_that_loads(name):
    res = invoke(["example", name])
    assert res.exit_code == 0, res.stderr
    text = res.stdout
    assert text.startswith("# maglevsim example case")
    factory, _ = cli_example.EXAMPLES[name]
    assert case_from_dict(tomllib.loads(text)) == factory()


def test_example_cases():
    assert cli_example.EXAMPLES["default"][0]() == load_default_case()
    assert cli_example.EXAMPLES["two-span"][0]().guideway.span_type == "two-span"
    assert cli_example.EXAMPLES["corrected"][0]().vehicle.primary_stiffness == 1.45e6 / 8


def test_help():
    res = invoke(["sweep", "--help"])
    assert res.exit_code == 0
    for option in ("--speed-ratio", "START:STOP:NUM", "--workers", "--dask", "--checkpoint",
                   "--plot"):
        assert option in res.stdout
    res = invoke(["--help"])
    for command in ("sweep", "plot", "example"):
        assert command in res.stdout


def test_progress_bar_callback():
    with cli_sweep._sweep_progress(True) as callback:
        callback(0, 3)
        callback(3, 3)
    with cli_sweep._sweep_progress(False) as callback:
        assert callback is None


# ------------------------------------------------------------------------------ bad input
SWEEP = ["sweep", *FAST]
OUT = ["--out", "{tmp}/s.nc"]
BAD = [
    # (id, arguments ({tmp}: a directory, {file}: a plain file, {sweep}: a sweep file),
    #  message fragment)
    ("stop below start", [*SWEEP, "--speed-ratio", "1:0.5:10", *OUT],
     "--speed-ratio='1:0.5:10' is not allowed: expected START:STOP:NUM with 0 < START < STOP"),
    ("two fields", [*SWEEP, "--speed-ratio", "0.1:1", *OUT],
     "--speed-ratio='0.1:1' is not allowed: expected START:STOP:NUM, three fields"),
    ("negative start", [*SWEEP, "--speed", "-10:100:5", *OUT],
     "--speed='-10:100:5' is not allowed: expected START:STOP:NUM with 0 < START"),
    ("zero start", [*SWEEP, "--speed-ratio", "0:0.5:5", *OUT], "with 0 < START (START=0)"),
    ("zero points", [*SWEEP, "--speed-ratio", "0.1:0.5:0", *OUT],
     "NUM an integer >= 1 (NUM=0)"),
    ("negative points", [*SWEEP, "--speed-ratio", "0.1:0.5:-2", *OUT], "NUM an integer >= 1"),
    ("fractional points", [*SWEEP, "--speed-ratio", "0.1:0.5:2.5", *OUT],
     "NUM an integer >= 1"),
    ("not numbers", [*SWEEP, "--speed", "a:b:3", *OUT], "with START and STOP numbers"),
    ("nan", [*SWEEP, "--speed", "nan:100:3", *OUT], "finite START and STOP"),
    ("one point, two ends", [*SWEEP, "--speed", "10:20:1", *OUT], "START:START:1"),
    ("both ranges", [*SWEEP, "--speed", "10:20:2", "--speed-ratio", "0.1:0.2:2", *OUT],
     "exactly one of --speed-ratio and --speed"),
    ("no range", [*SWEEP, *OUT], "--speed-ratio=<missing> is not allowed: expected exactly one"),
    ("no out", [*SWEEP, *RANGE], "Missing option '--out'"),
    ("unwritable out", [*SWEEP, *RANGE, "--out", "{file}/sub/s.nc"],
     "--out='{file}/sub/s.nc' is not allowed: expected a file in a writable directory"),
    ("out is a directory", [*SWEEP, *RANGE, "--out", "{tmp}"],
     "--out='{tmp}' is not allowed: expected a file path, not a directory"),
    ("unwritable plot", [*SWEEP, *RANGE, *OUT, "--plot", "{file}/fig.png"],
     "--plot='{file}/fig.png' is not allowed"),
    ("zero workers", [*SWEEP, *RANGE, *OUT, "--workers", "0"],
     "--workers=0 is not allowed: expected an integer >= 1"),
    ("workers and dask", [*SWEEP, *RANGE, *OUT, "--workers", "2", "--dask", "tcp://x:1"],
     "--workers=2 is not allowed: expected 1 with --dask"),
    ("unwritable checkpoint", [*SWEEP, *RANGE, *OUT, "--checkpoint", "{file}/ckpt"],
     "--checkpoint='{file}/ckpt' is not allowed: expected a writable directory"),
    ("zero modes", ["sweep", "--preset", "cai-chen", "--modes", "0", *RANGE, *OUT],
     "--modes=0 is not allowed: expected an integer >= 1"),
    ("case file and preset", ["sweep", "{file}", *FAST, *RANGE, *OUT],
     "either a case file or --preset, not both"),
    ("unknown coupling", ["sweep", "--preset", "cai-chen", "--coupling", "loose", *RANGE, *OUT],
     "Invalid value for '--coupling'"),
    ("unknown sweep plot kind", ["plot", "{sweep}", "--kind", "car_acel", "--out",
                                 "{tmp}/f.png"],
     "--kind='car_acel' is not allowed: expected one of 'deflection_ratio', 'car_acceleration', "
     "'magnet_acceleration', 'comfort' for a sweep file (did you mean 'car_acceleration'?)"),
    ("result kind for a sweep", ["plot", "{sweep}", "--kind", "midspan_deflection", "--out",
                                 "{tmp}/f.png"], "for a sweep file"),
    ("plot missing file", ["plot", "{tmp}/none.nc", "--out", "{tmp}/f.png"],
     "file='{tmp}/none.nc' is not allowed: expected an existing maglevsim result file"),
    ("plot foreign file", ["plot", "{file}", "--out", "{tmp}/f.png"],
     "expected a netCDF-4 file written by maglevsim"),
    ("plot unwritable out", ["plot", "{sweep}", "--out", "{file}/f.png"],
     "--out='{file}/f.png' is not allowed"),
    ("unknown example", ["example", "tow-span"],
     "NAME='tow-span' is not allowed: expected one of 'default', 'two-span', 'corrected' "
     "(did you mean 'two-span'?)"),
]


@pytest.mark.parametrize("args,fragment", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_and_exit_2(args, fragment, tmp_path, sweep_file):
    plain = tmp_path / "plain_file"
    plain.write_text("x")
    fmt = {"tmp": tmp_path, "file": plain, "sweep": sweep_file[1]}
    res = invoke([a.format(**fmt) for a in args])
    assert res.exit_code == 2, (res.stdout, res.stderr)
    lines = res.stderr.splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: ")
    assert fragment.format(**fmt) in lines[0]
    assert "Traceback" not in res.output
    assert res.stdout == ""
    assert not (tmp_path / "s.nc").exists()


def test_dask_missing_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    res = invoke([*SWEEP, *RANGE, "--dask", "tcp://127.0.0.1:1", "--out", tmp_path / "s.nc"])
    assert res.exit_code == 2
    assert res.stderr.startswith("error: --dask='tcp://127.0.0.1:1' is not allowed: expected "
                                 "an installed dask.distributed (install maglevsim[dask])")
    assert len(res.stderr.splitlines()) == 1


def test_bad_range_in_a_real_process():
    out = subprocess.run([sys.executable, "-m", "maglevsim", "sweep", "--preset", "cai-chen",
                          "--speed-ratio", "1:0.5:10", "--out", "x.nc"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.startswith("error: --speed-ratio='1:0.5:10' is not allowed")
    assert len(out.stderr.splitlines()) == 1 and out.stdout == ""


def test_recomputed_checkpoint_is_one_warning_line(tmp_path):
    # a damaged checkpoint is recomputed; the CLI says so in one `warning:` line
    ckpt = tmp_path / "ckpt"
    out = ["--out", tmp_path / "s.nc", "--checkpoint", ckpt]
    assert invoke(["sweep", *FAST, *RANGE, *out]).exit_code == 0
    files = sorted(ckpt.glob("point-*.json"))
    files[0].write_text('{"trunc')
    res = invoke(["sweep", *FAST, *RANGE, *out])
    assert res.exit_code == 0
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    warned = [ln for ln in lines if ln.startswith("warning:")]
    assert len(warned) == 1 and files[0].name in warned[0]
    assert not any("warnings.warn" in ln or "Warning:" in ln for ln in lines)
