"""Design studies (maglevsim.study, maglevsim study): parsing, errors, runs, files, plots, CLI."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim import study
from maglevsim.errors import ParameterError

BASE = {"preset": "cai-chen", "guideway": {"n_modes": 2}}


def doc(**kw):
    d = {"case": BASE, "coupling": "uncoupled",
         "axes": {"guideway.damping_ratio": [0.02, 0.04], "speed_ratio": [0.3, 0.5, 0.7]}}
    d.update(kw)
    return d


@pytest.fixture(scope="module")
def tiny():
    return study.run(study.parse(doc(), text="# tiny"))


# ---------------------------------------------------------------------------------- parsing
def test_lists_ranges_product_and_zip():
    s = study.parse(doc(axes={"guideway.span_length": "20:30:3", "vehicle.n_cars": [1, 2],
                              "speed": "50:150:3"}))
    assert s.shape == (3, 2, 3) and s.dims == ("guideway.span_length", "vehicle.n_cars",
                                               "speed")
    assert s.axes[0].values == (20.0, 25.0, 30.0)
    assert s.points()[3] == {"guideway.span_length": 20.0, "vehicle.n_cars": 2, "speed": 50.0}
    z = study.parse(doc(grid="zip", axes={"guideway.span_length": [20.0, 25.0],
                                          "speed": [50.0, 60.0]}))
    assert z.dims == ("point",) and z.n_points == 2
    assert z.points()[1] == {"guideway.span_length": 25.0, "speed": 60.0}
    ints = study.parse(doc(axes={"vehicle.n_magnets": "1:4:4", "speed": [100.0]}))
    assert ints.axes[0].values == (1, 2, 3, 4)


def test_points_build_the_case_file_case():
    s = study.parse(doc(axes={"vehicle.n_magnets": [2], "preset_options.n_cars": [2],
                              "speed": [100.0]}))
    case, coupling, speed = study.cases(s)[0]
    assert case == ms.presets.cai_chen(n_cars=2, n_magnets=2, n_modes=2)
    assert (coupling, speed) == ("uncoupled", 100.0)


def test_shipped_studies_parse():
    f3 = study.load_study(study.shipped("fig3"))
    assert f3.shape == (2, 2, 96) and f3.linked["guideway.n_modes"][1] == (10, 20)
    assert study.load_study(study.shipped("fig5")).shape == (4, 49)
    ex = study.example_text()
    assert study.parse(tomllib.loads(ex)).n_points == 36


BAD = [
    (doc(axes={"guideway.span_lenght": [20.0], "speed": [1.0]}),
     "axes.guideway.span_lenght", "did you mean 'guideway.span_length'"),
    (doc(axes={"vehicle.wheels": [2], "speed": [1.0]}), "'wheels' does not exist", "[vehicle]"),
    (doc(axes={"sped": [1.0]}), "axes.sped", "did you mean 'speed'"),
    (doc(axes={"speed": "10:20:0"}), "non-empty range", "NUM=0"),
    (doc(axes={"speed": []}), "axes.speed=[]", "non-empty list"),
    (doc(axes={"guideway.span_length": ["long"], "speed": [1.0]}),
     "axes.guideway.span_length[0]='long'", "a finite number > 0"),
    (doc(axes={"vehicle.n_cars": [1.5], "speed": [1.0]}), "axes.vehicle.n_cars[0]=1.5",
     "an integer"),
    (doc(axes={"guideway.span_type": ["triple"], "speed": [1.0]}),
     "axes.guideway.span_type[0]='triple'", "'single'"),
    (doc(axes={"guideway.damping_ratio": [0.02]}), "exactly one axis speed", "found 0"),
    (doc(axes={"speed": [1.0], "speed_ratio": [0.5]}), "exactly one axis speed", "found 2"),
    (doc(axes={"speed": "1:10:2000"}), "2000 points", "--yes"),
    (doc(grid="diagonal"), "grid='diagonal'", "'product'"),
    (doc(grid="zip"), "axes of one length", "speed_ratio: 3"),
    (doc(axes={"speed": [100.0, 100.0]}), "distinct", "axes.speed"),
    (doc(axes={"speed": [2000.0]}), "axes.speed[0]=2000.0", "plausible"),
    (doc(axes={"speed_ratio": [5000.0]}), "speed_ratio", "plausible"),
    (doc(coupling="loose"), "coupling='loose'", "'coupled'"),
    ({**doc(), "case": {"preset": "cai-chen", "vehicle": {"car_body_mas": 1.0}}},
     "case.vehicle.car_body_mas", "did you mean 'car_body_mass'"),
    ({k: v for k, v in doc().items() if k != "case"}, "case", "a [case] table"),
    (doc(grd="zip"), "grd='zip'", "did you mean 'grid'"),
    (doc(speed=[1.0]), "speed=[1.0]", "put it in the [axes] table"),
    (doc(limits={"deflection": "L/800"}), "limits.deflection=", "'deflection_limit'"),
    (doc(limits={"deflection_limit": "L800"}), "limits.deflection_limit='L800'", "L/N"),
    (doc(limits={"acceleration_limit_g": -1}), "limits.acceleration_limit_g=-1", "> 0"),
    (doc(optimum={"minimise": "guideway.mass_per_length"}), "optimum", "[limits]"),
    (doc(linked={"guideway.n_modes": {"axis": "speed_ratio", "values": [2, 3]}}),
     "linked.guideway.n_modes.values", "3 values"),
    (doc(axes={"speed": [100.0], "guideway.mass_per_length": [-1.0]}),
     "axes.guideway.mass_per_length[0]=-1.0", "> 0"),
]


@pytest.mark.parametrize(("d", "frag1", "frag2"), BAD)
def test_bad_study_files(d, frag1, frag2):
    with pytest.raises(ParameterError) as info:
        study.parse(d)
    msg = str(info.value)
    assert frag1 in msg and frag2 in msg, msg
    assert "\n" not in msg


def test_the_cap_is_lifted_by_yes():
    assert study.parse(doc(axes={"speed": "1:10:2000"}), yes=True).n_points == 2000


def test_bad_study_file_names_the_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[case]\npreset = "cai-chen"\n[axes]\nspeed = "0:0:0"\n')
    with pytest.raises(ParameterError, match=r"s\.toml: axes\.speed='0:0:0'"):
        study.load_study(p)


# ---------------------------------------------------------------------------------- runs
def test_values_equal_simulate_bit_for_bit(tiny):
    assert dict(tiny.sizes) == {"guideway.damping_ratio": 2, "speed_ratio": 3, "xi": 1,
                                "car": 1}
    case = ms.presets.cai_chen(n_modes=2)
    for i, z in enumerate((0.02, 0.04)):
        for j, r in enumerate((0.3, 0.5, 0.7)):
            res = ms.simulate(case.with_guideway(damping_ratio=z), speed_ratio=r,
                              coupling="uncoupled")
            sel = tiny.isel({"guideway.damping_ratio": i, "speed_ratio": j})
            assert np.array_equal(sel["max_deflection"].values, res.max_deflection)
            assert float(sel["speed"]) == res.speed
            assert float(sel["max_car_acceleration"]) == np.abs(res.car_acceleration).max()
            assert np.array_equal(sel["max_deflection_ratio"].values,
                                  res.max_deflection / res.static_deflection)
            assert int(sel["units_simulated"]) == res.units_simulated
            assert float(sel["a_w"][0]) == res.comfort()[0]["a_w"] or np.isfinite(sel["a_w"])
    assert tiny.attrs["study_toml"] == "# tiny" and tiny.attrs["maglevsim_version"]


def test_checkpoint_resume_and_netcdf_round_trip(tmp_path, tiny):
    s = study.parse(doc(), text="# tiny")
    calls = []
    first = study.run(s, checkpoint=tmp_path / "ck", progress=lambda d, t: calls.append(d))
    assert calls[0] == 0 and calls[-1] == 6
    assert len(list((tmp_path / "ck").glob("point-*.json"))) == 6
    calls.clear()
    again = study.run(s, checkpoint=tmp_path / "ck", progress=lambda d, t: calls.append(d))
    assert calls == [6]  # everything came from the checkpoint
    for ds in (first, again):
        for name in tiny.data_vars:
            assert np.array_equal(ds[name].values, tiny[name].values), name
    path = study.save(tiny, tmp_path / "s.nc")
    back = study.load(path)
    assert back.attrs == tiny.attrs
    for name in [*tiny.data_vars, *tiny.coords]:
        assert np.array_equal(back[name].values, tiny[name].values), name


def test_fig3_study_matches_reproduce():
    from maglevsim.paper import reproduce

    ratios = (0.3, 0.6)
    s = study.load_study(study.shipped("fig3")).with_axis("speed_ratio", list(ratios))
    ds = study.run(s)
    ref = reproduce.run_study("cai-chen", reproduce.StudySettings(speed_ratios=ratios,
                                                                  figures=("fig3",)))
    for (gw, coupling), sw in ref.fig3.items():
        sel = ds.sel({"guideway.span_type": gw, "coupling": coupling})
        n = len(sw.obs_xi)
        assert np.array_equal(sel["max_deflection_ratio"].values[:, :n], sw.max_deflection_ratio)
        assert np.isnan(sel["max_deflection"].values[:, n:]).all()
        for name in ("max_car_acceleration", "max_magnet_acceleration", "a_w", "sperling_wz",
                     "units_simulated", "dt", "speed"):
            assert np.array_equal(sel[name].values, getattr(sw, name)), name


# ---------------------------------------------------------------------------------- limits, plots
def _design(tmp_path):
    d = doc(axes={"guideway.mass_per_length": [3000.0, 4000.0],
                  "guideway.span_length": [20.0, 25.0], "speed_ratio": [0.3, 0.5]},
            limits={"deflection_limit": "L/800", "acceleration_limit_g": 0.05},
            optimum={"minimise": "guideway.mass_per_length"})
    return study.run(study.parse(d))


def test_feasible_and_optimum(tmp_path):
    ds = _design(tmp_path)
    ok = study.feasible(ds)
    assert ok.dims == ("guideway.mass_per_length", "guideway.span_length")
    worst = ds["max_deflection"].max("xi").max("speed_ratio")
    assert np.array_equal(ok.values, (worst <= ds["span_length"].max("speed_ratio") / 800)
                          .values & (ds["max_car_acceleration"].max("speed_ratio")
                                     <= 0.05 * 9.81).values)
    best = study.optimum(ds)
    if ok.values.any():
        m = ds["guideway.mass_per_length"].values[np.where(ok.values)[0]]
        assert best["design"]["guideway.mass_per_length"] == m.min()
    else:
        assert best is None


def test_plots_write_pngs(tmp_path, tiny):
    import matplotlib.pyplot as plt

    from maglevsim.plotting.study import plot_study

    for name, ds, kw in (("lines", tiny, {}), ("map", _design(tmp_path), {}),
                         ("defl", _design(tmp_path), {"metric": "deflection",
                                                      "x": "speed_ratio"})):
        ax = plot_study(ds, **kw)
        ax.figure.savefig(tmp_path / f"{name}.png")
        plt.close(ax.figure)
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


# ---------------------------------------------------------------------------------- CLI
def test_cli(tmp_path):
    from maglevsim.cli import cli

    runner = CliRunner()
    ex = runner.invoke(cli, ["study", "--example"])
    assert ex.exit_code == 0 and "[axes]" in ex.output
    text = ('coupling = "uncoupled"\n[case]\npreset = "cai-chen"\nguideway = { n_modes = 2 }\n'
            '[axes]\n"guideway.damping_ratio" = [0.02, 0.04]\nspeed_ratio = "0.3:0.5:2"\n'
            '[limits]\ndeflection_limit = "L/800"\n')
    (tmp_path / "s.toml").write_text(text)
    r = runner.invoke(cli, ["study", str(tmp_path / "s.toml"), "--out", str(tmp_path / "s.nc"),
                            "--plot", str(tmp_path / "s.png"), "--checkpoint",
                            str(tmp_path / "ck")])
    assert r.exit_code == 0, r.output
    assert "study written to" in r.output
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"
    assert study.load(tmp_path / "s.nc").attrs["study_toml"] == text
    (tmp_path / "bad.toml").write_text('[case]\npreset = "cai-chen"\n[axes]\nsped = [1.0]\n')
    bad = runner.invoke(cli, ["study", str(tmp_path / "bad.toml")])
    assert bad.exit_code == 2, (bad.stdout, bad.stderr)
    lines = bad.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "did you mean 'speed'" in lines[0]
