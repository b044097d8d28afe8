"""Row layouts (core/columns.py): blocks sit one after another in the order declared,
their constants are their first columns, views write through to the rows, and the
midpoint rows of MLS-WENO and of the ADER predictor are one layout."""

import numpy as np
import pytest

from sphfv.core.columns import Columns
from sphfv.equations.euler import Euler
from sphfv.reconstructions.mls_weno import MLSWENO
from sphfv.timesteppers.ader import SpaceTimePredictor


def test_blocks_follow_each_other_in_the_declared_order_and_name_their_first_column():
    columns = Columns(volume=1, correction=2, edge=0, reconstruction=5, shift=2)
    assert columns.size == 10
    assert columns.names == ("volume", "correction", "edge", "reconstruction", "shift")
    assert columns.constants() == {"VOLUME": 0, "CORRECTION": 1, "EDGE": 3,
                                   "RECONSTRUCTION": 3, "SHIFT": 8}
    assert [columns.width(name) for name in columns.names] == [1, 2, 0, 5, 2]


def test_a_block_is_a_view_of_its_columns_that_writes_through():
    columns = Columns(volume=1, velocity=3)
    rows = np.zeros((4, columns.size))
    columns.block(rows, "velocity")[:] = np.arange(12.0).reshape(4, 3)
    columns.block(rows, "volume")[:, 0] = 7.0
    assert np.array_equal(rows[:, 0], np.full(4, 7.0))
    assert np.array_equal(rows[:, 1:], np.arange(12.0).reshape(4, 3))
    assert columns.block(rows, "volume").shape == (4, 1)


@pytest.mark.parametrize("widths", [{"volume": -1}, {"volume": 1.5}, {"volume": "1"}])
def test_a_width_that_is_not_a_non_negative_integer_is_refused(widths):
    with pytest.raises(ValueError, match="volume"):
        Columns(**widths)


@pytest.mark.parametrize("dimension", [1, 2, 3])
def test_the_predictor_rows_extend_the_reconstruction_rows_by_their_coefficients(dimension):
    equation = Euler(Euler.Parameters(), dimension)
    reconstruction = MLSWENO(MLSWENO.Parameters(order=2))
    predictor = SpaceTimePredictor(equation, dimension, 2, gauss=False)
    mls, ader = reconstruction.layout(equation), predictor.layout(equation)
    assert mls.names == ader.names
    assert all(mls.start(name) == ader.start(name) for name in mls.names)
    # The predictor's monomials of total degree <= 2, the constant included.
    assert ader.width("coefficients") == equation.nvar * {1: 3, 2: 6, 3: 10}[dimension]
    assert mls.width("coefficients") == equation.nvar * reconstruction.coefficient_count(dimension)
