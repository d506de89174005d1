"""First-order low-pass filter on the tracker's input (thesis 8.4: 2 rad/s, run at 10 Hz).

``y_k = y_{k-1} + alpha (x_k - y_{k-1})`` with ``alpha = 1 - exp(-omega_b T)``: the exact
discretisation (zero-order hold input) of ``dy/dt = omega_b (x - y)`` at sample period
``T``. With 2 rad/s at 10 Hz, ``alpha = 0.18127``; the DC gain is exactly one.

What is filtered (see docs/navigation.md): the thesis smooths "the noisy estimated state"
before the tracker. Filtering the inertial position itself would lag it by ``1/omega_b =
0.5 s``, i.e. some 850 m at the PDI speed of 1.7 km/s, so the flight software filters the
*tracking error* ``Delta x = x_hat - x_ref(t)`` (6 components), which moves slowly and is
what the tracker feeds back (eq. 7.19).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class FirstOrderLowPass:
    """``n``-channel first-order low-pass, break ``break_rad_s`` [rad/s], period ``dt_s``."""

    def __init__(self, n: int, break_rad_s: float, dt_s: float) -> None:
        if not (break_rad_s > 0.0 and dt_s > 0.0):
            raise ValueError("break_rad_s and dt_s must be positive")
        self.alpha = 1.0 - math.exp(-break_rad_s * dt_s)
        self.y = np.zeros(n)
        self._d = np.zeros(n)
        self.initialised = False

    def reset(self, x0: Array | None = None) -> None:
        """Start from ``x0`` (or wait for the first sample, which then passes through)."""
        if x0 is None:
            self.y[:] = 0.0
            self.initialised = False
        else:
            self.y[:] = x0
            self.initialised = True

    def step(self, x: Array) -> Array:
        """Filter one sample; returns the output buffer (the filter's own ``y``)."""
        if not self.initialised:
            self.y[:] = x
            self.initialised = True
            return self.y
        np.subtract(x, self.y, out=self._d)
        self._d *= self.alpha
        self.y += self._d
        return self.y
