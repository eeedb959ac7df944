"""``maglevsim stability`` (cli/stability.py): output, errors, plot."""

from __future__ import annotations

import json

from click.testing import CliRunner

from maglevsim.cli import cli
from maglevsim.model.ems_presets import ems_preset
from maglevsim.stability import ems as linear


def _run(*args):
    return CliRunner().invoke(cli, ["stability", *args])


def test_json_is_the_library_analysis():
    # the CLI prints what the library computes (same preset, same options): no other numbers
    r = _run("--json", "--kp", "6000")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    p = ems_preset("ems-two-point", kp=6000.0)
    st = linear.analyse(linear.linearise(p.vehicle, p.magnet, p.controller, p.guideway,
                                         x_front=p.x_front))
    assert out["verdict"] == st.verdict and out["margin"] == st.margin
    assert out["dominant_frequency"] == st.frequency
    assert out["eigenvalues"][0] == {"real": st.eigenvalues[0].real,
                                     "imag": abs(st.eigenvalues[0].imag)}


def test_table_rigid_unstable_and_plot(tmp_path):
    r = _run("--rigid", "--kp", "20000")
    assert r.exit_code == 0 and "verdict: unstable" in r.output
    png = tmp_path / "eig.png"
    r = _run("--plot", str(png), "--locus-range", "2000:20000:5")
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_at_speed_passive_preset():
    r = _run("--preset", "cai-chen-corrected", "--speed", "50", "--modes", "3", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["verdict"] == "stable" and 0 < out["spectral_radius"] < 1


def test_ems_at_speed_is_the_monodromy():
    # the EMS preset at 40 m/s: the printed spectral radius is monodromy()'s of that case
    from maglevsim.solver import ems as control
    from maglevsim.stability.monodromy import monodromy

    r = _run("--modes", "2", "--speed", "40", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    case = ems_preset("ems-two-point", n_modes=2).case()
    m = monodromy(case, 40.0, dt=control.default_step(case)[0])
    assert out["spectral_radius"] == m.spectral_radius and out["verdict"] == "stable"
    assert out["converged"] is True


def test_bad_input_is_one_error_line(tmp_path):
    for args, words in ((["--cars", "2"], "--cars=2"),
                        (["--modes", "0"], "--modes=0"),
                        (["--preset", "ems-train", "--magnets", "4"], "short by"),
                        (["--preset", "cai-chen"], "--speed"),
                        (["--speed", "-5"], "--speed=-5"),
                        (["--kp", "-1"], "--kp=-1"),
                        (["--x-front", "nan"], "--x-front=nan"),
                        (["--plot", str(tmp_path / "x.gif")], "--plot"),
                        (["--plot", str(tmp_path / "x.png"), "--locus-range", "5:1:3"],
                         "--locus-range")):
        r = _main(args)
        assert r[0] == 2, (args, r)
        assert r[1].count("\n") == 1 and r[1].startswith("error: ") and words in r[1], r


def _main(args):
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[1] / "src")
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    p = subprocess.run([sys.executable, "-m", "maglevsim", "stability", *args],
                       capture_output=True, text=True, env=env)
    return p.returncode, p.stderr


def test_gain_speed_map_json_is_the_monodromy_of_each_point(tmp_path):
    # each cell is monodromy() of the preset with that gain at that speed (the same numbers)
    from dataclasses import replace

    from maglevsim.ems import EmsSuspension
    from maglevsim.solver import ems as control
    from maglevsim.stability.monodromy import monodromy

    png = tmp_path / "map.png"
    r = _run("--modes", "2", "--map-speeds", "40:80:2", "--locus-range", "4000:16000:2",
             "--plot", str(png), "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert png.exists()
    p = ems_preset("ems-two-point", n_modes=2)
    for i, g in enumerate(out["values"]):
        case = replace(p.case(), ems=EmsSuspension(p.magnet, replace(p.controller, kp=g)))
        for j, v in enumerate(out["speeds"]):
            m = monodromy(case, v, dt=control.default_step(case)[0])
            assert out["spectral_radius"][i][j] == m.spectral_radius
    assert out["spectral_radius"][0][0] < 1  # 4000 A/m: stable; 16000: unstable
    assert out["spectral_radius"][1][0] > 1
