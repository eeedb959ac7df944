"""A single passage's results as files: an xarray Dataset / netCDF file and CSV tables.

:func:`passage_to_xarray` lays out a :class:`~maglevsim.runs.passage.PassageResult`: the vehicle's
histories on ``time`` (as :func:`maglevsim.io.result_to_xarray` does for a steady run), the
per-unit peaks on ``(unit, obs)`` (a single span has one observation point: the second is
NaN) and each unit's modal history as ``unit<u>_modal`` on ``(unit<u>_mode, unit<u>_time)``
(the layout of ``Result.unit_modal`` / ``unit_time``, per unit since units differ in modes and
record length). Written by :func:`maglevsim.io.write_netcdf` (atomic). Imports xarray.
:func:`passage_bridge_to_xarray` lays out a passage's bridge quantities
(:class:`maglevsim.bridge.PassageBridge`, ``bridge.nc``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

__all__ = ["passage_to_xarray", "save_passage", "peaks_csv", "passage_histories_csv",
           "passage_bridge_to_xarray"]


def passage_to_xarray(res):
    """The Dataset of a :class:`~maglevsim.runs.passage.PassageResult` (SI units in attributes)."""
    import xarray as xr

    from .._version import __version__
    from ..config.case import case_to_toml

    n_obs = max(u.obs_xi.size for u in res.units)
    nu = len(res.units)

    def per_unit(get) -> np.ndarray:
        out = np.full((nu, n_obs), np.nan)
        for i, u in enumerate(res.units):
            v = np.asarray(get(u), float)
            out[i, :v.size] = v
        return out

    def var(dims, data, units, long_name):
        return xr.Variable(dims, np.asarray(data), {"units": units, "long_name": long_name})

    data = {
        "position": var(("time",), res.position, "m", "front magnet position"),
        "speed": var(("time",), res.speed, "m/s", "front magnet speed"),
        "accel": var(("time",), res.accel, "m/s^2", "acceleration of the speed profile"),
        "dt": var(("time",), res.dt, "s", "step taken from the sample"),
        "displacement": var(("dof", "time"), res.displacement, "m", "vehicle displacements"),
        "velocity": var(("dof", "time"), res.velocity, "m/s", "vehicle velocities"),
        "acceleration": var(("dof", "time"), res.acceleration, "m/s^2",
                            "vehicle accelerations"),
        "magnet_force": var(("magnet", "time"), res.magnet_force, "N",
                            "force of each magnet on the guideway, upward positive"),
        "guideway_input": var(("magnet", "time"), res.guideway_input, "m",
                              "guideway displacement under each magnet"),
        "unit_start": var(("unit",), [u.start for u in res.units], "m",
                          "first support of each unit"),
        "span_length": var(("unit",), [u.guideway.span_length for u in res.units], "m",
                           "span length of each unit"),
        "obs_xi": var(("unit", "obs"), per_unit(lambda u: u.obs_xi), "1",
                      "observation points, span lengths"),
        "max_deflection": var(("unit", "obs"), per_unit(lambda u: u.max_deflection), "m",
                              "peak |deflection| at each observation point"),
        "peak_time": var(("unit", "obs"), per_unit(lambda u: u.peak_time), "s",
                         "time of the peak"),
        "static_deflection": var(("unit",), [u.static_deflection for u in res.units], "m",
                                 "y_m = W L^3 / (48 EI) of each unit"),
        "released_at": var(("unit",), [u.released_at for u in res.units], "s",
                           "time the rear magnet had left the unit"),
    }
    for u in res.units:
        k = u.index
        data[f"unit{k}_modal"] = var((f"unit{k}_mode", f"unit{k}_time"), u.unit_modal, "m",
                                     f"modal coordinates of unit {k}")
        data[f"unit{k}_modal_velocity"] = var((f"unit{k}_mode", f"unit{k}_time"),
                                              u.unit_modal_velocity, "m/s",
                                              f"modal velocities of unit {k}")
    coords = {"time": ("time", res.time, {"units": "s"}),
              "dof": ("dof", list(res.dof_labels)), "unit": ("unit", np.arange(nu))}
    for u in res.units:
        coords[f"unit{u.index}_time"] = (f"unit{u.index}_time", u.unit_time, {"units": "s"})
    attrs = {"kind": "passage", "maglevsim_version": __version__, "coupling": res.coupling,
             "case": (res.case.to_toml() if hasattr(res.case, "to_toml")  # a RigidCase
                      else case_to_toml(res.case)),
             "profile": json.dumps({k: v for k, v in vars(res.profile).items()}),
             "units": json.dumps([{"span_type": u.guideway.span_type,
                                   "span_length": u.guideway.span_length,
                                   "bending_stiffness": u.guideway.bending_stiffness,
                                   "mass_per_length": u.guideway.mass_per_length,
                                   "n_modes": u.guideway.n_modes,
                                   "damping_ratio": u.guideway.damping_ratio,
                                   "damping_model": u.guideway.damping_model}
                                  for u in res.units]),
             "approach": res.viaduct.approach, "exit": res.viaduct.exit}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def save_passage(res, path: str | os.PathLike) -> Path:
    """Write :func:`passage_to_xarray` of ``res`` to the netCDF file ``path`` (atomic)."""
    from .steady import write_netcdf

    return write_netcdf(passage_to_xarray(res), path)


def _csv(columns: list[tuple[str, np.ndarray]]) -> str:
    def cell(x: object) -> str:
        if isinstance(x, (float, np.floating)):
            return "" if np.isnan(x) else repr(float(x))
        return str(x)

    lines = [",".join(name for name, _ in columns)]
    n = len(columns[0][1])
    for i in range(n):
        lines.append(",".join(cell(c[i]) for _, c in columns))
    return "\n".join(lines) + "\n"


def peaks_csv(res) -> str:
    """One row per unit and observation point: ``unit, start_m, span_type, span_length_m,
    xi, max_deflection_m, max_deflection_ratio, peak_time_s``."""
    rows = res.peaks()
    keys = [("unit", "unit"), ("start", "start_m"), ("span_type", "span_type"),
            ("span_length", "span_length_m"), ("xi", "xi"),
            ("max_deflection", "max_deflection_m"),
            ("max_deflection_ratio", "max_deflection_ratio"), ("peak_time", "peak_time_s")]
    cols = [(name, np.array([r[k] for r in rows], dtype=object)) for k, name in keys]
    return _csv(cols)


def passage_histories_csv(res) -> str:
    """The vehicle's histories: ``time_s, position_m, speed_m_s``, each car body's and magnet's
    (a rigid contact's: ``contact<j>``) acceleration (``<dof>_acc_m_s2``), full precision."""
    cols = [("time_s", res.time), ("position_m", res.position), ("speed_m_s", res.speed)]
    for lab, row in zip(res.dof_labels, res.acceleration, strict=True):
        if lab.startswith(("car", "magnet", "contact")):  # contact: a rigid contact's
            cols.append((f"{lab}_acc_m_s2", row))
    return _csv([(n, np.asarray(c, float)) for n, c in cols])


# ------------------------------------------------------------ bridge quantities of a passage
def passage_bridge_to_xarray(bridge, *, histories: bool = False):
    """The Dataset of a :class:`~maglevsim.bridge.PassageBridge` (``maglevsim_kind`` =
    ``"PassageBridge"``; read back by :func:`maglevsim.io.load_passage_bridge`).

    Layout (SI units in the attributes; signs: :mod:`maglevsim.bridge.beam`):

    * on ``point`` (every evaluation point of every unit): ``point_unit``, ``point_x`` (along
      the unit), ``point_x_global`` (along the viaduct) and the envelopes ``<q>_max``,
      ``<q>_min`` of ``deflection, slope, moment, shear, acceleration``, with
      ``<q>_static_max``, ``<q>_static_min``, ``<q>_daf`` (not for the acceleration);
    * on ``support_row`` (every support of every unit): ``support_unit``, ``support_index``,
      ``support_x``, ``support_x_global``, ``reaction_max``, ``reaction_min``,
      ``reaction_t_max``, ``reaction_t_min``, ``reaction_static_max``,
      ``reaction_static_min``, ``reaction_daf``;
    * on ``unit`` (the evaluated units): the per-unit peaks table (``to_dataframe("peaks")``:
      DAFs, maxima with their x and time, static maxima, margins ``margin_<check>``);
    * per unit k: its reactions' history ``unit<k>_reactions`` on ``(unit<k>_support,
      unit<k>_time)``; with ``histories=True`` also ``unit<k>_<q>`` on ``(unit<k>_x,
      unit<k>_time)`` for every quantity (large: points x samples per quantity; recomputed
      from ``passage.nc`` by :func:`maglevsim.bridge.passage_quantities` otherwise);
    * attributes: ``summary_json`` (:meth:`PassageBridge.summary`), ``checks_json`` (the
      checks with their sources), ``static_correction``, ``histories``, the case.
    """
    import xarray as xr

    from .._version import __version__
    from ..bridge import HISTORIES
    from ..bridge.beam import QUANTITIES
    from .steady import FORMAT, _common_attrs

    def var(dims, data, units, long_name):
        return xr.Variable(dims, np.asarray(data), {"units": units, "long_name": long_name})

    env = bridge.to_dataframe("envelope")
    data = {"point_unit": var(("point",), env["unit"].to_numpy(), "", "unit of the point"),
            "point_x": var(("point",), env["x"].to_numpy(), "m", "position along its unit"),
            "point_x_global": var(("point",), env["x_global"].to_numpy(), "m",
                                  "position along the viaduct")}
    for q, u in HISTORIES.items():
        data[f"{q}_max"] = var(("point",), env[f"{q}_max"].to_numpy(), u, f"max of {q}")
        data[f"{q}_min"] = var(("point",), env[f"{q}_min"].to_numpy(), u, f"min of {q}")
        if q in QUANTITIES:
            for k, what in (("static_max", "static max"), ("static_min", "static min")):
                data[f"{q}_{k}"] = var(("point",), env[f"{q}_{k}"].to_numpy(), u,
                                       f"{what} of {q} under the same train")
            data[f"{q}_daf"] = var(("point",), env[f"{q}_daf"].to_numpy(), "1",
                                   f"dynamic amplification of {q}")
    rea = bridge.to_dataframe("reactions")
    for col, units, name in (("unit", "", "unit of the support"),
                             ("support", "", "support index within the unit"),
                             ("x", "m", "support position along its unit"),
                             ("x_global", "m", "support position along the viaduct")):
        key = "support_index" if col == "support" else f"support_{col}"
        data[key] = var(("support_row",), rea[col].to_numpy(), units, name)
    for col, units in (("max", "N"), ("min", "N"), ("t_max", "s"), ("t_min", "s"),
                       ("static_max", "N"), ("static_min", "N"), ("daf", "1")):
        data[f"reaction_{col}"] = var(("support_row",), rea[col].to_numpy(), units,
                                      f"support reaction (upward): {col}")
    peaks = bridge.to_dataframe("peaks")
    p_units = peaks.attrs["units"]
    for col in peaks.columns:
        if col == "unit":
            continue
        values = peaks[col].to_numpy()
        if col == "span_type":
            values = values.astype(str)
        data[col] = var(("unit",), values, p_units.get(col, ""), f"per unit: {col}")
    coords: dict[str, tuple] = {"unit": ("unit", peaks["unit"].to_numpy())}
    for ub in bridge.units:
        k = ub.index
        coords[f"unit{k}_time"] = (f"unit{k}_time", ub.time, {"units": "s"})
        coords[f"unit{k}_support"] = (f"unit{k}_support", ub.supports, {"units": "m"})
        data[f"unit{k}_reactions"] = var((f"unit{k}_support", f"unit{k}_time"),
                                         ub.history.reactions, "N",
                                         f"support reactions of unit {k} (upward)")
        if histories:
            coords[f"unit{k}_x"] = (f"unit{k}_x", ub.x, {"units": "m"})
            for q, u in HISTORIES.items():
                data[f"unit{k}_{q}"] = var((f"unit{k}_x", f"unit{k}_time"),
                                           ub.history.get(q), u, f"{q} of unit {k}")
    case = bridge.passage.case
    if hasattr(case, "to_toml"):  # a rigid-contact vehicle's RigidCase: no [guideway]
        attrs = {"maglevsim_kind": "PassageBridge", "maglevsim_format": FORMAT,
                 "maglevsim_version": __version__, "case_name": case.name,
                 "case_toml": case.to_toml()}
    else:
        attrs = _common_attrs("PassageBridge", case)
    attrs.update(summary_json=json.dumps(bridge.summary()),
                 checks_json=json.dumps([{"name": c.name, "quantity": c.quantity,
                                          "limit_kind": c.limit_kind, "value": c.value,
                                          "units": c.units, "source": c.source}
                                         for c in bridge.checks]),
                 static_correction=int(bridge.static_correction), histories=int(histories),
                 coupling=bridge.passage.coupling, approach=float(bridge.passage.viaduct.approach),
                 exit=float(bridge.passage.viaduct.exit),
                 title="maglevsim bridge quantities of a single passage")
    return xr.Dataset(data, coords=coords, attrs=attrs)

