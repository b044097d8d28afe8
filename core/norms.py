"""Error norms over particles (paper eq. 51) and observed orders of convergence.

``L_q = (sum_j |q_n - q_e|^q / N_p)^(1/q)`` for q = 1, 2 and ``L_inf = max_j |q_n - q_e|``:
the norms are particle averages, not volume-weighted integrals, as in the paper's
Tables 3-4, so they are comparable with them whatever the particles' volumes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import ConfigError


def error_norms(numerical, exact) -> dict[str, float]:
    """``{"L1", "L2", "Linf"}`` of ``numerical - exact`` over the particles (eq. 51).

    numerical, exact: (N,) values of one field at the N_p = N particles, in the field's
    units; the norms are in the same units. Raises ConfigError unless both are
    one-dimensional of the same non-zero length.
    """
    numerical = np.asarray(numerical, dtype=float)
    exact = np.asarray(exact, dtype=float)
    if numerical.ndim != 1 or numerical.shape != exact.shape or numerical.size == 0:
        raise ConfigError(f"error norms need two (N,) arrays with N > 0, got shapes "
                          f"{numerical.shape} and {exact.shape}")
    error = np.abs(numerical - exact)
    return {"L1": float(np.mean(error)), "L2": float(np.sqrt(np.mean(error * error))),
            "Linf": float(np.max(error))}


def observed_orders(dx: Sequence[float], errors: Sequence[float]) -> list[float | None]:
    """Orders ``log(e_{k-1}/e_k) / log(dx_{k-1}/dx_k)`` between consecutive resolutions.

    dx: (K,) particle spacings, positive and pairwise different between neighbours;
    errors: (K,) errors at those spacings, non-negative. Entry 0 is None (no previous
    resolution), and so is any entry where either error is zero, whose order is undefined.
    """
    dx = [float(v) for v in dx]
    errors = [float(v) for v in errors]
    if len(dx) != len(errors):
        raise ConfigError(f"observed orders need as many errors as spacings, got "
                          f"{len(errors)} errors for {len(dx)} spacings")
    if not all(v > 0 and math.isfinite(v) for v in dx):
        raise ConfigError(f"spacings must be positive and finite, got {dx}")
    if not all(v >= 0 and math.isfinite(v) for v in errors):
        raise ConfigError(f"errors must be non-negative and finite, got {errors}")
    if any(a == b for a, b in zip(dx, dx[1:])):
        raise ConfigError(f"consecutive spacings must differ, got {dx}")
    orders: list[float | None] = [None] if dx else []
    for k in range(1, len(dx)):
        if errors[k - 1] == 0 or errors[k] == 0:
            orders.append(None)
        else:
            orders.append(math.log(errors[k - 1] / errors[k]) / math.log(dx[k - 1] / dx[k]))
    return orders
