"""Named columns of the per-particle rows that compiled functions read.

A pass over the pairs, a reconstruction and the ADER predictor each keep one row of
numbers per particle (``fields (M, F)``). :class:`Columns` declares a row as named
blocks of given widths, in order; the blocks' first columns are bound into the
compiled functions as constants named in capitals, so that compiled code reads
``fields[i, VOLUME]`` or ``fields[i, column + OWN_CONSERVED + v]`` and the layout is
written once, where the row is declared.
"""

from __future__ import annotations

import numpy as np


class Columns:
    """A row layout: ``Columns(volume=1, correction=2)`` puts ``volume`` in column 0 and
    ``correction`` in columns 1-2. A block of width 0 is allowed (a block a variant of
    the scheme leaves out: its constant still names where it would start)."""

    def __init__(self, **widths: int):
        self._start: dict[str, int] = {}
        self._width: dict[str, int] = {}
        column = 0
        for name, width in widths.items():
            if not name.isidentifier() or not isinstance(width, (int, np.integer)) or width < 0:
                raise ValueError(f"column block {name!r}: width {width!r} is not a "
                                 f"non-negative integer")
            self._start[name], self._width[name] = column, int(width)
            column += int(width)
        self.size = column

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._start)

    def start(self, name: str) -> int:
        """The first column of block ``name``."""
        return self._start[name]

    def width(self, name: str) -> int:
        return self._width[name]

    def block(self, rows: np.ndarray, name: str) -> np.ndarray:
        """The columns of block ``name`` of ``rows (M, size)``, a view ``(M, width)``."""
        start = self._start[name]
        return rows[:, start:start + self._width[name]]

    def constants(self) -> dict[str, int]:
        """Each block's first column under its name in capitals, to bind into compiled
        functions (:func:`sphfv.core.specialise.namespace`)."""
        return {name.upper(): start for name, start in self._start.items()}

    def __repr__(self) -> str:
        blocks = ", ".join(f"{name}={width}" for name, width in self._width.items())
        return f"Columns({blocks})"
