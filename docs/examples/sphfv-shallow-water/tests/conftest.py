import os

# One numba thread: a few hundred particles gain nothing from more, and on a machine
# whose cores are busy (sphfv's own suite under pytest-xdist, other jobs) a parallel
# region waits for all of its threads: measured, the cold run of these tests took 57 s
# on one thread and 199 s on two, on two cores under a load of 5. Set before any test
# module imports numba.
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
# Serial loops compile faster and share the cache sphfv's own suite fills
# (sphfv.core.cache.compiles_parallel).
os.environ.setdefault("SPHFV_PARALLEL", "0")
