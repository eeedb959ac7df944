"""The runner of every batch: points serially, in a process pool or on Dask, with checkpoints.

* serial (``workers=1``): the points in order, in this process;
* ``workers=K``: a :class:`concurrent.futures.ProcessPoolExecutor` of K processes started with
  the ``spawn`` method (a script that runs a batch with ``workers > 1`` must guard its top
  level with ``if __name__ == "__main__":``). Each point runs the same compiled code on the
  same data, so the result is bit for bit that of the serial run;
* ``scheduler="dask"``: a running Dask scheduler, given by its ``address`` or a
  ``dask.distributed.Client`` (no cluster is started implicitly). Needs ``maglevsim[dask]``.

The default work function is :func:`maglevsim.batch.points._run_point` (a steady-state run),
looked up on its module at every call.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ParameterError, brief, check_callable, check_choice, check_int, check_path
from ..runs.result import Result
from . import points
from .points import _checkpoint_path, _read_checkpoint, _write_checkpoint, point_key

__all__ = ["run_points", "PointKind", "check_batch"]

#: the process pool kept between batches (its executor, worker count, thread)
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
    from ..model.plausibility import PlausibilityWarning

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
        work = points._run_point if work is None else work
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
    run's :func:`point_metrics`; :mod:`maglevsim.batch.montecarlo` passes its own, without
    checkpoints). ``kind``: a :class:`PointKind` (its items are tuples that start with
    ``(case, coupling, ...)``; e.g. :mod:`maglevsim.batch.passage_sweep`'s single passages), whose
    work function, checkpoint key and check replace the steady state's.
    """
    if kind is not None:
        work = kind.work
    work = points._run_point if work is None else work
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
    from ..model.plausibility import PlausibilityWarning  # simulate's; a sweep does not repeat it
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


def check_batch(*, workers: Any, scheduler: Any, address: Any, checkpoint: Any,
                progress: Any) -> tuple[int, str]:
    """The batch keywords every batch verb takes, checked the same way: ``(workers,
    scheduler)`` as they will be used.

    Raises
    ------
    ParameterError
        For a scheduler not in :data:`~maglevsim.batch.points.SCHEDULERS`, a worker count out
        of 1..4096 (or other than 1 on Dask), an ``address`` without Dask, a ``progress`` that
        is not callable, a ``checkpoint`` that is not a path.
    """
    scheduler = check_choice("scheduler", scheduler, points.SCHEDULERS)
    workers = check_int("workers", workers, 1, 4096)
    check_callable("progress", progress, "a function progress(done, total), or None")
    if checkpoint is not None:
        check_path("checkpoint", checkpoint, "a directory path (str or path-like), or None")
    if scheduler == "dask" and workers != 1:
        raise ParameterError("workers", workers, "1 with scheduler='dask' (the Dask cluster "
                             "sets the parallelism)")
    if scheduler == "processes" and address is not None:
        raise ParameterError("address", brief(address), "None unless scheduler='dask'")
    return workers, scheduler
