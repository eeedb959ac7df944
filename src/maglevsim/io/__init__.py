"""Result files of every kind: xarray Datasets and netCDF-4 files (the ``h5netcdf`` engine).

:func:`save` and :func:`load` take every kind this package writes; :mod:`.steady` holds them
and the steady-state run and sweep files, :mod:`.rough`, :mod:`.passage` and :mod:`.modal` the
other kinds' layouts. The names of :mod:`.steady` are offered here (``maglevsim.io.save``).
"""

from __future__ import annotations

from .steady import (
                     ENGINE,
                     FORMAT,
                     NONFINITE_OK,
                     ResultFileError,
                     bridge_to_xarray,
                     check_dataset,
                     ems_to_xarray,
                     from_xarray,
                     load,
                     load_ems,
                     load_passage_bridge,
                     result_from_xarray,
                     result_to_xarray,
                     save,
                     save_bridge,
                     save_ems,
                     save_passage_bridge,
                     sweep_from_xarray,
                     sweep_to_xarray,
                     to_xarray,
                     write_netcdf,
)

__all__ = ["FORMAT", "ENGINE", "NONFINITE_OK", "ResultFileError", "check_dataset",
           "result_to_xarray", "result_from_xarray", "sweep_to_xarray",
           "sweep_from_xarray", "to_xarray", "from_xarray", "save", "write_netcdf",
           "load", "bridge_to_xarray", "save_bridge", "ems_to_xarray", "save_ems",
           "load_ems", "save_passage_bridge", "load_passage_bridge"]
