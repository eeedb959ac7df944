"""Speed sweeps: :func:`sweep` runs :func:`maglevsim.simulate` at each of a list of speeds.

A sweep keeps, for every speed, the summary metrics of the steady-state passage (peak guideway
deflections, car-body and magnet accelerations, cost counters) in a :class:`SweepResult`:
arrays over speed, the case and the coupling scheme, no live models.

Execution
---------
Serially (``workers=1``, the default), in a process pool of ``workers`` spawned processes (a
script must then guard its top level with ``if __name__ == "__main__":``) or on a Dask
scheduler: :mod:`maglevsim.batch.runner`, bit for bit the serial result in every case.

Checkpoints
-----------
With ``checkpoint=DIR`` every finished point is written to ``DIR`` as one small JSON file,
and a rerun with the same directory computes only the points not there
(:mod:`maglevsim.batch.points` says how files are named, checked and distrusted).

Examples
--------
>>> import numpy as np, maglevsim as ms
>>> from maglevsim.batch.sweep import sweep
>>> case = ms.presets.cai_chen(n_modes=3)
>>> sw = sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled")
>>> sw.max_deflection_ratio.shape, bool(sw.steady_state.all())
((2, 1), True)
>>> round(float(sw.max_deflection_ratio[0, 0]), 2)
1.37
>>> sw.peak("deflection_ratio")["speed_ratio"] == float(sw.speed_ratio[1])
True
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..errors import (
    ParameterError,
    brief,
    check_callable,
    check_numbers,
)
from ..model.case import Case
from ..runs import schema
from ..runs.result import Result
from ..runs.steady import check_case
from ..solver import get_scheme
from .points import (
    CHECKPOINT_FORMAT,
    SCHEDULERS,
    CheckpointWarning,
    Point,
    _checkpoint_dir,
    point_metrics,
)
from .runner import PointKind, _check_main_guard, check_batch, run_points
from .sweep_result import METRICS, SweepResult

__all__ = ["sweep", "SweepResult", "Point", "point_metrics", "METRICS", "SCHEDULERS",
           "CHECKPOINT_FORMAT", "CheckpointWarning", "run_points", "PointKind"]


# ---------------------------------------------------------------------------------- sweep
def _speeds(case: Case, speed: Any, speed_ratio: Any) -> np.ndarray:
    if (speed is None) == (speed_ratio is None):
        raise ParameterError("speed", brief(speed),
                             "exactly one of speed (m/s) or speed_ratio (v/v_c), as a list")
    name, given = ("speed", speed) if speed is not None else ("speed_ratio", speed_ratio)
    units = "m/s" if speed is not None else "v/v_c"
    arr = np.array(check_numbers(name, given, 0.0, lo_open=True, scalar=True,
                                 allowed="a list or array of numbers: non-empty, one-dimensional, "
                                 f"each finite and > 0 ({units})"),
                   dtype=float)
    if speed_ratio is not None:
        v_c = case.guideway.critical_speed
        return np.array([float(r) * v_c for r in arr])  # as simulate(speed_ratio=r) does
    return arr


def _check_metrics(metrics: Any, workers: int, scheduler: str) -> None:
    """A ``metrics`` function that can reach the worker processes (checked before any run)."""
    check_callable("metrics", metrics, "a function result -> dict, or None")
    if metrics is None or scheduler != "processes" or workers == 1:
        return
    import pickle

    allowed = ("a module-level function when workers > 1 (it is sent to the worker "
               "processes by reference), or workers=1")
    try:
        pickle.dumps(metrics)
    except Exception:
        raise ParameterError("metrics", brief(metrics), allowed) from None
    main = sys.modules.get("__main__")
    if getattr(metrics, "__module__", None) == "__main__" and not getattr(main, "__file__",
                                                                            None):
        # defined interactively: spawned workers cannot import it
        raise ParameterError("metrics", brief(metrics), allowed + " (a function defined in "
                             "an interactive session is not importable by the workers)")


def _assemble(case: Case, coupling: str, speeds: np.ndarray, points: list[dict]) -> SweepResult:
    gw = case.guideway
    extras: dict[str, np.ndarray] = {}
    names = list(points[0].get("extra", {}))
    for name in names:
        try:
            extras[name] = np.array([p["extra"][name] for p in points], dtype=float)
        except (KeyError, ValueError):
            raise ValueError(f"sweep metric {name!r} does not have the same shape at every "
                             "speed") from None
    data: dict[str, Any] = {f.name: [p[f.name] for p in points] for f in schema.SWEEP_FIELDS}
    data["speed"] = np.array(speeds, dtype=float)
    return SweepResult(
        case=case, coupling=coupling, obs_xi=np.asarray(gw.observation_points, dtype=float),
        static_deflection=float(gw.static_midspan_deflection(case.vehicle.weight)),
        data=data, extra=extras)




def sweep(case: Case, speed: Sequence[float] | np.ndarray | None = None, *,
          speed_ratio: Sequence[float] | np.ndarray | None = None, coupling: str = "coupled",
          workers: int = 1, scheduler: str = "processes", address: Any = None,
          checkpoint: str | os.PathLike | None = None,
          progress: Callable[[int, int], None] | None = None,
          metrics: Callable[[Result], dict] | None = None) -> SweepResult:
    """Run ``case`` to the steady state at each of a list of speeds.

    Parameters
    ----------
    case : Case
    speed : sequence of float, optional
        Speeds v, m/s, each > 0 (any order; kept as given).
    speed_ratio : sequence of float, optional
        v / v_c instead of ``speed`` (exactly one of the two).
    coupling : {"coupled", "uncoupled", "staggered", "iterated"}
    workers : int
        Processes for ``scheduler="processes"``; 1 (default) runs serially in this process.
    scheduler : {"processes", "dask"}
    address : str or dask.distributed.Client, optional
        With ``scheduler="dask"`` (required there): the scheduler's address or a client.
    checkpoint : path-like, optional
        Directory of per-point checkpoint files (module docstring); created if missing.
    progress : callable, optional
        Called as ``progress(done, total)`` once at the start (``done`` = points found in the
        checkpoint) and after each point.
    metrics : callable, optional
        ``metrics(result) -> dict`` of further numeric metrics per speed (a float or an array
        of the same shape at every speed), kept in :attr:`SweepResult.extra`. It must be a
        module-level function (it is sent to worker processes by reference).

    Returns
    -------
    SweepResult

    Raises
    ------
    ParameterError
        For a bad speed list, coupling, scheduler, worker count, address or checkpoint
        directory, before anything runs; and as raised by :func:`maglevsim.simulate`.
    """
    check_case(case)
    speeds = _speeds(case, speed, speed_ratio)
    get_scheme(coupling)
    workers, scheduler = check_batch(workers=workers, scheduler=scheduler, address=address,
                                     checkpoint=checkpoint, progress=progress)
    _check_metrics(metrics, workers, scheduler)
    if scheduler == "processes" and workers > 1:
        _check_main_guard(workers)
    directory = _checkpoint_dir(checkpoint) if checkpoint is not None else None

    points = run_points([(case, coupling, float(v)) for v in speeds], workers=workers,
                        scheduler=scheduler, address=address, directory=directory,
                        progress=progress, metrics=metrics)
    for v, p in zip(speeds, points, strict=True):  # a checkpoint names its speed too
        if p["speed"] != float(v):
            raise RuntimeError(f"checkpoint mismatch at speed {v!r}")  # pragma: no cover
    return _assemble(case, coupling, speeds, points)
