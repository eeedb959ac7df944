"""Speed sweeps: :func:`sweep` runs :func:`maglevsim.simulate` at each of a list of speeds.

A sweep keeps, for every speed, the summary metrics of the steady-state passage (peak guideway
deflections, car-body and magnet accelerations, cost counters) in a :class:`SweepResult`:
arrays over speed, the case and the coupling scheme, no live models.

Execution
---------
* serial (default, ``workers=1``): the speeds in order, in this process;
* ``workers=K``: a :class:`concurrent.futures.ProcessPoolExecutor` of K processes started with
  the ``spawn`` method (a script that calls :func:`sweep` with ``workers > 1`` must guard its
  top level with ``if __name__ == "__main__":``). Each point runs the same compiled code on the
  same data, so the result is bit for bit that of the serial sweep;
* ``scheduler="dask"``: a running Dask scheduler, given by its ``address`` or a
  ``dask.distributed.Client`` (no cluster is started implicitly). Needs ``maglevsim[dask]``.

Checkpoints
-----------
With ``checkpoint=DIR`` every finished point is written to ``DIR`` as one small JSON file
(through a temporary file and :func:`os.replace`, so a killed sweep never leaves a truncated
one), named after a hash of the whole case, the coupling scheme, the speed (and the
maglevsim version). Running the same sweep again with the same directory reuses the finished
points and computes only the others; points of other cases can share the directory.
Each file stores the SHA-256 checksum of its content; a file that is damaged, edited, has
lost a metric, holds NaN or a list of the wrong length (or has no checksum: an older
maglevsim) is not trusted: its point is recomputed, with a one-line
:class:`CheckpointWarning`.

Examples
--------
>>> import numpy as np, maglevsim as ms
>>> from maglevsim.sweep import sweep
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

import hashlib
import json
import os
import sys
import tempfile
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .errors import (
    ParameterError,
    brief,
    check_callable,
    check_choice,
    check_int,
    check_numbers,
    check_path,
)
from .files import atomic_write
from .model.case import Case
from .runs import schema
from .runs.result import Result
from .runs.steady import check_case, simulate
from .solver import get_scheme
from .sweep_result import _FIELDS, METRICS, SweepResult

__all__ = ["sweep", "SweepResult", "Point", "point_metrics", "METRICS", "SCHEDULERS",
           "CHECKPOINT_FORMAT", "CheckpointWarning", "run_points", "PointKind"]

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
    from ._version import __version__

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
    import sys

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


_POOL: dict[str, Any] = {}

#: seconds a worker that does not stop on SIGTERM gets before SIGKILL, when a pool is torn down
_TERMINATE_GRACE = 0.5

#: seconds between a worker's checks that the process that started it is still alive
_PARENT_POLL = 0.5


def _watch_parent(parent: int, deathsig: bool) -> None:
    """End this worker when ``parent`` (the sweeping process) dies, even by SIGKILL.

    A daemon thread polls :func:`os.getppid` (a dead parent's children are re-parented); it
    runs between the compiled kernel's calls. With ``deathsig`` (Linux; the worker was started
    by the parent's main thread) the kernel also sends SIGKILL at once (``PR_SET_PDEATHSIG``,
    which fires when the *thread* that started the worker ends, hence the main thread only).
    """
    import signal
    import threading
    import time

    if deathsig and sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError, ValueError):  # pragma: no cover
            pass
    if os.getppid() != parent:  # it died before the line above
        os._exit(1)

    def poll() -> None:
        while os.getppid() == parent:
            time.sleep(_PARENT_POLL)
        os._exit(1)

    threading.Thread(target=poll, name="maglevsim-parent-watch", daemon=True).start()


def _worker_init(parent: int | None = None, deathsig: bool = False) -> None:
    """Process-pool worker initializer.

    * Ctrl-C is the sweeping process's to handle: the terminal sends SIGINT to the whole
      process group, and a worker that raised KeyboardInterrupt would print a traceback (or
      carry on with the next point). Workers ignore it; the pool's owner ends them
      (:func:`_shutdown_pool`). They are started with SIGINT blocked (:func:`_pool`), so even
      one that arrives while a worker imports maglevsim is not seen.
    * A worker exits when the process that started it dies (:func:`_watch_parent`).
    * One BLAS/OpenMP thread per worker process: K workers on K cores already fill the
      machine; threaded BLAS inside each (the set-up's eigenvalue solves, the steady-state
      least squares) would only oversubscribe it.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    if parent is not None:
        _watch_parent(parent, deathsig)
    import numpy  # noqa: F401  (loads BLAS first, so that threadpoolctl finds it)
    import scipy.linalg  # noqa: F401  (scipy's own BLAS too: numba loads it with a kernel)
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    from .model.plausibility import PlausibilityWarning

    warnings.simplefilter("ignore", PlausibilityWarning)  # the sweeping process warns once


_GUARD_FIX = ("1, or guard the script's top level with `if __name__ == \"__main__\":` "
              "(the spawned worker processes import the main script again)")


def _check_main_guard(workers: int) -> None:
    """Refuse ``workers > 1`` from a main script's unguarded top level, before any process
    starts: every spawned worker would import the script again and run the sweep again.

    Two cases: this process is a spawned child importing the main script (the call is in
    ``__mp_main__``, or multiprocessing is still bootstrapping), or the call comes from the
    top-level code of the ``__main__`` file outside an ``if __name__ == "__main__":`` block.
    """
    import multiprocessing

    frames = []
    frame: Any = sys._getframe(2)
    while frame is not None:
        frames.append(frame)
        frame = frame.f_back
    if (getattr(multiprocessing.current_process(), "_inheriting", False)
            or any(f.f_globals.get("__name__") == "__mp_main__" for f in frames)):
        raise ParameterError("workers", workers, _GUARD_FIX)
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    top = [f for f in frames if f.f_code.co_name == "<module>" and main is not None
           and f.f_globals is vars(main)]
    if not path or not top:
        return
    import ast

    try:
        tree = ast.parse(Path(path).read_bytes())
    except (OSError, SyntaxError, ValueError):
        return
    line = top[-1].f_lineno
    for node in ast.walk(tree):
        if (isinstance(node, ast.If) and "__name__" in ast.unparse(node.test) and node.body
                and node.body[0].lineno <= line <= (node.body[-1].end_lineno or line)):
            return
    raise ParameterError("workers", workers, _GUARD_FIX)


def _pool(workers: int):
    """A process pool of ``workers`` (spawn) kept for later sweeps of this process.

    Starting spawned workers costs about a second each time (they import maglevsim and load
    numba's cache), so consecutive sweeps share one pool; it is shut down at exit.
    """
    import threading

    main = threading.current_thread() is threading.main_thread()
    ex = _POOL.get("executor")
    if ex is not None and _POOL.get("workers") == workers and _POOL.get("main") == main:
        return ex  # (a pool of the main thread starts its workers there only: see _watch_parent)
    _shutdown_pool()
    import atexit
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_worker_init, initargs=(os.getpid(), main))
    _POOL.update(executor=ex, workers=workers, main=main)
    if not _POOL.get("atexit"):
        atexit.register(_shutdown_pool)
        _POOL["atexit"] = True
    return ex


def _submit_all(ex, payloads: dict[str, tuple], work: Callable[[tuple], dict] | None = None
                ) -> dict:
    """Submit every payload; the workers this starts inherit a blocked SIGINT.

    The executor starts a worker per submission (up to its size) in this thread, so SIGINT is
    blocked here meanwhile; a Ctrl-C in that time is delivered when it is unblocked.
    """
    import signal

    mask = hasattr(signal, "pthread_sigmask")
    if mask:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        work = _run_point if work is None else work
        return {ex.submit(work, p): key for key, p in payloads.items()}
    finally:
        if mask:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _shutdown_pool(*, terminate: bool = False) -> None:
    """Shut the kept pool down; ``terminate=True`` (an error or Ctrl-C) ends its workers now
    instead of letting them finish the points they run: SIGTERM, then SIGKILL after
    :data:`_TERMINATE_GRACE` seconds."""
    import time

    ex = _POOL.pop("executor", None)
    _POOL.pop("workers", None)
    _POOL.pop("main", None)
    if ex is None:
        return
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    if not terminate:
        return
    for proc in procs:
        try:
            proc.terminate()
        except (OSError, ValueError, AttributeError):  # already gone or closed
            pass
    deadline = time.monotonic() + _TERMINATE_GRACE
    for proc in procs:
        try:
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)
        except (OSError, ValueError, AttributeError):  # pragma: no cover
            pass


def _dask_client(address: Any):
    try:
        from dask.distributed import Client
    except ImportError:
        raise ParameterError("scheduler", "dask", "an installed dask.distributed "
                             "(install maglevsim[dask]) or scheduler='processes'") from None
    if address is None:
        raise ParameterError("address", None, "a Dask scheduler address ('tcp://host:8786') "
                             "or a dask.distributed.Client with scheduler='dask' (no local "
                             "cluster is started implicitly)")
    if isinstance(address, Client):
        return address, False
    if not isinstance(address, str):
        raise ParameterError("address", repr(address), "a Dask scheduler address (a string) "
                             "or a dask.distributed.Client")
    try:
        return Client(address, timeout="20s"), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError("address", address,
                             f"the address of a running Dask scheduler ({exc})") from None


@dataclass(frozen=True)
class PointKind:
    """A kind of point :func:`run_points` runs besides the steady state's (the default).

    Attributes
    ----------
    name : str
    work : callable
        The module-level work function, ``work((*item, metrics)) -> dict`` of JSON-able
        metrics (sent to worker processes by reference).
    key : callable
        ``key(item, metrics) -> str``: the hash naming the point's checkpoint file (of
        everything the point's result depends on).
    check : callable
        ``check(metrics) -> str | None``: what is wrong with a checkpoint's metrics (after
        its checksum matched), or None to trust it.
    """

    name: str
    work: Callable[[tuple], dict]
    key: Callable[[tuple, Any], str]
    check: Callable[[dict], str | None]


def run_points(items: list[tuple], *, workers: int = 1,
               scheduler: str = "processes", address: Any = None,
               directory: Path | None = None,
               progress: Callable[[int, int], None] | None = None,
               metrics: Callable[[Result], dict] | None = None,
               work: Callable[[tuple], dict] | None = None,
               kind: PointKind | None = None) -> list[dict]:
    """The point metrics (:func:`point_metrics`) of each ``(case, coupling, speed)``, in order.

    The runner of :func:`sweep` (and of :mod:`maglevsim.study`): serial, a process pool or
    Dask, with checkpoints in ``directory``; the arguments are checked by the caller. Equal
    points (same case, coupling, speed) run once. ``work``: the module-level work function
    of a point, ``work((case, coupling, speed, metrics)) -> dict`` (default: a steady-state
    run's :func:`point_metrics`; :mod:`maglevsim.montecarlo` passes its own, without
    checkpoints). ``kind``: a :class:`PointKind` (its items are tuples that start with
    ``(case, coupling, ...)``; e.g. :mod:`maglevsim.passage_sweep`'s single passages), whose
    work function, checkpoint key and check replace the steady state's.
    """
    if kind is not None:
        work = kind.work
    work = _run_point if work is None else work
    if scheduler == "processes" and workers > 1 and len(items) > 1:
        _check_main_guard(workers)  # an unguarded script: one clear error, not a broken pool
    keys = ([point_key(case, coupling, speed, metrics) for case, coupling, speed in items]
            if kind is None else [kind.key(item, metrics) for item in items])
    by_key = dict(zip(keys, items, strict=True))
    found: dict[str, dict] = {}
    if directory is not None:
        for key in dict.fromkeys(keys):
            got = _read_checkpoint(_checkpoint_path(directory, key), key,
                                   by_key[key][0], None if kind is None else kind.check)
            if got is not None:
                found[key] = got
    todo = [key for key in by_key if key not in found]
    from .model.plausibility import PlausibilityWarning  # simulate's; a sweep does not repeat it
    total = len(items)
    counts = {key: keys.count(key) for key in set(keys)}
    state = {"done": sum(counts[k] for k in found)}

    def finish(key: str, out: dict) -> None:
        found[key] = out
        if directory is not None:
            _write_checkpoint(_checkpoint_path(directory, key), key, by_key[key][1],
                              out)
        state["done"] += counts[key]
        if progress is not None:
            progress(state["done"], total)

    if progress is not None:
        progress(state["done"], total)
    payloads = {key: (*by_key[key], metrics) for key in todo}
    if payloads and scheduler == "dask":
        client, own = _dask_client(address)
        try:
            from dask.distributed import as_completed as dask_completed

            dask_futures = {client.submit(work, p, pure=False): key
                            for key, p in payloads.items()}
            for fut in dask_completed(list(dask_futures)):
                finish(dask_futures[fut], fut.result())
        finally:
            if own:
                client.close()
    elif payloads and workers > 1 and len(payloads) > 1:
        from concurrent.futures import as_completed

        ex = _pool(workers)
        futures: dict = {}
        try:
            futures = _submit_all(ex, payloads, work)
            for fut in as_completed(futures):
                finish(futures[fut], fut.result())
        except BaseException:
            _shutdown_pool(terminate=True)  # a failed or interrupted pool is not reused
            try:
                for fut, key in futures.items():  # keep the points that finished meanwhile
                    if (key not in found and fut.done() and not fut.cancelled()
                            and fut.exception() is None):
                        finish(key, fut.result())
            except Exception:  # pragma: no cover - the first error is the one to report
                pass
            raise
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlausibilityWarning)
            for key, p in payloads.items():
                finish(key, work(p))
    return [found[key] for key in keys]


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
    scheduler = check_choice("scheduler", scheduler, SCHEDULERS)
    workers = check_int("workers", workers, 1, 4096)
    check_callable("progress", progress, "a function progress(done, total), or None")
    if checkpoint is not None:
        check_path("checkpoint", checkpoint, "a directory path (str or path-like), or None")
    if scheduler == "dask" and workers != 1:
        raise ParameterError("workers", workers, "1 with scheduler='dask' (the Dask cluster "
                             "sets the parallelism)")
    if scheduler == "processes" and address is not None:
        raise ParameterError("address", str(address), "None unless scheduler='dask'")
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
