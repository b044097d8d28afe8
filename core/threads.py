"""How many threads and chunks the compiled loops use.

The loops split their particles into one chunk per thread (one chunk in all below
``PARALLEL_THRESHOLD`` particles) and run the chunks with numba's ``prange``; chunk c
always covers the same particles and partial sums are added in chunk order, so the
results do not depend on which thread ran which chunk, nor on whether the loops were
compiled parallel (``PARALLEL``) or serial. The exception: the closed geometry's
conjugate gradients (core/geometry.py) sum dot products as numba's parallel
reductions, whose order follows the threads (round-off, tests/core/test_threads.py).
"""

from __future__ import annotations

import numba

from .cache import decorated_parallel

# The ``parallel`` flag of every chunked loop's ``njit`` (SPHFV_PARALLEL), read when the
# loops are decorated.
PARALLEL = decorated_parallel()


def thread_count() -> int:
    """Threads used for chunked loops: numba's thread count (``NUMBA_NUM_THREADS`` or
    ``numba.set_num_threads``)."""
    return numba.get_num_threads()


# Below this many particles one chunk does the whole loop: handing work to a second
# thread costs more than the work.
PARALLEL_THRESHOLD = 4096


def chunk_count(particles: int) -> int:
    """Chunks a loop over ``particles`` particles is cut into."""
    return thread_count() if particles >= PARALLEL_THRESHOLD else 1
