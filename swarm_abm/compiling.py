"""Compiling swarm-abm's kernels: :func:`njit`, Numba's ``njit`` with swarm-abm's own cache.

Numba caches a function's machine code next to its source by default
(``site-packages/swarm_abm/__pycache__``, which an install over an earlier one
leaves behind as an empty namespace package), and it checks a cached function
against its own file only: after an edit of a kernel, a function that calls it
would load its old machine code. So every kernel of the package is compiled by
:func:`njit`, whose cache folder (:func:`cache_folder`) is in the user's cache
folder and named by a digest of every source compiled code is built from
(:func:`compiled_sources`). Only swarm-abm's functions are affected: the
process's environment and Numba's settings, hence the user's own caches, are
left alone. A ``NUMBA_CACHE_DIR`` the user set is honoured (a ``swarm-abm``
folder in it).
"""

from __future__ import annotations

import hashlib
import os
import re
from contextlib import contextmanager
from functools import cache
from pathlib import Path

from numba.core import caching, config, types
from numba.core.registry import CPUDispatcher

_IMPORT = re.compile(r"^\s*from swarm_abm(?:\.([\w.]+))? import \(?([\w, \n]+)", re.M)


@cache
def compiled_sources() -> tuple[Path, ...]:
    """The modules that define compiled functions, and the package modules they import from."""
    import swarm_abm.behaviours

    here = Path(__file__).parent
    plugins = Path(swarm_abm.behaviours.__path__[0])

    def files_of(module: str) -> list[Path]:
        top, _, rest = module.partition(".")
        root, name = (plugins, rest) if top == "behaviours" else (here, module)
        base = root / name.replace(".", "/")
        return [f for f in (base.with_suffix(".py"), base / "__init__.py") if f.is_file()]

    compiled = {
        f for f in [*here.rglob("*.py"), *plugins.glob("*.py")] if "@njit" in f.read_text("utf-8")
    }
    sources = set(compiled)
    for f in compiled:
        for module, names in _IMPORT.findall(f.read_text("utf-8")):
            for name in re.findall(r"\w+", names):
                sources.update(files_of(f"{module}.{name}" if module else name))
            if module:
                sources.update(files_of(module))
    return tuple(sorted(sources))


@cache
def sources_digest() -> str:
    """A digest of :func:`compiled_sources`: the cache folder's name."""
    digest = hashlib.sha1()
    for path in compiled_sources():
        digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()[:12]


def cache_folder() -> str:
    """Where this version's kernels are cached."""
    if config.CACHE_DIR:
        return os.path.join(config.CACHE_DIR, "swarm-abm", sources_digest())
    from platformdirs import user_cache_dir

    return os.path.join(user_cache_dir("swarm-abm", appauthor=False), "kernels", sources_digest())


#: Set in a compile helper's environment (:func:`swarm_abm.tick._phases`): it starts no
#: helper and takes no lock (its parent holds it).
HELPER = "SWARM_ABM_COMPILE_HELPER"


def is_cached(dispatcher) -> bool:
    """Whether ``dispatcher`` (a kernel of :func:`njit`) has machine code in the cache."""
    cache_file = getattr(dispatcher._cache, "_cache_file", None)  # none: no cache usable
    return cache_file is not None and os.path.exists(cache_file._index_path)


@contextmanager
def cache_lock():
    """Hold the machine-wide lock of this version's cache; yield whether it is held.

    Processes that start at once (a sweep's workers) then compile once, not each the
    same. Where the cache folder cannot be written, its file system has no locks, or
    there is no ``fcntl`` (Windows), nothing is locked and False is yielded. A
    compile helper (:func:`swarm_abm.tick._phases`) never takes it: its parent holds it.
    """
    if os.environ.get(HELPER):
        yield False
        return
    try:
        import fcntl

        os.makedirs(cache_folder(), exist_ok=True)
        lock = open(os.path.join(cache_folder(), "compiling.lock"), "a")  # noqa: SIM115
    except (ImportError, OSError):
        yield False
        return
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX)
        except OSError:  # a file system without locks (some NFS, Lustre mounts)
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


class _Locator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Numba's cache locator for swarm-abm's functions: :func:`cache_folder`."""

    def __init__(self, py_func, py_file) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.path.join(cache_folder(), self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self) -> str:
        return self._cache_path


class _Impl(caching.CompileResultCacheImpl):
    _locator_classes = [_Locator, *caching.CompileResultCacheImpl._locator_classes]


class _Cache(caching.FunctionCache):
    _impl_class = _Impl


class _Dispatcher(CPUDispatcher):
    """Numba's dispatcher, compiling one variant per argument type when called from compiled code.

    Numba compiles a function called from compiled code with a constant argument
    (``heard(idx, EXPLORED_NOTIFICATION, ...)``, ``select(idx, mask, True)``) for
    that constant's literal type: one more variant per constant, each compiled and
    linked into its callers anew. Here constants are typed as their plain types.
    """

    def get_call_template(self, args, kws):
        return super().get_call_template(
            tuple(types.unliteral(a) for a in args), {k: types.unliteral(v) for k, v in kws.items()}
        )


def njit(fn=None, **options):
    """``numba.njit(cache=True, **options)``, cached in :func:`cache_folder`.

    Less to compile: no kernel gets the wrapper that lets C code call it as a
    function pointer (swarm-abm passes none), and NumPy's error model lets a float
    division by zero give inf or nan instead of raising (no run that finished changes).
    """

    def compile_(fn):
        targetoptions = {"nopython": True, "no_cfunc_wrapper": True, "error_model": "numpy",
                         **options}  # fmt: skip
        dispatcher = _Dispatcher(py_func=fn, locals={}, targetoptions=targetoptions)
        dispatcher._cache = _Cache(fn)  # what cache=True's enable_caching() sets
        return dispatcher

    return compile_ if fn is None else compile_(fn)
