"""User modal data inside result files: a netCDF file of a modal-data case is self-contained.

A :class:`~maglevsim.Result` (or sweep) of a case whose guideway is user modal data
(:class:`maglevsim.model.modal_data.ModalGuideway`) carries, besides its ``case_toml`` (which names
the data file and its SHA-256, :func:`maglevsim.config.case_to_toml`), the data themselves:

==========================  ==================================  =====  ========================
variable                    dimensions                          units  what
==========================  ==================================  =====  ========================
``modal_data_x``            (modal_data_point,)                 m      sample positions
``modal_data_shapes``       (modal_data_mode, modal_data_point) 1      shapes, normalised
                                                                       (1/L) int phi^2 dx = 1
``modal_data_frequency``    (modal_data_mode,)                  Hz     natural frequencies
``modal_data_damping``      (modal_data_mode,)                  1      modal damping ratios
==========================  ==================================  =====  ========================

:func:`maglevsim.io.load` rebuilds the case from them (the data file need not exist any more)
bit for bit: the stored shapes are the ones the run used (float64).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.modal_data import ModalGuideway

__all__ = ["modal_variables", "modal_arrays", "VARIABLES"]

#: variable name -> (key of the arrays, dimensions, units, long name)
VARIABLES = {
    "modal_data_x": ("x", ("modal_data_point",), "m", "user modal data: sample positions"),
    "modal_data_shapes": ("shapes", ("modal_data_mode", "modal_data_point"), "1",
                          "user modal data: mode shapes, (1/L) integral phi^2 dx = 1"),
    "modal_data_frequency": ("frequencies", ("modal_data_mode",), "Hz",
                             "user modal data: natural frequencies"),
    "modal_data_damping": ("damping", ("modal_data_mode",), "1",
                           "user modal data: modal damping ratios"),
}


def modal_variables(case) -> dict[str, Any]:
    """The variables of :data:`VARIABLES` (``xarray.Variable``) for ``case``'s guideway, or
    ``{}`` when it is not user modal data."""
    gw = case.guideway
    if not isinstance(gw, ModalGuideway):
        return {}
    import xarray as xr

    values = {"x": gw.sample_x, "shapes": gw.sample_shapes, "frequencies": gw.frequencies,
              "damping": gw.modal_damping}
    return {name: xr.Variable(dims, np.asarray(values[key], dtype=np.float64),
                              attrs={"units": units, "long_name": long})
            for name, (key, dims, units, long) in VARIABLES.items()}


def modal_arrays(ds) -> dict[str, np.ndarray] | None:
    """The arrays of :data:`VARIABLES` in the dataset ``ds`` (keys ``x``, ``shapes``,
    ``frequencies``, ``damping``), or ``None`` when it has none. Their sizes and values are
    checked when the guideway is rebuilt
    (:func:`maglevsim.model.modal_data.rebuild_modal_guideway`)."""
    if not any(name in ds.variables for name in VARIABLES):
        return None
    from ..errors import MISSING, ParameterError

    out = {}
    for name, (key, dims, _, _) in VARIABLES.items():
        var = ds.variables.get(name)
        if var is None or tuple(var.dims) != dims:
            raise ParameterError(name, MISSING if var is None else f"<over {var.dims}>",
                                 f"a variable over ({', '.join(dims)}): the user modal data "
                                 "of the case")
        out[key] = np.asarray(var.values, dtype=np.float64)
    return out
