"""The table of parameters drives both validation layers; errors know where they came from.

* every field of Vehicle, Guideway and SolverSettings has exactly one entry in
  :mod:`maglevsim.model.params`, and the case-file models are generated from the same entries;
* for every entry, a value that is not allowed gives the same message through the Python API
  and through a case file (there with the dotted path in front);
* :class:`ParameterError` keeps the library's parameter name and the case file while it is
  renamed for a case-file path or a command-line option, also across pickling;
* the command modules share only :mod:`maglevsim.cli.common`.
"""

import ast
import dataclasses
import math
import pickle
from pathlib import Path

import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.config import case as config
from maglevsim.config.case import case_from_dict, load_case
from maglevsim.errors import MISSING, ParameterError
from maglevsim.model import params

CLASSES = {"vehicle": ms.Vehicle, "guideway": ms.Guideway, "solver": ms.SolverSettings}
MODELS = {"vehicle": config.VehicleTable, "guideway": config.GuidewayTable,
          "solver": config.SolverTable}


@pytest.mark.parametrize("table", CLASSES)
def test_every_field_has_one_entry(table):
    fields = [f.name for f in dataclasses.fields(CLASSES[table]) if f.init]
    assert sorted(params.TABLES[table]) == sorted(fields)
    for name, p in params.TABLES[table].items():
        assert p.name == name and p.kind in params.KINDS and p.doc
        default = next(f.default for f in dataclasses.fields(CLASSES[table]) if f.name == name)
        assert (default is None) == p.optional or default is dataclasses.MISSING


@pytest.mark.parametrize("table", CLASSES)
def test_case_file_models_are_generated_from_the_table(table):
    from maglevsim.config.modal import MODAL_KEYS  # the [guideway] keys of user modal data

    model = MODELS[table]
    fields = {k: f for k, f in model.model_fields.items() if k not in MODAL_KEYS}
    assert list(fields) == list(params.TABLES[table])  # same keys, same order
    for name, field in fields.items():
        assert field.description == params.TABLES[table][name].allowed
    assert list(config.PresetOptions.model_fields) == list(params.PRESET_OPTIONS)


def test_per_magnet_fields_come_from_the_table():
    assert config.PER_MAGNET_FIELDS == params.PER_MAGNET_FIELDS == (
        "magnet_mass", "primary_stiffness", "primary_damping", "secondary_stiffness",
        "secondary_damping")


def _bad_values(p):
    """Values that the entry ``p`` does not allow (each refused on both paths)."""
    if p.kind == "float":
        out = [math.nan, math.inf, "1.0", True]
        if p.lo is not None:
            out.append(p.lo if p.lo_open else p.lo - 1.0)
        if p.hi is not None:
            out.append(p.hi if p.hi_open else p.hi + 1.0)
        return out
    if p.kind == "int":
        return [p.lo - 1, p.hi + 1, 1.5, True, "2"]
    if p.kind == "bool":
        return [1, "yes"]
    if p.kind == "choice":
        return [p.choices[0].upper(), 3]
    return [[math.nan], "1.0", [1.0, "a"]]


CASES = [(table, name, value) for table, entries in params.TABLES.items()
         for name, p in entries.items() for value in _bad_values(p)]


@pytest.mark.parametrize("table,name,value", CASES,
                         ids=[f"{t}.{n}={v!r}" for t, n, v in CASES])
def test_api_and_case_file_refuse_alike(table, name, value):
    base = ms.presets.cai_chen()
    part = {"vehicle": base.vehicle, "guideway": base.guideway, "solver": base.solver}[table]
    with pytest.raises(ParameterError) as api:
        dataclasses.replace(part, **{name: value})
    with pytest.raises(ParameterError) as toml:
        case_from_dict({"preset": "cai-chen", table: {name: value}})
    assert str(toml.value) == f"{table}.{api.value}"
    assert api.value.allowed == toml.value.allowed
    assert params.TABLES[table][name].allowed in api.value.allowed  # (+ a did-you-mean hint)
    assert api.value.name.startswith(name) and toml.value.name == f"{table}.{api.value.name}"


@pytest.mark.parametrize("table", CLASSES)
def test_allowed_values_pass_both_paths(table):
    base = ms.presets.cai_chen_corrected(2, 4)
    part = {"vehicle": base.vehicle, "guideway": base.guideway, "solver": base.solver}[table]
    d = base.to_dict()
    assert case_from_dict(d) == base
    assert dataclasses.replace(part) == part


def test_checks_store_canonical_counts_and_lists():
    v = ms.presets.cai_chen().vehicle
    w = dataclasses.replace(v, n_cars=2.0, n_magnets=2, magnet_positions=[5, 20])
    assert type(w.n_cars) is int and w.n_cars == 2
    assert w.magnet_positions == (5.0, 20.0)
    hash(w)  # a tuple, not a list: the frozen vehicle stays hashable


def test_param_words():
    assert params.VEHICLE["magnet_mass"].allowed == "a finite number > 0 (kg, per magnet)"
    assert params.GUIDEWAY["damping_ratio"].allowed == "a finite number >= 0 and < 1"
    assert params.GUIDEWAY["n_modes"].allowed == "an integer >= 1 and <= 200"
    assert params.SOLVER["dt"].allowed == ("a finite number > 0 (s; leave out for the automatic "
                                           "step)")
    assert params.GUIDEWAY["span_type"].allowed == "one of 'single', 'two-span'"
    with pytest.raises(ValueError, match="kind"):
        params.Param("x", "complex", "a bad kind")


# ------------------------------------------------------------------------------ origin, rename
def test_error_moves_in_one_call():
    err = ParameterError("n_modes", 0, "an integer >= 1")
    assert (err.name, err.param, err.file) == ("n_modes", "n_modes", None)
    opt = err.at("--modes")
    assert str(opt) == "--modes=0 is not allowed: expected an integer >= 1"
    assert (opt.param, opt.value, opt.allowed) == ("n_modes", 0, "an integer >= 1")
    inner = err.within("guideway")
    assert inner.name == "guideway.n_modes" and inner.param == "n_modes"
    filed = inner.in_file("a/case.toml")
    assert str(filed) == "a/case.toml: guideway.n_modes=0 is not allowed: expected an integer >= 1"
    assert filed.file == "a/case.toml" and filed.name == "guideway.n_modes"
    assert err.renamed({"speed": "--speed"}) is err
    assert err.renamed({"n_modes": "--modes"}, values={"n_modes": "0"}).value == "0"
    assert err.within("vehicle", {"n_modes": 0.0}).value == 0.0
    for e in (err, opt, filed, ParameterError("x", MISSING, "y")):
        back = pickle.loads(pickle.dumps(e))
        assert (type(back), str(back), back.name, back.param, back.file) == (
            type(e), str(e), e.name, e.param, e.file)


def test_case_file_error_knows_its_file_path_and_parameter(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('preset = "cai-chen"\n[vehicle]\nmagnet_mass = 0\n')
    with pytest.raises(ParameterError) as exc:
        load_case(path)
    e = exc.value
    assert (e.name, e.param, e.file, e.value) == ("vehicle.magnet_mass", "magnet_mass",
                                                   str(path), 0)
    assert str(e) == (f"{path}: vehicle.magnet_mass=0 is not allowed: expected a finite "
                      "number > 0 (kg, per magnet)")


def test_preset_shape_in_a_table_is_named_where_written():
    with pytest.raises(ParameterError, match=r"^vehicle\.n_cars=0 is not allowed"):
        case_from_dict({"preset": "cai-chen", "vehicle": {"n_cars": 0}})
    with pytest.raises(ParameterError, match=r"^preset_options\.n_magnets=1001 is not"):
        case_from_dict({"preset": "cai-chen", "preset_options": {"n_magnets": 1001}})


@pytest.mark.parametrize("args,line", [
    (["run", "--preset", "cai-chen", "--modes", "0", "--speed", "100"],
     "error: --modes=0 is not allowed: expected an integer >= 1 and <= 200"),
    (["sweep", "--preset", "cai-chen", "--damping-ratio", "1", "--speed", "10:20:2", "--out",
      "{tmp}/s.nc"], "error: --damping-ratio=1.0 is not allowed: expected a finite number >= 0 "
     "and < 1"),
])
def test_cli_names_the_option(args, line, tmp_path):
    res = CliRunner().invoke(cli, [a.format(tmp=tmp_path) for a in args])
    assert res.exit_code == 2
    assert res.stderr.splitlines() == [line]


def test_command_modules_share_only_common():
    pkg = Path(ms.__file__).parent / "cli"
    for path in pkg.glob("*.py"):
        if path.name in ("__init__.py", "common.py"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                # the commands share common and the per-kind writers of cli/output only
                assert node.module == "common" or (node.module or "").split(".")[0] == "output", \
                    f"{path.name} imports .{node.module}"
            if isinstance(node, ast.ImportFrom) and node.level == 2 and node.module:
                assert not node.module.startswith("cli"), path.name
