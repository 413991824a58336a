"""numba, when it is installed (the optional extra ``fast``), and what the
compiled kernels need to round exactly like the reference.

The reference computes dot products with ``np.dot``, which hands 3-vectors to
the BLAS: on most machines that is a chain of fused multiply-adds,
``fma(a2, b2, fma(a1, b1, fma(a0, b0, 0)))``, elsewhere a plain left-to-right
sum.  :func:`dot_mode` finds out which, once, so that a kernel's every
comparison (inside/outside, ``min_t < bv_t``) goes the way the reference's
does and the counters agree ray for ray.

Set ``RAYVIZ_NO_NUMBA=1`` to run without numba even where it is installed.
"""

from __future__ import annotations

import itertools
import os
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from fractions import Fraction
from functools import lru_cache
from typing import Any, Callable, Iterator

import numpy as np

try:  # pragma: no cover - depends on the environment
    if os.environ.get("RAYVIZ_NO_NUMBA"):
        raise ImportError("disabled by RAYVIZ_NO_NUMBA")
    import numba
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - depends on the environment
    numba = None
    HAVE_NUMBA = False


def njit(*args: Any, **kwargs: Any) -> Callable[..., Any]:
    """``numba.njit(cache=True, ...)``, or a no-op decorator without numba."""
    if HAVE_NUMBA:
        kwargs.setdefault("cache", True)
        return numba.njit(*args, **kwargs)  # type: ignore[no-any-return]
    if args and callable(args[0]):
        return args[0]  # type: ignore[no-any-return]
    return lambda f: f


if HAVE_NUMBA:
    @intrinsic
    def fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:  # pragma: no cover - compiled
        """``a * b + c`` rounded once (LLVM's ``llvm.fma.f64``)."""
        signature = types.float64(types.float64, types.float64, types.float64)

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            return builder.fma(*args)

        return signature, codegen

    prange = numba.prange
else:  # pragma: no cover - depends on the environment
    def fma(a: float, b: float, c: float) -> float:
        """``a * b + c`` rounded once (exact rational arithmetic: slow, for completeness)."""
        return float(Fraction(a) * Fraction(b) + Fraction(c))

    prange = range


@contextmanager
def dynamic_schedule(chunk: int = 1) -> Iterator[None]:
    """Within it, a ``prange`` loop hands its iterations to the threads ``chunk`` at a
    time, as each thread finishes (numba's ``parallel_chunksize``), instead of one
    equal share each up front: a thread slowed down (a busy machine, a costly part
    of the image) does not keep the others waiting.  A no-op without numba."""
    if not HAVE_NUMBA:
        yield
        return
    previous = numba.set_parallel_chunksize(chunk)
    try:
        yield
    finally:
        numba.set_parallel_chunksize(previous)


def thread_count() -> int:
    """The threads a batch may use: numba's (``numba.set_num_threads`` sets it), 1 without numba."""
    return int(numba.get_num_threads()) if HAVE_NUMBA else 1


@lru_cache(maxsize=None)
def _pool(workers: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(workers, thread_name_prefix="rayviz-batch")


def run_chunks(trace_chunk: Callable[..., None], count: int, chunk: int, *args: Any) -> None:
    """``trace_chunk(*args, first, last)`` over rays ``0:count`` on :func:`thread_count` threads,
    each taking the next run of rays as it finishes the last (so a thread slowed down keeps no
    other waiting, and no answer depends on the thread count).

    A run is ``chunk`` rays, or a multiple of it where there are many (about eight runs a
    thread: each call from Python costs some microseconds).  ``trace_chunk`` is compiled with
    ``nogil=True``: the threads trace side by side.  On one thread it is one call for all the rays."""
    workers = min(thread_count(), (count + chunk - 1) // chunk)
    if workers <= 1:
        trace_chunk(*args, 0, count)
        return
    step = chunk * max(1, count // (chunk * workers * 8))
    runs = (count + step - 1) // step
    taken = itertools.count()               # next() of it is atomic: each run goes to one thread

    def work() -> None:
        while (c := next(taken)) < runs:
            trace_chunk(*args, c * step, min(count, (c + 1) * step))

    for done in [_pool(workers).submit(work) for _ in range(workers)]:
        done.result()                       # re-raises a worker's error here


def _fused(a: np.ndarray, b: np.ndarray) -> float:
    return float(Fraction(a[2]) * Fraction(b[2])
                 + Fraction(float(Fraction(a[1]) * Fraction(b[1]) + Fraction(float(Fraction(a[0]) * Fraction(b[0]))))))


def _sequential(a: np.ndarray, b: np.ndarray) -> float:
    x, y = a.tolist(), b.tolist()
    return ((0.0 + x[0] * y[0]) + x[1] * y[1]) + x[2] * y[2]


@lru_cache(maxsize=1)
def dot_mode() -> str | None:
    """How ``np.dot`` rounds a 3-vector dot product here: ``"fma"``, ``"seq"``,
    or ``None`` if neither (then no kernel can promise the reference's counts)."""
    rng = np.random.default_rng(12345)
    a, b = rng.normal(size=(400, 3)), rng.normal(size=(400, 3))
    dots = [float(np.dot(x, y)) for x, y in zip(a, b)]
    if all(d == _fused(x, y) for d, x, y in zip(dots, a, b)):
        return "fma"
    if all(d == _sequential(x, y) for d, x, y in zip(dots, a, b)):
        return "seq"
    return None  # pragma: no cover - an unusual BLAS
