"""Case changes that need no case-file schema: the shipped default case, and the shape and
numerical overrides of the command line (``--cars``, ``--magnets``, ``--modes``, ...).

Kept apart from :mod:`maglevsim.config` (which builds its pydantic models at import) so that
``maglevsim run`` of the shipped default case starts without pydantic: the shipped file is
known to be valid (``tests/test_config.py`` checks that :func:`default_case` equals
:func:`maglevsim.config.case.load_case` of it), so it is read with :mod:`tomllib` and built with
the same constructors, which check every value.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..model import params, presets
from ..model.case import Case, SolverSettings
from ..model.guideway import Guideway
from ..model.params import PER_MAGNET_FIELDS
from ..model.vehicle import Vehicle

__all__ = ["apply_overrides", "default_case", "default_case_path"]

#: the keys of the shipped default case file (anything else: read it with maglevsim.config)
_PLAIN_KEYS = {"name", "vehicle", "guideway", "solver"}


def default_case_path() -> Path:
    """Path of the shipped default case file ``maglevsim/data/cases/default.toml``."""
    return Path(str(resources.files("maglevsim").joinpath("data", "cases", "default.toml")))


def default_case() -> Case | None:
    """The shipped default case (``data/cases/default.toml``), read without the case-file
    schema (tomllib and the constructors: no pydantic at start-up); ``None`` for a file with
    other keys than ``name``, ``vehicle``, ``guideway``, ``solver`` (a preset with options,
    say), which the caller reads with :func:`maglevsim.config.case.load_case` instead.

    >>> from maglevsim import config
    >>> default_case() == config.load_case(default_case_path())
    True
    """
    path = default_case_path()
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    if not set(doc) <= _PLAIN_KEYS or not isinstance(doc.get("vehicle"), dict) \
            or not isinstance(doc.get("guideway"), dict):
        return None
    return Case(vehicle=Vehicle(**doc["vehicle"]), guideway=Guideway(**doc["guideway"]),
                solver=SolverSettings(**doc.get("solver", {})), name=str(doc.get("name", "")))


def _preset_reading(case: Case) -> tuple[str | None, str]:
    """The preset ``case`` is (or ``None``) and its reading of Table 1 (``table1``)."""
    if case.name not in presets.PRESETS:
        return None, "per-car"
    v, g = case.vehicle, case.guideway
    for table1 in params.TABLE1_READINGS:
        try:
            rebuilt = presets.get(case.name, n_cars=v.n_cars, n_magnets=v.n_magnets,
                                  guideway=g.span_type, n_modes=g.n_modes,
                                  damping_ratio=g.damping_ratio,
                                  damping_model=g.damping_model, pitch=v.pitch,
                                  solver=case.solver, table1=table1)
        except ParameterError:  # pragma: no cover - the case is valid, so is its preset
            return None, "per-car"
        if rebuilt == case:
            return case.name, table1
    return None, "per-car"



def apply_overrides(case: Case, *, n_cars: int | None = None, n_magnets: int | None = None,
                    guideway: str | None = None, n_modes: int | None = None,
                    damping_ratio: float | None = None, dt: float | None = None) -> Case:
    """A copy of ``case`` with the shape and numerical settings changed (``None``: unchanged).

    Changing the number of magnets keeps each car's totals constant, as the presets do
    (:mod:`maglevsim.presets`): if ``case`` is an unmodified preset (its name is a preset's
    and it equals that preset built with its own shape), the preset is rebuilt with the new
    ``n_cars``, ``n_magnets`` and ``guideway``. Otherwise the per-magnet values (magnet mass,
    primary and secondary stiffness and damping) are divided by ``n_magnets / old n_magnets``,
    so the car's magnet mass, its suspension constants and its heave frequencies (Eq. 5) stay
    what they were; the intercar k_v, c_v are not scaled. A case that places its magnets
    explicitly (``magnet_positions``) cannot change its number of magnets this way.

    Parameters
    ----------
    case : Case
    n_cars, n_magnets : int, optional
        Cars M and magnets per car N.
    guideway : {"single", "two-span"}, optional
        Span type of the guideway unit.
    n_modes : int, optional
        Modes per unit.
    damping_ratio : float, optional
        Guideway damping ratio, in [0, 1).
    dt : float, optional
        Fixed step, s (``case.solver.dt``).

    Returns
    -------
    Case

    Raises
    ------
    ParameterError
        Named after the keyword (``n_modes=0 is not allowed: ...``).

    Examples
    --------
    >>> case = presets.cai_chen(n_magnets=8).with_vehicle(car_body_mass=40000.0)
    >>> new = apply_overrides(case, n_magnets=4)
    >>> new.vehicle.magnet_mass * 4 == case.vehicle.magnet_mass * 8, new.vehicle.car_body_mass
    (True, 40000.0)
    """
    if type(case.guideway).__name__ == "ModalGuideway":  # user modal data: the file's modes
        for key, value in (("n_modes", n_modes), ("damping_ratio", damping_ratio),
                           ("guideway", guideway)):
            if value is not None and not (key == "guideway"
                                          and value == case.guideway.span_type):
                raise ParameterError(key, value, "no value for a guideway of user modal data "
                                     "(its modes, damping and span type are the case file's "
                                     "guideway.modal_data and its options: change those)")
    v = case.vehicle
    shape = params.PRESET_OPTIONS
    n_cars = shape["n_cars"].check(n_cars) if n_cars is not None else None
    n_magnets = shape["n_magnets"].check(n_magnets) if n_magnets is not None else None
    guideway = shape["guideway"].check(guideway) if guideway is not None else None
    shape_changed = ((n_cars is not None and n_cars != v.n_cars)
                     or (n_magnets is not None and n_magnets != v.n_magnets)
                     or (guideway is not None and guideway != case.guideway.span_type))
    preset, table1 = _preset_reading(case) if shape_changed else (None, "per-car")
    if preset is not None:
        g = case.guideway
        case = presets.get(preset, n_cars=n_cars or v.n_cars, n_magnets=n_magnets or v.n_magnets,
                           guideway=guideway or g.span_type, n_modes=g.n_modes,
                           damping_ratio=g.damping_ratio, damping_model=g.damping_model,
                           pitch=v.pitch, solver=case.solver, table1=table1)
    elif shape_changed:
        changes: dict[str, Any] = {}
        if n_cars is not None:
            changes["n_cars"] = n_cars
        if n_magnets is not None and n_magnets != v.n_magnets:
            if v.magnet_positions is not None:
                raise ParameterError(
                    "n_magnets", n_magnets,
                    f"{v.n_magnets} (the case places its magnets with vehicle.magnet_positions)")
            changes["n_magnets"] = n_magnets
            for key in PER_MAGNET_FIELDS:
                changes[key] = getattr(v, key) * v.n_magnets / n_magnets
        case = case.with_vehicle(**changes)
        if guideway is not None:
            case = case.with_guideway(span_type=guideway)
    gw_changes: dict[str, Any] = {}
    if n_modes is not None:
        gw_changes["n_modes"] = n_modes
    if damping_ratio is not None:
        model = case.guideway.damping_model
        if model not in ("modal", "viscous"):  # its ratios come from its own fields
            raise ParameterError("damping_ratio", damping_ratio,
                                 f"no damping ratio for guideway.damping_model = {model!r} "
                                 "(its ratios come from rayleigh_frequencies/rayleigh_ratios "
                                 "or damping_table: change those, or use 'modal')")
        gw_changes["damping_ratio"] = damping_ratio
    if gw_changes:
        case = case.with_guideway(**gw_changes)
    if dt is not None:
        case = case.with_solver(dt=dt)
    return case
