"""Which tests ask for which specialisations (compiled modules): where the suite's
compile time goes, and which specialisations only one test needs.

    python tests/benchmarks/suite_specialisations.py                     # the whole suite
    python tests/benchmarks/suite_specialisations.py tests/plugins/test_kernels.py

Runs pytest in this process (one worker; any pytest arguments pass through) and records
every module name ``core.specialise.specialise`` is asked for, with the test that asked.
Prints how many distinct specialisations the tests use, how many of them a single test
uses, and the tests that own the most of those: each costs the suite its compile time
on an empty cache (tens of seconds for a pair loop), so a test that could share
another test's configuration saves it. Subprocesses (the CLI and MPI tests) are not
seen; their in-process serial runs are. Run it with a warm cache: it times nothing.
"""

from __future__ import annotations

import sys
from collections import defaultdict

import pytest

from sphfv.core import specialise


class Census:
    """A pytest plugin: (test, module name) for every specialisation asked for."""

    def __init__(self):
        self.test = None
        self.uses = defaultdict(set)

    def pytest_configure(self, config):
        census = self

        class Recording(dict):
            def __contains__(self, name):
                census.uses[name].add(census.test)
                return dict.__contains__(self, name)

        specialise._modules = Recording(specialise._modules)

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(self, item, nextitem):
        self.test = item.nodeid
        yield
        self.test = None


def main() -> int:
    census = Census()
    status = pytest.main(["-q", "-p", "no:xdist", *(sys.argv[1:] or ["tests"])],
                         plugins=[census])
    uses = {name: tests - {None} for name, tests in census.uses.items()}
    uses = {name: tests for name, tests in uses.items() if tests}
    single = defaultdict(list)
    for name, tests in uses.items():
        if len(tests) == 1:
            single[next(iter(tests))].append(name.rsplit(".", 1)[-1])
    kinds = defaultdict(int)
    for name in uses:
        kinds[name.rsplit(".", 1)[-1].rsplit("_", 1)[0]] += 1
    print(f"\n{len(uses)} specialisations used by the tests "
          f"({', '.join(f'{k} {n}' for k, n in sorted(kinds.items()))}); "
          f"{sum(map(len, single.values()))} of them by one test only:")
    for test, names in sorted(single.items(), key=lambda item: (-len(item[1]), item[0])):
        print(f"{len(names):3d}  {test}  ({' '.join(sorted(names))})")
    return int(status)


if __name__ == "__main__":
    sys.exit(main())
