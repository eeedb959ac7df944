"""Case files: validation at the boundary, error messages, round trips, overrides.

Exact comparisons throughout: a case file is data, and floats are written with ``repr``, so a
round trip must give back an equal :class:`maglevsim.Case` (no tolerance).
"""

import dataclasses
import math
import tomllib

import pytest

import maglevsim as ms
from maglevsim.config import case as config
from maglevsim.config.case import apply_overrides, case_from_dict, case_to_toml, load_case

CUSTOM = ms.Case(
    vehicle=ms.Vehicle(car_body_mass=30000.0, magnet_mass=300.0, primary_stiffness=2.0e5,
                       primary_damping=1.0e3, secondary_stiffness=5.0e4, secondary_damping=0.0,
                       intercar_stiffness=1.0e5, intercar_damping=10.0, n_cars=3, n_magnets=3,
                       car_length=20.0, magnet_positions=(2.0, 10.0, 18.0), pitch=True,
                       pitch_inertia=1.1e6, car_gap=0.5),
    guideway=ms.Guideway(span_length=30.0, bending_stiffness=1.0e10, mass_per_length=2000.0,
                         span_type="two-span", n_modes=7, damping_ratio=0.0,
                         damping_model="viscous"),
    solver=ms.SolverSettings(dt=1.0e-4, convective=False, start="rest", steady_tol=1e-5,
                             max_units=20, accelerate=False, iter_tol=1e-9, max_iter=7),
    name='my "case" \\ über\nline two\ttab\x7f',
)

ROUND_TRIP_CASES = {
    "cai-chen 1x1": ms.presets.cai_chen(),
    "cai-chen 2x8": ms.presets.cai_chen(n_cars=2, n_magnets=8),
    "corrected 3x5 two-span": ms.presets.cai_chen_corrected(3, 5, "two-span", n_modes=4,
                                                            damping_ratio=0.02),
    "custom": CUSTOM,
    "unnamed": dataclasses.replace(ms.presets.cai_chen(n_magnets=3), name=""),
}


@pytest.mark.parametrize("case", ROUND_TRIP_CASES.values(), ids=ROUND_TRIP_CASES.keys())
def test_case_to_toml_round_trips_through_load(case, tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(case_to_toml(case), encoding="utf-8")
    assert load_case(path) == case


@pytest.mark.parametrize("case", ROUND_TRIP_CASES.values(), ids=ROUND_TRIP_CASES.keys())
def test_case_from_dict_accepts_case_to_dict(case):
    assert case_from_dict(case.to_dict()) == case


def test_default_case_file_is_the_preset_2x8():
    # the corrected reading of Table 1 (issue 9: as printed it is no vehicle)
    case = config.load_default_case()
    assert case == ms.presets.cai_chen_corrected(n_cars=2, n_magnets=8, guideway="single")
    text = config.default_case_path().read_text(encoding="utf-8")
    assert "--preset cai-chen-corrected --cars 2 --magnets 8" in text
    doc = tomllib.loads(text)
    assert "preset" not in doc  # written out in full
    assert doc["vehicle"]["magnet_mass"] == ms.presets.TABLE1["magnet_mass"] / 8
    assert doc["vehicle"]["primary_stiffness"] == ms.presets.CORRECTIONS["primary_stiffness"] / 8


@pytest.mark.parametrize("table,model,cls", [
    ("vehicle", config.VehicleTable, ms.Vehicle),
    ("guideway", config.GuidewayTable, ms.Guideway),
    ("solver", config.SolverTable, ms.SolverSettings),
])
def test_every_model_field_has_a_key(table, model, cls):
    fields = {f.name for f in dataclasses.fields(cls) if f.init}
    if table == "guideway":  # and the keys of user modal data (config_modal.py)
        from maglevsim.config.modal import MODAL_KEYS

        fields |= set(MODAL_KEYS)
    assert set(model.model_fields) == fields


def test_preset_with_overrides():
    case = case_from_dict({
        "name": "stiffer",
        "preset": "cai-chen",
        "preset_options": {"n_cars": 2, "n_magnets": 4, "guideway": "two-span"},
        "vehicle": {"secondary_stiffness": 5000.0},
        "guideway": {"n_modes": 3},
        "solver": {"max_units": 10},
    })
    base = ms.presets.cai_chen(2, 4, "two-span")
    expect = (base.with_vehicle(secondary_stiffness=5000.0).with_guideway(n_modes=3)
              .with_solver(max_units=10))
    assert case == dataclasses.replace(expect, name="stiffer")


def test_preset_shape_may_be_given_in_the_tables():
    a = case_from_dict({"preset": "cai-chen-corrected",
                        "vehicle": {"n_cars": 2, "n_magnets": 4},
                        "guideway": {"span_type": "two-span"}})
    assert a == ms.presets.cai_chen_corrected(2, 4, "two-span")


def _msg(d):
    with pytest.raises(ms.ParameterError) as exc:
        case_from_dict(d)
    text = str(exc.value)
    assert "\n" not in text
    assert isinstance(exc.value, ValueError)
    return text


P = {"preset": "cai-chen"}

BAD = [
    # (id, dict, expected fragment)
    ("negative mass", {**P, "vehicle": {"car_body_mass": -1.0}},
     "vehicle.car_body_mass=-1.0 is not allowed: expected a finite number > 0 (kg)"),
    ("zero magnet mass", {**P, "vehicle": {"magnet_mass": 0}},
     "vehicle.magnet_mass=0 is not allowed: expected a finite number > 0"),
    ("zero stiffness", {**P, "vehicle": {"primary_stiffness": 0.0}},
     "vehicle.primary_stiffness=0.0 is not allowed: expected a finite number > 0 (N/m"),
    ("negative damping", {**P, "vehicle": {"secondary_damping": -1.0}},
     "vehicle.secondary_damping=-1.0 is not allowed: expected a finite number >= 0"),
    ("nan", {**P, "vehicle": {"car_length": math.nan}}, "vehicle.car_length=nan"),
    ("inf", {**P, "guideway": {"bending_stiffness": math.inf}},
     "guideway.bending_stiffness=inf is not allowed: expected a finite number > 0"),
    ("zero span", {**P, "guideway": {"span_length": 0.0}},
     "guideway.span_length=0.0 is not allowed: expected a finite number > 0 (m)"),
    ("damping ratio 1", {**P, "guideway": {"damping_ratio": 1.0}},
     "guideway.damping_ratio=1.0 is not allowed: expected a finite number >= 0 and < 1"),
    ("zero modes", {**P, "guideway": {"n_modes": 0}},
     "guideway.n_modes=0 is not allowed: expected an integer >= 1"),
    ("fractional cars", {**P, "vehicle": {"n_cars": 1.5}}, "vehicle.n_cars=1.5"),
    ("bool count", {**P, "preset_options": {"n_magnets": True}}, "preset_options.n_magnets=True"),
    ("string number", {**P, "vehicle": {"car_body_mass": "45700"}},
     "vehicle.car_body_mass='45700' is not allowed: expected a finite number > 0"),
    ("magnet outside car", {**P, "preset_options": {"n_magnets": 2},
                            "vehicle": {"magnet_positions": [1.0, 30.0]}},
     "vehicle.magnet_positions=[1.0, 30.0] is not allowed: expected positions in "
     "[0, car_length=25] m"),
    ("magnet count", {**P, "vehicle": {"magnet_positions": [1.0, 2.0]}},
     "vehicle.magnet_positions=[1.0, 2.0] is not allowed"),
    ("nan position", {**P, "vehicle": {"magnet_positions": [math.nan]}},
     "vehicle.magnet_positions[0]=nan"),
    ("unknown key", {**P, "vehicle": {"car_body_mas": 45700.0}},
     "vehicle.car_body_mas=45700.0 is not allowed: expected a known key "
     "(did you mean 'car_body_mass'?)"),
    ("unknown table", {**P, "guideways": {}},
     "guideways={...} is not allowed: expected a known key (did you mean 'guideway'?)"),
    ("unknown solver key", {**P, "solver": {"dtt": 1e-3}}, "did you mean 'dt'?"),
    ("unknown preset", {"preset": "cai-chn"},
     "preset='cai-chn' is not allowed: expected one of 'cai-chen', 'cai-chen-corrected' "
     "(did you mean 'cai-chen'?)"),
    ("unknown span type", {**P, "guideway": {"span_type": "two_span"}},
     "guideway.span_type='two_span' is not allowed: expected one of 'single', 'two-span' "
     "(did you mean 'two-span'?)"),
    ("table expected", {**P, "vehicle": 3}, "vehicle=3 is not allowed: expected a table"),
    ("conflicting shape", {**P, "preset_options": {"n_magnets": 2}, "vehicle": {"n_magnets": 3}},
     "vehicle.n_magnets=3 is not allowed: expected the same value as preset_options.n_magnets=2"),
    ("options without preset", {"preset_options": {"n_cars": 2}}, "preset_options={...}"),
    ("no vehicle", {}, "vehicle=<missing> is not allowed: expected a [vehicle] table"),
    ("missing field", {"vehicle": {"car_body_mass": 1.0}, "guideway": {}},
     "vehicle.magnet_mass=<missing> is not allowed: expected a finite number > 0"),
    ("solver range", {**P, "solver": {"max_units": 1}},
     "solver.max_units=1 is not allowed: expected an integer >= 2"),
    ("bool flag", {**P, "solver": {"convective": 1}},
     "solver.convective=1 is not allowed: expected true or false"),
]


@pytest.mark.parametrize("d,fragment", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_case_dicts(d, fragment):
    assert fragment in _msg(d)


def test_not_a_dict():
    assert "case=" in _msg([1, 2])


def test_load_case_names_the_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ms.ParameterError, match="nope.toml.*readable") as exc:
        load_case(missing)
    assert "\n" not in str(exc.value)
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\ncar_body_mass = = 3\n")
    with pytest.raises(ms.ParameterError, match="bad.toml.*valid TOML") as exc:
        load_case(bad)
    assert "\n" not in str(exc.value)
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('preset = "cai-chen"\n[vehicle]\ncar_body_mass = -3.0\n')
    with pytest.raises(ms.ParameterError) as exc:
        load_case(wrong)
    assert str(exc.value).startswith(str(wrong) + ": vehicle.car_body_mass=-3.0 is not allowed")
    assert exc.value.name == "vehicle.car_body_mass"


def test_toml_nan_is_refused(tmp_path):
    path = tmp_path / "nan.toml"
    path.write_text('preset = "cai-chen"\n[guideway]\nmass_per_length = nan\n')
    with pytest.raises(ms.ParameterError, match="guideway.mass_per_length=nan"):
        load_case(path)


# ------------------------------------------------------------------------------ overrides
def test_overrides_rebuild_a_preset():
    case = ms.presets.cai_chen_corrected(n_modes=4)
    new = apply_overrides(case, n_cars=2, n_magnets=8, guideway="two-span")
    assert new == ms.presets.cai_chen_corrected(2, 8, "two-span", n_modes=4)


def test_overrides_keep_car_totals_without_a_preset():
    case = ms.presets.cai_chen(n_magnets=2).with_vehicle(car_body_mass=40000.0)
    case = dataclasses.replace(case, name="mine")
    new = apply_overrides(case, n_magnets=5)
    v0, v1 = case.vehicle, new.vehicle
    assert v1.n_magnets == 5 and v1.car_body_mass == 40000.0
    for key in config.PER_MAGNET_FIELDS:
        # rel 1e-15: the per-magnet values are rescaled in floating point
        assert getattr(v1, key) * 5 == pytest.approx(getattr(v0, key) * 2, rel=1e-15)
    assert v1.intercar_stiffness == v0.intercar_stiffness
    f0, f1 = v0.uncoupled_frequencies(), v1.uncoupled_frequencies()
    for key in f0:
        assert f1[key] == pytest.approx(f0[key], rel=1e-14)
    assert v1.total_mass == pytest.approx(v0.total_mass, rel=1e-15)


def test_overrides_of_numerics():
    case = apply_overrides(ms.presets.cai_chen(), n_modes=3, damping_ratio=0.01, dt=1e-4)
    assert case.guideway.n_modes == 3
    assert case.guideway.damping_ratio == 0.01
    assert case.solver.dt == 1e-4
    assert apply_overrides(case) == case


def test_overrides_refuse_explicit_positions():
    with pytest.raises(ms.ParameterError, match="n_magnets=4.*magnet_positions"):
        apply_overrides(CUSTOM, n_magnets=4)


@pytest.mark.parametrize("kwargs,fragment", [
    ({"n_cars": 0}, "n_cars=0"),
    ({"n_magnets": 2.5}, "n_magnets=2.5"),
    ({"guideway": "triple"}, "guideway='triple'"),
    ({"n_modes": 0}, "n_modes=0"),
    ({"damping_ratio": math.nan}, "damping_ratio=nan"),
    ({"dt": -1.0}, "dt=-1.0"),
])
def test_override_errors_name_the_keyword(kwargs, fragment):
    with pytest.raises(ms.ParameterError, match=fragment.replace("(", r"\(")):
        apply_overrides(ms.presets.cai_chen(), **kwargs)


def test_default_case_without_pydantic_is_the_case_file():
    """``overrides.default_case`` (tomllib + the constructors: the start-up path of
    ``maglevsim run``) gives the same Case as the validated reader of the same file."""
    from maglevsim.config import overrides

    assert overrides.default_case() == config.load_case(overrides.default_case_path())

