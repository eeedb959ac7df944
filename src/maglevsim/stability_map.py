"""The stability of a study's points: the spectral radius of each point's unit-to-unit map.

A study file with ``stability = true`` (:mod:`maglevsim.study`) gets, per point, the
spectral radius ``rho`` of the unit-to-unit map at the point's speed
(:func:`maglevsim.stability.monodromy.monodromy`), whether the periodic steady state is stable
(``rho < 1 - 1e-6``: :func:`maglevsim.stability.floquet.verdict_of`, the rule of
``maglevsim run`` and ``maglevsim stability --speed`` too) and its margin ``-ln(rho) / T_u``
(1/s: the decay rate of the slowest perturbation; negative: its growth). Over a grid of a
gain (or a span frequency) and the speed this is a stability map
(:func:`maglevsim.plotting.ems.plot_stability_map`). The map's Jacobian is built by
difference columns for small entry states and by ARPACK (the 6 largest multipliers) above
:data:`COLUMNS_UP_TO` states.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["STABILITY_FIELDS", "point_stability", "add_stability", "gain_speed_map",
           "ems_study", "COLUMNS_UP_TO"]

#: (name, units, long name) of the dataset variables a study with ``stability = true`` adds
STABILITY_FIELDS = (
    ("spectral_radius", "1", "spectral radius of the unit-to-unit map (rho < 1: stable)"),
    ("stable", "1", "1 if the periodic steady state is stable (rho < 1 - 1e-6: "
     "maglevsim.stability.floquet.verdict_of), else 0"),
    ("stability_margin", "1/s", "-ln(rho) / T_u: decay rate of the slowest perturbation "
     "(negative: growth rate)"),
)

#: entry states up to this size get every multiplier (difference columns); above, ARPACK's
#: 6 largest (a judgement of cost: 2 n + 1 unit periods against a few tens); the one number
#: is :data:`maglevsim.stability.periodic.COLUMNS_UP_TO` (a Result's stability chooses alike)
from .stability.floquet import verdict_of  # noqa: E402
from .stability.periodic import COLUMNS_UP_TO  # noqa: E402


def point_stability(case, coupling: str, speed: float) -> dict[str, float]:
    """``spectral_radius``, ``stable`` (1/0), ``stability_margin`` (1/s) and
    ``steady_state`` (1/0: the periodic steady state was found) of one point."""
    from .stability.monodromy import UnitMap, monodromy

    dt = None
    if getattr(case, "ems", None) is not None:
        from .solver import ems as control

        dt = control.default_step(case)[0] if case.solver.dt is None else case.solver.dt
    size = UnitMap(case, speed, coupling, dt=dt).size
    method = "columns" if size <= COLUMNS_UP_TO else "arnoldi"
    m = monodromy(case, speed, coupling, method=method, dt=dt)
    rho = m.spectral_radius
    return {"spectral_radius": rho, "stable": int(verdict_of(rho) == "stable"),
            "stability_margin": -m.rate if np.isfinite(m.rate) else -np.inf,
            "steady_state": int(m.converged)}


def add_stability(data: dict[str, Any], items: list, dims: tuple, shape: tuple,
                  progress=None) -> list[dict]:
    """Add :data:`STABILITY_FIELDS` over the study's grid to ``data`` (name -> (dims, array,
    attrs)); ``items`` the points' ``(case, coupling, speed)`` in grid order;
    ``progress(done, total)`` after each point. Returns the points' :func:`point_stability`."""
    rows = []
    for k, (c, cp, v) in enumerate(items):
        rows.append(point_stability(c, cp, v))
        if progress is not None:
            progress(k + 1, len(items))
    for name, units, long_name in STABILITY_FIELDS:
        arr = np.array([r[name] for r in rows],
                       dtype=np.int8 if name == "stable" else float).reshape(shape)
        data[name] = (dims, arr, {"units": units, "long_name": long_name})
    return rows


def gain_speed_map(preset, gain: str, values, speeds, coupling: str = "coupled") -> dict:
    """A stability map of an EMS preset over a controller gain and the speed.

    Parameters
    ----------
    preset : maglevsim.model.ems_presets.EmsPreset
    gain : {"kp", "kd", "current_gain", "ki"}
    values, speeds : sequences of float
        The gain's values and the speeds (m/s).

    Returns
    -------
    dict
        ``spectral_radius``, ``stability_margin`` (1/s), ``stable`` over (gain, speed),
        and ``margin_at_rest`` (1/s, the linear analysis standing on the span at the preset's
        position, :mod:`maglevsim.stability.ems`) over the gain.
    """
    from dataclasses import replace

    from .ems import EmsSuspension
    from .errors import check_choice, check_numbers
    from .stability import ems as L

    check_choice("gain", gain, L.GAINS)
    vals = check_numbers("values", values, 0.0, lo_open=True,
                         allowed="a non-empty list of gains > 0")
    sp = check_numbers("speeds", speeds, 0.0, lo_open=True,
                       allowed="a non-empty list of speeds > 0 (m/s)")
    rho = np.empty((len(vals), len(sp)))
    rest = np.empty(len(vals))
    base = preset.case()
    for i, g in enumerate(vals):
        ctrl = replace(preset.controller, **{gain: float(g)})
        case = replace(base, ems=EmsSuspension(preset.magnet, ctrl))
        rest[i] = L.analyse(L.linearise(preset.vehicle, preset.magnet, ctrl, preset.guideway,
                                        x_front=preset.x_front)).margin
        for j, v in enumerate(sp):
            rho[i, j] = point_stability(case, coupling, float(v))["spectral_radius"]
    unit = preset.guideway.unit_length / np.asarray(sp, dtype=float)
    with np.errstate(divide="ignore"):
        margin = -np.log(rho) / unit[None, :]
    return {"gain": gain, "values": np.asarray(vals, dtype=float),
            "speeds": np.asarray(sp, dtype=float), "spectral_radius": rho,
            "stability_margin": margin,
            "stable": np.vectorize(lambda r: verdict_of(r) == "stable")(rho).astype(np.int8),
            "margin_at_rest": rest}


def ems_study(study, items: list, progress=None):
    """The dataset of a study whose cases have EMS magnets (``[ems]``): each point's
    :data:`STABILITY_FIELDS` (the steady-state driver of a study runs the passive model, so
    EMS points get only the stability of their periodic steady state), over the study's
    dimensions, with v_c and the span length of each point.

    Raises
    ------
    ParameterError
        Without ``stability = true``, or with ``[limits]`` / ``[optimum]`` (they need the
        steady-state results).
    """
    import json

    import xarray as xr

    from .errors import MISSING, ParameterError
    from .study_data import axis_coords, study_attrs

    if not study.stability:
        raise ParameterError("stability", MISSING, "true for a study of EMS cases ([ems]): "
                             "their points get the stability of the periodic steady state "
                             "(the study's steady-state runs are the passive model's)")
    if study.limits or study.optimum:
        raise ParameterError("limits", json.dumps(study.limits), "no [limits] or [optimum] "
                             "in a study of EMS cases (they need steady-state results)")
    dims, shape = study.dims, study.shape
    coords = axis_coords(study)
    data: dict[str, Any] = {}
    rows = add_stability(data, items, dims, shape, progress)
    data["steady_state"] = (dims, np.array([r["steady_state"] for r in rows], dtype=np.int8)
                            .reshape(shape), {"units": "1", "long_name": "1 if the periodic "
                                              "steady state was found (the fixed point of "
                                              "the unit-to-unit map)"})
    for name, units, long_name, fn in (
            ("critical_speed", "m/s", "first critical speed v_c",
             lambda c: c.guideway.critical_speed),
            ("span_length", "m", "span length L", lambda c: c.guideway.span_length)):
        data[name] = (dims, np.array([float(fn(c)) for c, _, _ in items]).reshape(shape),
                      {"units": units, "long_name": long_name})
    if "speed" not in [a.name for a in study.axes]:
        data["speed"] = (dims, np.array([v for _, _, v in items]).reshape(shape),
                         {"units": "m/s", "long_name": "vehicle speed v"})
    attrs = study_attrs(study, f"maglevsim study (EMS stability): {study.name or 'study'}, "
                               f"{study.n_points} points", limits="{}", optimum="{}", ems=1)
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)
