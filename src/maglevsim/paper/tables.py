"""The data behind every figure of ``maglevsim reproduce``: CSV tables and one netCDF file.

:func:`figure_tables` gives, per figure, the columns drawn (SI units, named in the header);
:func:`write_csvs` writes them next to the figures (``fig3.csv`` beside ``fig3.png``);
:func:`study_dataset` holds a whole study (Fig. 3 and 5 sweeps, the Fig. 7 peak-to-peak
values with and without the intercar restraint, the lines of Figs. 8-9, the readings of
Fig. 3 and the units from rest) for :func:`maglevsim.io.write_netcdf`.
"""

from __future__ import annotations

import io as _io
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..files import atomic_write
from .claims import N_HARMONICS, line_powers

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

    from .reproduce import Study

__all__ = ["figure_tables", "write_csvs", "study_dataset"]


def _long(results: dict, key: str, series) -> tuple[list[str], np.ndarray]:
    rows = []
    for k, res in results.items():
        t, y = series(res)
        rows.append(np.column_stack([np.full(t.size, float(k)), t, y]))
    return [key, "time_s"], np.vstack(rows) if rows else np.empty((0, 3))


def figure_tables(study: Study) -> dict[str, tuple[list[str], np.ndarray]]:
    """figure name -> (column names with units, values (n_rows, n_columns))."""
    from .reproduce import deflection_history

    out: dict[str, tuple[list[str], np.ndarray]] = {}
    if study.fig3:
        cols, data = ["speed_ratio"], []
        first = next(iter(study.fig3.values()))
        data.append(first.speed_ratio)
        for (gw, coupling), sw in study.fig3.items():
            for k, xi in enumerate(float(x) for x in sw.obs_xi):
                cols.append(f"Y_g_{gw}_xi{xi:g}_{coupling}")
                data.append(sw.max_deflection_ratio[:, k])
            cols += [f"max_magnet_acceleration_m_s2_{gw}_{coupling}",
                     f"max_car_acceleration_m_s2_{gw}_{coupling}"]
            data += [sw.max_magnet_acceleration, sw.max_car_acceleration]
        out["fig3"] = (cols, np.column_stack(data))
    if study.fig3_variants:
        ran = [r for r in study.fig3_variants if r.ran]
        cols = ["speed_ratio"]
        data = [ran[0].speed_ratio]
        for r in ran:
            cols += [f"Y_g_coupled[{r.name}]", f"Y_g_uncoupled[{r.name}]"]
            data += [r.coupled, r.uncoupled]
        out["fig3-readings"] = ([c.replace(",", ";") for c in cols], np.column_stack(data))
    if study.fig4:
        c, d = _long(study.fig4, "n_magnets", deflection_history)
        out["fig4"] = (c + ["midspan_deflection_m"], d)
    if study.fig5:
        first = next(iter(study.fig5.values()))
        out["fig5"] = (["speed_m_s"] + [f"max_midspan_deflection_m_N{n}" for n in study.fig5],
                       np.column_stack([first.speed] + [sw.max_deflection[:, 0]
                                                        for sw in study.fig5.values()]))
    if study.fig6:
        c, d = _long(study.fig6, "n_cars", deflection_history)
        out["fig6"] = (c + ["midspan_deflection_m"], d)
        c, d = _long(study.fig6, "n_cars",
                     lambda r: (r.time - r.time[0], r.car_acceleration[0]))
        out["fig7"] = (c + ["car1_acceleration_m_s2"], d)
    plan: list[tuple[str, dict, str, Callable[[float], float]]] = [
        ("fig8", study.psd_cars, "n_cars",
         lambda k: study.settings.speed / study.fig6[int(k)].case.guideway.span_length),
        ("fig9", study.psd_speeds, "speed_m_s",
         lambda k: k / study.fig9[k].case.guideway.span_length)]
    for name, spectra, key, f0 in plan:
        rows = []
        for k, sp in spectra.items():
            p = line_powers(sp, f0(k), N_HARMONICS)
            p = p[0] if p.ndim > 1 else p
            h = np.arange(1, N_HARMONICS + 1)
            rows.append(np.column_stack([np.full(h.size, float(k)), h, h * f0(k), p,
                                         p / sp.resolution,
                                         np.full(h.size, sp.resolution)]))
        if rows:
            out[name] = ([key, "harmonic", "frequency_Hz", "line_mean_square_g2",
                          "psd_g2_per_Hz", "resolution_Hz"], np.vstack(rows))
    return out


def write_csvs(study: Study, out_dir: Path, suffix: str = "") -> list[Path]:
    """Write each figure's table as ``<fig><suffix>.csv`` into ``out_dir``."""
    paths = []
    for name, (cols, data) in figure_tables(study).items():
        buf = _io.StringIO()
        np.savetxt(buf, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
        paths.append(atomic_write(out_dir / f"{name}{suffix}.csv", buf.getvalue()))
    return paths


def study_dataset(study: Study) -> xr.Dataset:
    """The numbers of a study as one Dataset (SI units in each variable's ``units``)."""
    import xarray as xr

    ds = xr.Dataset(attrs={"preset": study.preset, "table1": study.table1,
                           "title": "maglevsim reproduction of Cai & Chen"})
    if study.fig3:
        first = next(iter(study.fig3.values()))
        ds = ds.assign_coords(speed_ratio=("speed_ratio", first.speed_ratio))
        for (gw, coupling), sw in study.fig3.items():
            for k, xi in enumerate(float(x) for x in sw.obs_xi):
                ds[f"fig3_Y_g_{gw}_xi{xi:g}_{coupling}"] = xr.DataArray(
                    sw.max_deflection_ratio[:, k], dims="speed_ratio", attrs={"units": "1"})
            ds[f"fig3_max_magnet_acceleration_{gw}_{coupling}"] = xr.DataArray(
                sw.max_magnet_acceleration, dims="speed_ratio", attrs={"units": "m/s^2"})
            ds[f"fig3_max_car_acceleration_{gw}_{coupling}"] = xr.DataArray(
                sw.max_car_acceleration, dims="speed_ratio", attrs={"units": "m/s^2"})
    if study.fig3_variants:
        rows = study.fig3_variants
        ds = ds.assign_coords(variant=("variant", [r.name for r in rows]))
        ds["variant_note"] = xr.DataArray([r.note for r in rows], dims="variant")
        ds["variant_Y_g_coupled"] = xr.DataArray(np.array([r.coupled for r in rows]),
                                                 dims=("variant", "speed_ratio"),
                                                 attrs={"units": "1"})
        ds["variant_Y_g_uncoupled"] = xr.DataArray(np.array([r.uncoupled for r in rows]),
                                                   dims=("variant", "speed_ratio"),
                                                   attrs={"units": "1"})
    if study.spans_from_rest is not None:
        units, steady = study.spans_from_rest
        ds["units_from_rest"] = xr.DataArray(units, dims="speed_ratio", attrs={"units": "1"})
        ds["steady_from_rest"] = xr.DataArray(steady.astype(np.int8), dims="speed_ratio")
    if study.fig5:
        first = next(iter(study.fig5.values()))
        ds = ds.assign_coords(fig5_speed=("fig5_speed", first.speed),
                              n_magnets=("n_magnets", list(study.fig5)))
        ds["fig5_max_midspan_deflection"] = xr.DataArray(
            np.array([sw.max_deflection[:, 0] for sw in study.fig5.values()]),
            dims=("n_magnets", "fig5_speed"), attrs={"units": "m"})
    if study.fig6:
        ds = ds.assign_coords(n_cars=("n_cars", list(study.fig6)))
        ds["fig7_peak_to_peak"] = xr.DataArray(
            [float(r.car_acceleration_peak_to_peak[0]) for r in study.fig6.values()],
            dims="n_cars", attrs={"units": "m/s^2", "long_name": "car 1, last steady period"})
        if study.fig6_no_kv:
            ds["fig7_peak_to_peak_kv0"] = xr.DataArray(
                [float(r.car_acceleration_peak_to_peak[0]) for r in study.fig6_no_kv.values()],
                dims="n_cars", attrs={"units": "m/s^2", "long_name": "the same, k_v = 0"})
    return ds
