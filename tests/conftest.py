import os

# Installed third-party plugins must not leak into the test run.
os.environ.setdefault("SPHFV_PLUGINS", "")
# Under pytest-xdist (``-n 2``, README's test command) the workers share the cores:
# one numba thread each, since a parallel region whose threads wait for a busy core
# stalls (the closed geometry's solve took 100 times longer on 2 threads under a load
# of 3 than on 1). Chunked loops are tested on one thread too (their chunk count is
# patched where it matters, tests/core/test_neighbours.py).
if "PYTEST_XDIST_WORKER" in os.environ:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
