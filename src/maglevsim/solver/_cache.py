"""numba's on-disk cache for the solver's kernels, keyed on every module they are compiled from.

numba keys a cached function on its own source file only; the RK4 core inlines the hooks of
:mod:`.hooks` and reads the containers of :mod:`.model`, so an edit there would be served a
stale kernel. The locators below give every compiled function of this package the SHA-256 of
all of :data:`KERNEL_SOURCES` as its source stamp: an edit to any of them invalidates the whole
cache of the package (numba then recompiles and overwrites the index). Imported by
:mod:`.hooks` and :mod:`.rk4` before their functions are decorated.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from numba.core import caching

__all__ = ["KERNEL_SOURCES", "sources_digest", "install"]

_HERE = Path(__file__).resolve().parent
#: the modules the compiled kernel is built from (this one included: it defines the key)
KERNEL_SOURCES = ("rk4.py", "hooks.py", "model.py", "vector.py", "layout.py", "simd.py",
                  "_cache.py")


@functools.cache
def _digest(stamps: tuple) -> bytes:
    h = hashlib.sha256()
    for name, _, _ in stamps:
        h.update(name.encode())
        h.update((_HERE / name).read_bytes())
    return h.digest()


def sources_digest() -> bytes:
    """SHA-256 of the kernel's source modules (re-read whenever a file's mtime or size moves)."""
    stamps = []
    for name in KERNEL_SOURCES:
        st = os.stat(_HERE / name)
        stamps.append((name, st.st_mtime_ns, st.st_size))
    return _digest(tuple(stamps))


class _KernelSources:
    """Locator mixin: functions defined in this package use :func:`sources_digest`."""

    def get_source_stamp(self):
        return sources_digest()

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            if Path(py_file).resolve().parent != _HERE:
                return None
        except OSError:  # pragma: no cover - placeholder file names
            return None
        return super().from_function(py_func, py_file)


class KernelUserProvidedLocator(_KernelSources, caching.UserProvidedCacheLocator):
    """``NUMBA_CACHE_DIR`` set: the cache lives there."""


class KernelInTreeLocator(_KernelSources, caching.InTreeCacheLocator):
    """No ``NUMBA_CACHE_DIR``: the cache lives in the package's ``__pycache__``."""


def install() -> None:
    """Put the locators first in numba's list (idempotent)."""
    classes = caching.CacheImpl._locator_classes
    for cls in (KernelInTreeLocator, KernelUserProvidedLocator):
        if cls not in classes:
            classes.insert(0, cls)


install()
