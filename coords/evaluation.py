"""The evaluation engine behind :meth:`coords.Scheme.__call__`: chunks of points on threads.

The rows to evaluate are cut into chunks so that the scratch memory of one chunk stays within
:data:`WORKING_SET_BYTES`, and the chunks run on :data:`NUM_THREADS` threads (one chunk in flight
per thread), each writing its rows of the preallocated output arrays.  Rows outside the cage get
NaN and are never passed to the scheme.  The result does not depend on the chunking: every row
goes through the same kernels whichever chunk holds it (``tests/test_registry.py`` compares a
one-thread, one-chunk run with threaded, chunked ones).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Iterable

import numpy as np
from threadpoolctl import threadpool_limits


def _threads_from_environment() -> int:
    value = os.environ.get("COORDS_NUM_THREADS")
    if value is None:
        return os.cpu_count() or 1
    try:
        threads = int(value)
    except ValueError:
        threads = 0
    if threads < 1:
        raise ValueError(f"COORDS_NUM_THREADS must be a positive integer (threads evaluating "
                         f"chunks), got {value!r}")
    return threads


# Bytes of scratch memory one evaluation chunk may use (beyond the returned arrays); one chunk
# is in flight per thread.
WORKING_SET_BYTES = 32 * 2**20
# Threads evaluating chunks concurrently (environment variable COORDS_NUM_THREADS, default: all
# cores).  Kernels are single-threaded numba functions that release the GIL, and BLAS is limited
# to one thread meanwhile: nesting numba's and OpenBLAS's thread pools made evaluation 2x slower
# (measured with coords.compare.benchmark).
NUM_THREADS = _threads_from_environment()


def run_chunks(work: Callable[[int], None], starts: Iterable[int], threads: int | None = None) -> None:
    """Call ``work(start)`` for every start, on ``threads`` threads with single-threaded BLAS.

    Parameters
    ----------
    work : callable
        ``work(start)`` processes the chunk beginning at row ``start``.
    starts : iterable of int
    threads : int, optional
        Default :data:`NUM_THREADS`.  With one thread, or one chunk, the calls run in order in
        the calling thread (no pool, BLAS left as it is).

    Raises
    ------
    Exception
        The first failing chunk's exception (in the order of ``starts``): on threads, re-raised
        after the other chunks have finished; on one thread, at once (later chunks do not run).
    """
    threads = NUM_THREADS if threads is None else threads
    starts = list(starts)
    if len(starts) <= 1 or threads == 1:
        for start in starts:
            work(start)
        return
    with threadpool_limits(limits=1, user_api="blas"), ThreadPoolExecutor(threads) as pool:
        for future in [pool.submit(work, s) for s in starts]:
            future.result()  # re-raises a worker's exception


def chunk_size(n: int, floats_per_point: int, threads: int | None = None) -> int:
    """Rows per chunk for ``n`` points that each need ``floats_per_point`` scratch floats.

    As many as :data:`WORKING_SET_BYTES` allows, but no more than ``n / threads`` (rounded up)
    so that every thread gets work, and at least 256 so that per-chunk overhead stays small.
    """
    threads = NUM_THREADS if threads is None else threads
    chunk = max(1, WORKING_SET_BYTES // (8 * floats_per_point))
    return min(chunk, max(256, -(-n // threads)))


def evaluate_rows(evaluate: Callable[[slice | np.ndarray], dict[str, np.ndarray]],
                  inside: np.ndarray, shapes: dict[str, tuple[int, ...]], floats_per_point: int,
                  threads: int | None = None, order: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Fill output arrays chunk by chunk with ``evaluate(rows)`` for the rows inside.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(rows)`` with ``rows`` a slice or an integer index array (rows inside only)
        returns a dict of arrays whose first axis runs over those rows.
    inside : (N,) bool
        Rows to evaluate; the others get NaN.
    shapes : dict
        Output name -> shape, each with first axis N.
    floats_per_point : int
        Scratch floats one row needs (sizes the chunks).
    threads : int, optional
        Default :data:`NUM_THREADS`.
    order : (N,) int, optional
        A permutation of the rows: chunks are cut from the rows in this order (``order[0]``
        first), so that rows a scheme works on together share a chunk; each chunk writes its
        rows where they belong, so the output is in the original order all the same.

    Returns
    -------
    dict of arrays with ``shapes``
    """
    threads = NUM_THREADS if threads is None else threads
    n = len(inside)
    arrays = {k: np.empty(s) for k, s in shapes.items()}
    chunk = chunk_size(n, floats_per_point, threads)

    def work_ordered(start):
        rows = order[start:min(n, start + chunk)]
        keep = inside[rows]
        for target in arrays.values():
            target[rows[~keep]] = np.nan
        rows = rows[keep]
        if rows.size:
            part = evaluate(rows)
            for key, target in arrays.items():
                target[rows] = part[key]

    def work(start):
        stop = min(n, start + chunk)
        keep = inside[start:stop]
        if keep.all():  # the common case: contiguous rows, no index arrays
            part = evaluate(slice(start, stop))
            for key, target in arrays.items():
                target[start:stop] = part[key]
            return
        rows = start + np.flatnonzero(keep)
        for target in arrays.values():
            target[start:stop][~keep] = np.nan
        if rows.size:
            part = evaluate(rows)
            for key, target in arrays.items():
                target[rows] = part[key]

    run_chunks(work if order is None else work_ordered, range(0, n, chunk), threads)
    return arrays


__all__ = ["WORKING_SET_BYTES", "NUM_THREADS", "run_chunks", "chunk_size", "evaluate_rows"]
