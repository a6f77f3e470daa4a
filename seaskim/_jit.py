"""numba's compile cache, kept honest: :func:`cache_depends_on`.

Every compiled module (``seaskim._kernels``, ``seaskim._codec``, ``seaskim._sha256``,
``seaskim.wire``, ``sitl_plant._core``, ``autopilot.laws._core``, ``autopilot.reference``,
``gcs_tools.flight.loop``) compiles with ``cache=True`` so that a flight never recompiles
(the cache lives in each package's ``__pycache__``; ``NUMBA_CACHE_DIR`` moves it, e.g. in a
read-only install). numba keys a cached function on its own file only, though a compiled
caller has its callees from other modules built in: a module that calls into another calls
:func:`cache_depends_on` before its ``@njit(cache=True)`` decorators run.
"""

from __future__ import annotations

import os
from typing import Any

from numba.core import caching

_DEPENDENCIES: dict[str, tuple[str, ...]] = {}
"""Each stamped source file (absolute) and the files its cached functions depend on."""


def cache_depends_on(source_file: str, *dependencies: str) -> None:
    """Make numba's cache of the functions in ``source_file`` stale when a dependency changes.

    numba stamps a cached function with its own file's content only, but a compiled caller
    has its callees from other modules built in: after an edit of, say, seaskim/_kernels.py,
    the cached ``plant_advance`` would still integrate the old equations. This adds the
    dependencies' contents to the stamp of every function of ``source_file`` (call it before
    the ``@njit(cache=True)`` decorators run; a compiled runner in another module can do the
    same with this module among its dependencies). Calls for the same file add up.
    """
    target = os.path.abspath(source_file)
    deps = tuple(os.path.abspath(d) for d in dependencies)
    _DEPENDENCIES[target] = tuple(dict.fromkeys(_DEPENDENCIES.get(target, ()) + deps))
    _install()


def _install() -> None:
    """Put a dependency-aware locator ahead of each of numba's own, once per process (they
    read :data:`_DEPENDENCIES` when numba asks for a stamp)."""
    classes = caching.CacheImpl._locator_classes
    if any(getattr(c, "_seaskim_target", None) is not None for c in classes):
        return

    def wrap(base: Any) -> Any:
        class Locator(base):
            _seaskim_target = ""

            def get_source_stamp(self) -> tuple[Any, ...]:
                hashes = []
                for d in _DEPENDENCIES[self._seaskim_target]:
                    st = os.stat(d)
                    hashes.append(caching._hash_source_file(d, st.st_mtime, st.st_size))
                return (super().get_source_stamp(), *hashes)

            @classmethod
            def from_function(cls, py_func: Any, py_file: str) -> Any:
                target = os.path.abspath(py_file)
                if target not in _DEPENDENCIES:
                    return None
                locator = super().from_function(py_func, py_file)
                if locator is not None:
                    locator._seaskim_target = target
                return locator

        Locator.__name__ = Locator.__qualname__ = f"DependencyAware{base.__name__}"
        return Locator

    bases = (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator,
             caching.UserWideCacheLocator)
    classes[:0] = [wrap(b) for b in bases]


def fast_entry(dispatcher: Any, *args: object) -> Any:
    """``dispatcher``'s compiled entry for these arguments' types (compiled or loaded from
    the cache if need be): a call then skips numba's per-call type dispatch, which costs
    ~0.1 us an array argument and ~1 us for a structref (a lockstep frame's calls have 8-17
    arguments). Only for arguments of exactly these types (the caller's own arrays, always
    the same kinds): the entry converts what it is given to the compiled types unchecked."""
    sig = tuple(dispatcher.typeof_pyval(a) for a in args)
    if sig not in dispatcher.overloads:
        dispatcher.compile(sig)
    return dispatcher.overloads[sig].entry_point
