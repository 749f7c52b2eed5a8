"""The FK, Jacobian and IK kernels of :mod:`scaralab.kinematics.closed_form`: one pass over memory each.

The loops live in :mod:`scaralab.kinematics._loops` as plain Python.  They run compiled by numba
(``cache=True``: compiled once after an install, then loaded from numba's on-disk cache) -- or, in a process
that has not loaded the compiled kernels yet, for calls of at most ``INTERPRET_MAX`` poses and up to
``INTERPRET_BUDGET`` poses in all, interpreted on Python floats.  That gives the same bits (the loops are
IEEE operations in a fixed order, without fast-math) and spares a command that evaluates a few thousand
poses numba's import and cache load (0.3-1 s of CPU).  A compiled call of at least ``2 * SPLIT_MIN`` poses
runs on every core this process may use, one contiguous slice per thread (:func:`threads`).  Other wings'
loops (the modal map's, :mod:`scaralab.vibration._modal_loops`) run through :func:`run` and :func:`compiled`
the same way.  Importing this module does not import numba.

See docs/performance.md for the design and the measurements.
"""

from __future__ import annotations

import os
import sys
import threading
import types
from typing import Any, Callable

import numpy as np

from scaralab.kinematics import _loops
from scaralab.kinematics._loops import LIMIT_PENDING, REDUCTION_LIMIT

__all__ = ["REDUCTION_LIMIT", "LIMIT_PENDING", "INTERPRET_MAX", "INTERPRET_BUDGET", "SPLIT_MIN", "MAX_THREADS",
           "threads", "compiled", "run", "flat", "sincos", "atan2", "fk", "jacobian", "ik"]

# A process that has not loaded the compiled kernels interprets calls of up to INTERPRET_MAX poses (about
# 2.5 us per pose), until INTERPRET_BUDGET poses in all: about what numba's import and cache load cost
# (0.3-1 s of CPU), so a command evaluating a few thousand poses never pays for it and a long computation
# pays it once.
INTERPRET_MAX = 16_384
INTERPRET_BUDGET = 200_000

# A compiled call of at least 2 * SPLIT_MIN poses is split into contiguous slices run at once on the cores this
# process may use (at most MAX_THREADS; the loops release the GIL): the loops are elementwise, so the bits do
# not depend on the split, and each slice pays its own first touch of the new output pages.  Below that a
# thread's start (~0.1 ms) is not worth it.  Plain threads, not numba's parallel=True, whose default
# threading layer must not be entered from two Python threads at once (dask runs kernels in threads).
SPLIT_MIN = 1 << 17
MAX_THREADS = 8

_interpreted = 0
_COMPILED: dict[str, dict[str, Callable[..., Any]]] = {}


def compiled(module: types.ModuleType = _loops) -> dict[str, Callable[..., Any]]:
    """The numba-compiled loops of ``module`` by name (imports numba and compiles or loads them on the first call).

    Parameters
    ----------
    module : module, optional
        A module of plain-Python loops with ``HELPERS`` and ``LOOPS`` name tuples (default: the kinematics
        loops); its helpers may be the kinematics helpers it imports.

    Returns
    -------
    dict
        ``"_fk_loop"``, ... -> numba dispatcher.
    """
    key = module.__name__
    if key not in _COMPILED:
        first = "numba" not in sys.modules
        import numba  # local: heavy (numba); heavy (0.3-0.6 s): only when a compiled kernel runs

        if first:
            _prefer_wide_vectors()

        # the loops and helpers re-bound in a namespace of their own, where each helper name is its compiled
        # version, so the compiled loops call compiled helpers while the modules themselves stay plain Python
        namespace = dict(vars(_loops))
        namespace.update(vars(module))
        out = {}
        helpers = _loops.HELPERS + tuple(h for h in module.HELPERS if h not in _loops.HELPERS)
        for name in helpers + module.LOOPS:
            f = namespace[name]
            g = types.FunctionType(f.__code__, namespace, f.__name__, f.__defaults__, f.__closure__)
            g.__qualname__, g.__module__, g.__doc__ = f.__qualname__, f.__module__, f.__doc__
            options = {"inline": "always"} if name in helpers else {}
            namespace[name] = out[name] = numba.njit(cache=True, nogil=True, error_model="numpy", **options)(g)
        _COMPILED[key] = out
    return _COMPILED[key]


def _prefer_wide_vectors() -> None:
    """Let LLVM use 512-bit vectors on a CPU with AVX-512 (1.4x faster loops on this project's machine).

    LLVM's tuning for recent Intel CPUs prefers 256-bit vectors even where AVX-512 exists; numba compiles for
    the host's features, so the tuning flag ``-prefer-256-bit`` is added to them.  Only in a process where
    scaralab imports numba first (nothing has been compiled yet) and only when the user has not chosen
    ``NUMBA_CPU_NAME`` or ``NUMBA_CPU_FEATURES``: numba's one code generator then serves every numba function
    of the process.  The operations are the same IEEE ones (no fast-math, no contraction): the same bits.
    """
    from numba.core import config  # local: heavy (numba)
    from numba.core.codegen import get_host_cpu_features  # local: heavy (numba)

    if config.CPU_NAME is None and config.CPU_FEATURES is None:
        features = get_host_cpu_features()
        if "+avx512f" in features.split(","):
            config.CPU_FEATURES = features + ",-prefer-256-bit"


def threads(n: int) -> int:
    """How many threads a compiled call on ``n`` poses runs on.

    Parameters
    ----------
    n : int
        Number of poses [-].

    Returns
    -------
    int
        ``min(cores available to this process, MAX_THREADS, n // SPLIT_MIN)``, at least 1.
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, MAX_THREADS, n // SPLIT_MIN))


def _split(loop: Callable[..., Any], n: int, inputs: tuple, scalars: tuple, outputs: tuple) -> int:
    """Run the compiled ``loop`` on ``threads(n)`` contiguous slices at once; the sum of its returns."""
    parts = threads(n)
    if parts == 1:
        return loop(*inputs, *scalars, *outputs)
    edges = [n * i // parts for i in range(parts + 1)]
    per = [o.size // n for o in outputs]  # outputs hold `per` values per pose (the Jacobian: 4)
    rets = [0] * parts
    errors: list[BaseException] = []

    def part(i: int) -> None:
        lo, hi = edges[i], edges[i + 1]
        try:
            rets[i] = loop(*(v[lo:hi] for v in inputs), *scalars,
                           *(o[k * lo:k * hi] for o, k in zip(outputs, per)))
        except BaseException as exc:  # re-raised in the calling thread
            errors.append(exc)

    workers = [threading.Thread(target=part, args=(i,), daemon=True) for i in range(1, parts)]
    for w in workers:
        w.start()
    part(0)
    for w in workers:
        w.join()
    if errors:
        raise errors[0]
    return sum(rets)


def run(name: str, n: int, inputs: tuple, scalars: tuple, outputs: tuple, module: types.ModuleType = _loops) -> int:
    """Run loop ``name`` of ``module`` on flat inputs and outputs: compiled, or interpreted for a few poses.

    Parameters
    ----------
    name : str
        The loop (one of ``module.LOOPS``).
    n : int
        Number of poses [-]; each input holds ``n`` values, each output a multiple of ``n``.
    inputs : tuple of ndarray
        Contiguous 1-D float64 inputs (see :func:`flat`).
    scalars : tuple
        The loop's scalar arguments.
    outputs : tuple of ndarray
        Contiguous 1-D outputs, written in place.
    module : module, optional
        The module of loops (default: the kinematics loops).

    Returns
    -------
    int
        The loop's return value (counts summed over the threads).
    """
    global _interpreted
    if module.__name__ in _COMPILED or n > INTERPRET_MAX or _interpreted + n > INTERPRET_BUDGET:
        return _split(compiled(module)[name], n, inputs, scalars, outputs)
    _interpreted += n
    lists = [o.tolist() for o in outputs]
    ret = getattr(module, name)(*(v.tolist() for v in inputs), *scalars, *lists)
    for o, values in zip(outputs, lists):
        o[:] = values
    return ret


def flat(v: np.ndarray) -> np.ndarray:
    """A read-only contiguous 1-D float64 view of ``v`` (a copy only when ``v`` is not contiguous).

    Parameters
    ----------
    v : array_like
        Any shape.

    Returns
    -------
    ndarray
        1-D, float64, read-only.
    """
    v = np.ascontiguousarray(v, dtype=np.float64).reshape(-1).view()
    v.flags.writeable = False
    return v


def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(sin x, cos x)`` of the kernels' trigonometry, elementwise (for tests and benchmarks).

    Parameters
    ----------
    x : array_like
        Angles [rad], any shape.

    Returns
    -------
    sin, cos : ndarray
        Same shape as ``x``, float64.
    """
    x = np.asarray(x, dtype=np.float64)
    s, c = np.empty(x.shape), np.empty(x.shape)
    run("_sincos_loop", x.size, (flat(x),), (), (s.reshape(-1), c.reshape(-1)))
    return s, c


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The IK kernel's ``atan2(y, x)`` [rad] in [-pi, pi], elementwise (for tests and benchmarks).

    Parameters
    ----------
    y, x : array_like
        Broadcastable coordinates.

    Returns
    -------
    ndarray
        The angle [rad]; NaN where both are zero or both infinite.
    """
    y, x = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = np.empty(x.shape)
    run("_atan2_loop", x.size, (flat(y), flat(x)), (), (out.reshape(-1),))
    return out


def fk(q1: np.ndarray, q2: np.ndarray, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Tip (x, y) [m] of equal-shape float64 arrays q1, q2 [rad] (the loop of :func:`closed_form.forward`)."""
    x, y = np.empty(q1.shape), np.empty(q1.shape)
    run("_fk_loop", x.size, (flat(q1), flat(q2)), (float(a), float(b)), (x.reshape(-1), y.reshape(-1)))
    return x, y


def jacobian(q1: np.ndarray, q2: np.ndarray, a: float, b: float) -> np.ndarray:
    """Jacobian [m/rad], shape ``q1.shape + (2, 2)``, of equal-shape float64 arrays q1, q2 [rad]."""
    jac = np.empty(q1.shape + (2, 2))
    run("_jacobian_loop", q1.size, (flat(q1), flat(q2)), (float(a), float(b)), (jac.reshape(-1),))
    return jac


def ik(x: np.ndarray, y: np.ndarray, a: float, b: float, sign: float, tol: float,
       limits: tuple[float, float, float, float] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One IK branch of equal-shape float64 arrays x, y [m]: ``(q1, q2, status, pending)``.

    ``status`` holds the IKStatus codes, plus ``LIMIT_PENDING`` for the ``pending`` valid entries outside
    ``limits`` ``(lo1, hi1, lo2, hi2)`` [rad] (within 1e-12 rad) that the caller still has to check.
    """
    q1, q2 = np.empty(x.shape), np.empty(x.shape)
    status = np.empty(x.shape, dtype=np.int8)
    check = limits is not None
    lo1, hi1, lo2, hi2 = limits if check else (0.0, 0.0, 0.0, 0.0)
    pending = run("_ik_loop", x.size, (flat(x), flat(y)),
                   (float(a), float(b), float(sign), float(tol), check, float(lo1), float(hi1), float(lo2), float(hi2)),
                   (q1.reshape(-1), q2.reshape(-1), status.reshape(-1)))
    return q1, q2, status, int(pending)
