"""Bridge figures per speed of a passage sweep (``maglevsim.batch.passage_bridge``, issue 11).

Reference throughout: :func:`maglevsim.bridge.passage_quantities` of
:func:`maglevsim.runs.passage.simulate_passage` at the same speed, evaluated by hand (bit for bit:
the same code on the same data, in this process or a worker). Small cases: 1 car x 2 magnets,
2 modes per unit, a single span and a two-span unit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.batch import passage_sweep as psw
from maglevsim.batch.passage_bridge import BridgeMetrics, bridge_attrs, bridge_metrics
from maglevsim.bridge import passage_quantities
from maglevsim.cli import cli
from maglevsim.model.viaduct import Viaduct
from maglevsim.runs.passage import simulate_passage

SPEEDS = [40.0, 70.0]
CHECKS = ["en1990-a2-deck-acceleration", "maglev-deflection"]

CASE = """preset = "cai-chen"

[preset_options]
n_cars = 1
n_magnets = 2

[guideway]
n_modes = 2

[passage]
approach = 5.0
exit = 5.0

[[passage.units]]
count = 1

[[passage.units]]
span_type = "two-span"
span_length = 20.0
"""


def _case(two_span=True):
    case = ms.presets.cai_chen(n_modes=2, n_cars=1, n_magnets=2)
    g = case.guideway
    other = dataclasses.replace(g, span_type="two-span" if two_span else "single",
                                span_length=20.0)
    return case, Viaduct((g, other), approach=5.0, exit=5.0)


def test_each_speed_carries_the_passage_bridge_summary_bit_for_bit():
    case, via = _case()
    metrics = bridge_metrics(static_correction=True, checks=CHECKS)
    ps = psw.sweep_passage(case, via, SPEEDS, metrics=metrics)
    for i, v in enumerate(SPEEDS):
        ref = passage_quantities(simulate_passage(case, via, v), static_correction=True,
                                 checks=CHECKS).summary()
        numbers = {k: float(x) for k, x in ref.items() if not isinstance(x, str)}
        for key in ("daf_deflection", "daf_moment_sagging", "daf_moment_hogging",
                    "max_moment_sagging", "max_reaction", "max_deck_acceleration",
                    "governing_unit_daf_moment_hogging"):
            assert ps.metric("bridge_" + key)[i] == numbers[key], key
        margins = [k for k in ps.names if k.startswith("bridge_min_margin_")]
        assert margins and all(ps.metric(k)[i] == numbers[k[len("bridge_"):]]
                               for k in margins)
        # every bridge metric is one of the summary's numbers, finite
        for name in ps.names:
            if name.startswith("bridge_"):
                assert math.isfinite(ps.metric(name)[i])
                assert ps.metric(name)[i] == numbers[name[len("bridge_"):]]
    # the passage's own metrics are unchanged by the bridge metrics
    plain = psw.sweep_passage(case, via, SPEEDS)
    for name in plain.names:
        assert np.array_equal(plain.metric(name), ps.metric(name))


def test_a_daf_without_a_static_value_is_left_out_not_nan():
    """Simple spans have no hogging moment: the summary's NaN DAF (and its unit -1) are not
    metrics; the sagging one is."""
    case, via = _case(two_span=False)
    ps = psw.sweep_passage(case, via, SPEEDS[:1], metrics=BridgeMetrics())
    assert "bridge_daf_moment_sagging" in ps.names
    assert not [k for k in ps.names if "daf_moment_hogging" in k]


def test_options_and_checks_are_part_of_the_checkpoint_key(tmp_path):
    case, via = _case()
    item = (case, "coupled", 40.0, via)
    keys = {psw._key(item, m) for m in (None, BridgeMetrics(), BridgeMetrics(True),
                                        bridge_metrics(checks=CHECKS))}
    assert len(keys) == 4
    assert psw._key(item, BridgeMetrics(True)) == psw._key(item, BridgeMetrics(True))


def test_units_and_long_names():
    for name, units in (("bridge_daf_moment_sagging", "1"), ("bridge_max_moment_sagging", "N m"),
                        ("bridge_max_shear", "N"), ("bridge_max_reaction_x", "m"),
                        ("bridge_max_deck_acceleration", "m/s^2"),
                        ("bridge_governing_time_daf_shear", "s"),
                        ("bridge_static_max_deflection", "m")):
        got, long_name = bridge_attrs(name)
        assert got == units, name
        assert long_name.startswith("bridge")
    assert psw.metric_attrs("bridge_max_shear")[0] == "N"
    assert bridge_attrs("max_deflection") is None


def test_cli_sweep_bridge_writes_the_figures(tmp_path):
    case = tmp_path / "v.toml"
    case.write_text(CASE)
    out = tmp_path / "s.nc"
    r = CliRunner().invoke(cli, ["sweep", str(case), "--speed", "40:70:2", "--bridge",
                                 "--static-correction", "--out", str(out)])
    assert r.exit_code == 0, r.output
    with xr.open_dataset(out) as ds:
        assert ds["bridge_daf_moment_hogging"].attrs["units"] == "1"
        ref = passage_quantities(simulate_passage(*_case(), 40.0),
                                 static_correction=True).summary()
        assert float(ds["bridge_daf_moment_hogging"][0]) == ref["daf_moment_hogging"]
    assert "bridge_daf_deflection" in out.with_suffix(".csv").read_text().splitlines()[0]


def test_cli_refusals_are_one_line(tmp_path):
    case = tmp_path / "v.toml"
    case.write_text(CASE)
    for args, words in (
            (["sweep", str(case), "--speed", "40:70:2", "--static-correction"],
             "--static-correction"),
            (["sweep", "--preset", "cai-chen", "--speed", "40:70:2", "--bridge"], "--bridge"),
            (["sweep", str(case), "--speed", "40:70:2", "--bridge", "--checks", "nope"],
             "--checks")):
        r = CliRunner().invoke(cli, args + ["--out", str(tmp_path / "x.nc")])
        assert r.exit_code == 2, r.output
        lines = [ln for ln in r.output.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error:") and words in lines[0], r.output


def test_study_bridge_entry_gives_the_sweeps_numbers(tmp_path):
    """A passage study with ``bridge = {...}``: each point's bridge_* metrics equal the speed
    sweep's with the same BridgeMetrics (bit for bit: the same work per point)."""
    from maglevsim import study

    (tmp_path / "v.toml").write_text(CASE)
    f = tmp_path / "s.toml"
    f.write_text('case = "v.toml"\nbridge = { static_correction = true }\n'
                 '[axes]\nspeed = [40.0, 70.0]\n')
    ds = study.run(study.load_study(f))
    case, via = _case()
    ps = psw.sweep_passage(case, via, SPEEDS, metrics=BridgeMetrics(True))
    names = [k for k in ps.names if k.startswith("bridge_")]
    assert "bridge_daf_moment_hogging" in names
    for name in names:
        assert np.array_equal(ds[name].values, ps.metric(name)), name
        assert ds[name].attrs["units"] == bridge_attrs(name)[0]


def test_study_bridge_entry_refusals(tmp_path):
    from maglevsim import study
    from maglevsim.errors import ParameterError

    (tmp_path / "v.toml").write_text(CASE)
    axes = "[axes]\nspeed = [40.0]\n"
    for text, name in (
            ('case = "v.toml"\nbridge = { static_corection = true }\n', "bridge.static_corection"),
            ('case = "v.toml"\nbridge = { checks = ["nope"] }\n', "bridge.checks"),
            ('case = "v.toml"\nbridge = 3\n', "bridge"),
            ('bridge = true\n[case]\npreset = "cai-chen"\n', "bridge")):  # no [passage]
        f = tmp_path / "s.toml"
        f.write_text(text + axes)
        try:
            study.load_study(f)
        except ParameterError as exc:
            assert exc.name == name, (text, exc)
        else:
            raise AssertionError(f"{text!r} was accepted")
