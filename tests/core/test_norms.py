"""Error norms are the particle averages of the paper's eq. (51); observed orders are
log(e_{k-1}/e_k) / log(dx_{k-1}/dx_k)."""

import math

import numpy as np
import pytest

from sphfv.core.errors import ConfigError
from sphfv.core.norms import error_norms, observed_orders


def test_norms_match_hand_computed_values():
    norms = error_norms([1.0, 2.0, 3.0, -2.0], [1.0, 1.0, 1.0, 1.0])
    # |errors| = 0, 1, 2, 3: L1 = 6/4, L2 = sqrt(14/4), Linf = 3.
    assert norms == pytest.approx({"L1": 1.5, "L2": math.sqrt(3.5), "Linf": 3.0}, rel=1e-15)


def test_every_norm_of_a_constant_error_is_that_error_whatever_its_sign():
    exact = np.linspace(0.0, 1.0, 7)
    for error in (0.25, -0.25):
        norms = error_norms(exact + error, exact)
        assert norms == pytest.approx({"L1": 0.25, "L2": 0.25, "Linf": 0.25}, rel=1e-12)


def test_norms_divide_by_the_particle_count_so_repeating_the_particles_changes_nothing():
    rng = np.random.default_rng(1)
    numerical, exact = rng.normal(size=50), rng.normal(size=50)
    once = error_norms(numerical, exact)
    thrice = error_norms(np.tile(numerical, 3), np.tile(exact, 3))
    assert thrice == pytest.approx(once, rel=1e-13)


def test_linf_is_the_largest_absolute_error_and_bounds_l1_and_l2():
    norms = error_norms([0.0, 0.1, -5.0, 0.2], np.zeros(4))
    assert norms["Linf"] == 5.0
    assert norms["L1"] <= norms["L2"] <= norms["Linf"]


@pytest.mark.parametrize("numerical,exact", [
    (np.zeros(3), np.zeros(4)), (np.zeros((2, 2)), np.zeros((2, 2))),
    (np.zeros(0), np.zeros(0)), (0.0, 0.0)])
def test_norms_refuse_arrays_that_are_not_two_equal_non_empty_vectors(numerical, exact):
    with pytest.raises(ConfigError, match="error norms need two"):
        error_norms(numerical, exact)


@pytest.mark.parametrize("order", [0.5, 1.0, 2.0, 3.7, -0.8])
def test_observed_order_of_errors_c_dx_to_the_p_is_p(order):
    dx = [0.1, 0.04, 0.03, 0.011, 0.0017]
    errors = [3.2 * h ** order for h in dx]
    orders = observed_orders(dx, errors)
    assert orders[0] is None
    assert all(abs(o - order) < 1e-12 for o in orders[1:])


def test_an_order_next_to_a_zero_error_is_undefined():
    assert observed_orders([0.1, 0.05, 0.025], [0.0, 1e-3, 2.5e-4])[1:] == [None, 2.0]


@pytest.mark.parametrize("dx,errors,message", [
    ([0.1, 0.05], [1.0], "as many errors as spacings"),
    ([0.1, -0.05], [1.0, 0.5], "positive and finite"),
    ([0.1, 0.1], [1.0, 0.5], "consecutive spacings must differ"),
    ([0.1, 0.05], [1.0, -0.5], "non-negative and finite"),
    ([0.1, 0.05], [1.0, math.nan], "non-negative and finite")])
def test_observed_orders_refuse_mismatched_or_invalid_input(dx, errors, message):
    with pytest.raises(ConfigError, match=message):
        observed_orders(dx, errors)
