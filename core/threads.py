"""Chunked parallel execution of compiled functions that release the GIL.

Numba's ``prange`` cannot pass tuples of arrays into a parallel region, and a scheme's
data is such a tuple, so the core's pair loops run one compiled ``nogil`` call per chunk
on a pool of Python threads instead. Chunk c always covers the same particles, so the
results do not depend on which thread ran it.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba

_pool: ThreadPoolExecutor | None = None
_pool_size = 0


def thread_count() -> int:
    """Threads used for chunked loops: numba's thread count (``NUMBA_NUM_THREADS`` or
    ``numba.set_num_threads``)."""
    return numba.get_num_threads()


def run_chunks(function, chunks: int, *arguments) -> None:
    """Call ``function(c, chunks, *arguments)`` for c in range(chunks), in parallel."""
    global _pool, _pool_size
    if chunks == 1:
        function(0, 1, *arguments)
        return
    if _pool is None or _pool_size < chunks:
        if _pool is not None:
            _pool.shutdown()
        _pool = ThreadPoolExecutor(max_workers=chunks, thread_name_prefix="sphfv")
        _pool_size = chunks
    futures = [_pool.submit(function, c, chunks, *arguments) for c in range(chunks)]
    for future in futures:
        future.result()
