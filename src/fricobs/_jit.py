"""The one place that decides how numerics are compiled.

Every kernel is decorated with :func:`jit`. With ``NUMBA_DISABLE_JIT=1`` numba
returns the plain Python function, so the same code runs uncompiled for
coverage and debugging.

numba's on-disk cache is keyed by each function's own source file only: a
kernel calling a function from another module would silently keep a stale
compiled copy after that module changed. The cache directory is therefore
keyed by a hash of all numerics sources, so any change compiles afresh.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parent
_NUMERIC_SOURCES = ("_jit.py", "params.py", "model", "integrate", "analysis/continuation/_kernels.py")


def source_hash(names: tuple[str, ...] = _NUMERIC_SOURCES) -> str:
    """Hash of the package's source files or folders ``names`` (default: the numerics)."""
    digest = hashlib.sha256()
    for name in names:
        path = _PACKAGE / name
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for file in files:
            digest.update(file.name.encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def _configure_cache() -> None:
    """The compile cache: ``<source hash>/`` under ``NUMBA_CACHE_DIR`` if set (the user chose the place),
    else under ``~/.cache/fricobs/numba`` (``XDG_CACHE_HOME``); keyed by the hash either way, so a copy
    compiled from other numerics is never loaded."""
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen:
        base = Path(chosen)
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "fricobs" / "numba"
    numba.config.CACHE_DIR = str(base / source_hash())


_configure_cache()


def _skip_blas_probe() -> None:
    """Let numba register its NumPy implementations without importing SciPy's BLAS.

    On the first compile or cache load numba imports ``numba.np.arraymath``, which imports
    ``scipy.linalg.cython_blas`` (0.24 s, a quarter of a warm command) only to learn whether
    ``np.dot`` and ``np.linalg`` can be compiled. fricobs kernels use neither (their linear
    algebra is :func:`fricobs.integrate.common.lu_factor` and ``lu_solve``), so the probe is run
    here with that module hidden; SciPy's own ``scipy.linalg`` imports as usual afterwards.
    A kernel that used ``np.dot`` would fail to compile with numba's "scipy 0.16+ is required".
    """
    if "scipy.linalg.cython_blas" in sys.modules or "numba.np.arraymath" in sys.modules:
        return
    sys.modules["scipy.linalg.cython_blas"] = None  # an import of it raises ImportError
    try:
        import numba.np.arraymath  # noqa: F401  (runs the probe now, finding no BLAS)
    finally:
        del sys.modules["scipy.linalg.cython_blas"]


_skip_blas_probe()


def jit(func):
    """Compile ``func`` in nopython mode, cached on disk, releasing the GIL."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(func)


def kernel(func):
    """Like :func:`jit`, for small functions on the hot path: inlined into their
    callers at numba's IR level, which removes the call and the reference counting
    of array arguments on every call.

    Use it sparingly: every inlined call site is typed and lowered again, and a
    cold compile grows with them. Scalar helpers off the hot paths stay
    :func:`jit` (measured on the default command: 24 -> 13.5 CPU-s cold, the
    same results to the bit and the same speed, ``bench/cold_start.py``)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(func)

