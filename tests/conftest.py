import os

import pytest

# Installed third-party plugins must not leak into the test run.
os.environ.setdefault("SPHFV_PLUGINS", "")
# Serial loops (numba's parallel=False): about a third less compile time, and the
# workers below run one numba thread each anyway. Results do not depend on it (chunks
# are fixed by the thread count, not by who runs them): tests/core/test_threads.py
# compares parallel and serial loops bitwise, in a process of its own.
os.environ.setdefault("SPHFV_PARALLEL", "0")
# Under pytest-xdist (``-n 2``, README's test command) the workers share the cores:
# one numba thread each, since a parallel region whose threads wait for a busy core
# stalls (the closed geometry's solve took 100 times longer on 2 threads under a load
# of 3 than on 1). Chunked loops are tested on one thread too (their chunk count is
# patched where it matters, tests/core/test_neighbours.py).
if "PYTEST_XDIST_WORKER" in os.environ:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

# ``--dist loadfile`` (README's command) hands out whole files, by default those with the
# most tests first. On an empty compile cache a file costs what it compiles, not what it
# counts, and a heavy file handed out last runs alone while the other worker idles: the
# files below, heaviest first (seconds of one core from an empty cache, each file on its
# own), are handed out before all others, which keep xdist's order. A file missing from
# the list, or a list out of date, changes the order only, never what runs.
HEAVIEST_FIRST = (
    "core/test_distributed.py",              # 550 (ranks beside the other worker), 190 warm
    "timesteppers/test_ader.py",             # 300
    "plugins/schemes/test_geometry.py",      # 210
    "plugins/schemes/test_high_order_pairs.py",  # 205
    "plugins/cases/test_mhd.py",             # 190
    "equations/test_gravity.py",             # 170
    "plugins/schemes/test_viscosity.py",     # 165
    "reconstructions/test_mls_weno.py",      # 145
    "core/test_cache.py",                    # 100 (subprocesses on empty caches)
    "plugins/test_riemann.py",               # 95
    "plugins/schemes/test_standard_sph.py",  # 80
    "plugins/schemes/test_vila.py",          # 55
)


def _rank(scope: str) -> int:
    for rank, name in enumerate(HEAVIEST_FIRST):
        if scope.replace("\\", "/").endswith(name):
            return rank
    return len(HEAVIEST_FIRST)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    if config.getvalue("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    if not hasattr(LoadFileScheduling, "_assign_work_unit"):  # another xdist: its order
        return None

    class HeaviestFirst(LoadFileScheduling):
        def _assign_work_unit(self, node):
            # The first file of the smallest rank (min keeps xdist's order among equals).
            self.workqueue.move_to_end(min(self.workqueue, key=_rank), last=False)
            super()._assign_work_unit(node)

    return HeaviestFirst(config, log)
