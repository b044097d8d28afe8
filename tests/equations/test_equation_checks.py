"""Every registered equation passes the shared plugin checks in 1, 2 and 3 dimensions."""

import pytest

from sphfv.core.registry import default_registry
from sphfv.core.testing import check_equation

registry = default_registry()
CASES = [(name, d) for name in registry.names("equation")
         for d in registry.get("equation", name).dimensions]


@pytest.mark.parametrize("name,dimension", CASES)
def test_registered_equation_passes_plugin_checks(name, dimension):
    cls = registry.get("equation", name)
    check_equation(cls(cls.Parameters(), dimension))


def test_check_detects_a_broken_flux():
    from numba import njit

    from sphfv.equations.euler import Euler

    @njit
    def wrong_flux(q, w, normal, params, out):
        for v in range(out.shape[0]):
            out[v] = q[v] * normal[0] * normal[0]

    class Broken(Euler):
        flux = staticmethod(wrong_flux)

    with pytest.raises(AssertionError, match="flux linear in the normal"):
        check_equation(Broken(Euler.Parameters(), 1))
