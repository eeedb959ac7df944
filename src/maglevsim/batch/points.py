"""The points of a batch: a point's metrics, its work function and its checkpoint file.

With ``checkpoint=DIR`` every finished point is written to ``DIR`` as one small JSON file
(through a temporary file and :func:`os.replace`, so a killed sweep never leaves a truncated
one), named after a hash of the whole case, the coupling scheme, the speed (and the
maglevsim version). Running the same sweep again with the same directory reuses the finished
points and computes only the others; points of other cases can share the directory.
Each file stores the SHA-256 checksum of its content; a file that is damaged, edited, has
lost a metric, holds NaN or a list of the wrong length (or has no checksum: an older
maglevsim) is not trusted: its point is recomputed, with a one-line
:class:`CheckpointWarning`.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import warnings
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..files import atomic_write
from ..model.case import Case
from ..runs import schema
from ..runs.result import Result
from ..runs.steady import simulate
from .sweep_result import _FIELDS

__all__ = ["Point", "point_metrics", "point_key", "SCHEDULERS", "CHECKPOINT_FORMAT",
           "CheckpointWarning"]

#: the values of ``scheduler``
SCHEDULERS = ("processes", "dask")

#: version of the checkpoint files' layout (part of every point's hash)
CHECKPOINT_FORMAT = 3

class CheckpointWarning(UserWarning):
    """A checkpoint file was found but not trusted (damaged, edited, of an older maglevsim):
    its point is recomputed."""
# ---------------------------------------------------------------------------------- points
class Point:
    """One run as the ``point`` functions of :data:`maglevsim.runs.schema.SWEEP_FIELDS` see it.

    Attributes
    ----------
    result : Result
    car : ndarray, (n_cars,)
        max |car-body acceleration| of each car, m/s^2.
    magnet : ndarray, (n_magnets,)
        max |magnet acceleration| of each magnet, m/s^2.
    ride : list of dict
        :meth:`maglevsim.Result.comfort` of each car on one steady-state period (exact lines).
    """

    def __init__(self, result: Result) -> None:
        self.result = result

    @cached_property
    def car(self) -> np.ndarray:
        return np.abs(self.result.car_acceleration).max(axis=1)

    @cached_property
    def magnet(self) -> np.ndarray:
        return np.abs(self.result.magnet_acceleration).max(axis=1)

    @cached_property
    def ride(self) -> list[dict]:
        return self.result.comfort(duration=0.0, criteria=())


def point_metrics(res: Result) -> dict:
    """The per-speed metrics a :class:`SweepResult` keeps, from one run, as a JSON-able dict
    (one entry per field of :data:`maglevsim.runs.schema.SWEEP_FIELDS`).

    JSON keeps floats exactly (``repr`` round trip), so a checkpointed point reads back
    bit for bit.
    """
    p = Point(res)
    return {f.name: np.asarray(f.point(p)).tolist() for f in schema.SWEEP_FIELDS if f.point}


def _jsonable(value: Any) -> Any:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"a sweep metric must be numeric, got {value!r}")
    return arr.tolist()


def _run_point(payload: tuple) -> dict:
    """Work function of every scheduler: plain picklable data in, plain data out.

    A :class:`ParameterError` raised in a worker pickles and reaches the caller intact.
    """
    case, coupling, speed, metrics = payload
    res = simulate(case, speed=speed, coupling=coupling)
    out = point_metrics(res)
    if metrics is not None:
        out["extra"] = {str(k): _jsonable(v) for k, v in metrics(res).items()}
    return out


# ---------------------------------------------------------------------------------- checkpoints
def _callable_name(fn: Callable | None) -> str | None:
    if fn is None:
        return None
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def point_key(case: Case, coupling: str, speed: float, metrics: Callable | None = None) -> str:
    """Hash naming a point's checkpoint: of the whole case, the coupling, the speed, the
    extra-metrics function, the fields of :data:`maglevsim.runs.schema.SWEEP_FIELDS` and the
    maglevsim version."""
    from .._version import __version__

    doc = {"format": CHECKPOINT_FORMAT, "version": __version__, "case": case.to_dict(),
           "coupling": coupling, "speed": repr(float(speed)),
           "metrics": _callable_name(metrics), "fields": list(_FIELDS)}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def _checkpoint_path(directory: Path, key: str) -> Path:
    return directory / f"point-{key}.json"


def _checksum(payload: dict) -> str:
    """SHA-256 of the canonical JSON of a checkpoint's payload (sorted keys, no spaces)."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _value_ok(f: schema.Field, value: Any, sizes: dict[str, int]) -> str | None:
    """What is wrong with one point's ``value`` of the sweep field ``f``, or None."""
    dims = f.dims[1:]  # the speed dimension is the point itself
    if dims:
        want = sizes.get(dims[0])
        if not isinstance(value, list) or (want is not None and len(value) != want):
            got = f"{len(value)} values" if isinstance(value, list) else repr(value)[:40]
            return f"{f.name} has {got}, expected a list of {want} ({dims[0]})"
        items = value
    else:
        items = [value]
    for x in items:
        if f.dtype == "str":
            ok = isinstance(x, str)
        elif f.dtype == "bool":
            ok = isinstance(x, bool)
        elif f.dtype == "int64":
            ok = isinstance(x, int) and not isinstance(x, bool)
        else:
            ok = (isinstance(x, (int, float)) and not isinstance(x, bool)
                  and np.isfinite(x))
        if not ok:
            return f"{f.name} holds {x!r}, expected {f.dtype}" + (
                " (finite)" if f.dtype == "float64" else "")
    return None


def _checkpoint_problem(doc: Any, key: str, sizes: dict[str, int],
                        check: Callable[[dict], str | None] | None = None) -> str | None:
    """What makes a checkpoint untrustworthy, or None (``check``: a :class:`PointKind`'s
    check of the metrics, instead of the fields of :data:`maglevsim.runs.schema.SWEEP_FIELDS`)."""
    if not isinstance(doc, dict) or doc.get("key") != key:
        return "it is not the checkpoint of this point"
    payload = {k: v for k, v in doc.items() if k != "sha256"}
    if "sha256" not in doc:
        return "it has no checksum (written by an older maglevsim)"
    if doc["sha256"] != _checksum(payload):
        return "its checksum does not match its content (edited or damaged)"
    metrics = doc.get("metrics")
    if not isinstance(metrics, dict):
        return "it has no metrics"
    if check is not None:
        return check(metrics)
    for f in schema.SWEEP_FIELDS:
        if f.name not in metrics:
            return f"metric {f.name} is missing"
        problem = _value_ok(f, metrics[f.name], sizes)
        if problem:
            return problem
    extra = metrics.get("extra", {})
    if not isinstance(extra, dict):
        return "its extra metrics are not a table"
    return None


def _read_checkpoint(path: Path, key: str, case: Case | None = None,
                     check: Callable[[dict], str | None] | None = None) -> dict | None:
    """The metrics of a checkpoint file, or None (no file, or a file that cannot be trusted:
    then with a one-line warning, and the point is recomputed).

    A file is trusted when it names ``key``, its SHA-256 checksum matches its content and every
    field of :data:`maglevsim.runs.schema.SWEEP_FIELDS` has the type and (given ``case``) the
    length of the schema.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        problem: str | None = f"it cannot be read ({type(exc).__name__})"
    else:
        sizes = {} if case is None else {
            "xi": len(case.guideway.observation_points), "car": case.vehicle.n_cars}
        try:
            doc = json.loads(text)
        except ValueError:
            problem = "it is not valid JSON"
        else:
            problem = _checkpoint_problem(doc, key, sizes, check)
            if problem is None:
                return doc["metrics"]
    warnings.warn(f"checkpoint {path} not used: {problem}; the point is recomputed",
                  CheckpointWarning, stacklevel=3)
    return None


def _write_checkpoint(path: Path, key: str, coupling: str, metrics: dict) -> None:
    payload = {"format": CHECKPOINT_FORMAT, "key": key, "coupling": coupling,
               "metrics": metrics}
    text = json.dumps({**payload, "sha256": _checksum(payload)}, indent=1) + "\n"
    atomic_write(path, text)


def _checkpoint_dir(checkpoint: str | os.PathLike) -> Path:
    directory = Path(checkpoint)
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = tempfile.TemporaryFile(dir=directory)
        probe.close()
    except OSError as exc:
        raise ParameterError("checkpoint", str(directory),
                             f"a writable directory ({exc.strerror or exc})") from None
    return directory
