"""How many threads the compiled loops use.

The loops split their particles into one chunk per thread (one chunk in all below a
few thousand particles) and run the chunks with numba's ``prange``; chunk c always covers the same particles and partial sums are added
in chunk order, so the results do not depend on which thread ran which chunk.
"""

from __future__ import annotations

import numba


def thread_count() -> int:
    """Threads used for chunked loops: numba's thread count (``NUMBA_NUM_THREADS`` or
    ``numba.set_num_threads``)."""
    return numba.get_num_threads()
