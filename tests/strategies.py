"""Hypothesis strategies shared by the tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

finite = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)


@st.composite
def unit_quaternions(draw: st.DrawFn) -> np.ndarray:
    """Uniform-ish unit quaternions (normalised 4-vectors away from zero)."""
    v = np.array([draw(finite) for _ in range(4)])
    n = np.linalg.norm(v)
    if n < 1e-3:
        v = np.array([0.0, 0.0, 0.0, 1.0])
        n = 1.0
    return v / n


@st.composite
def vectors3(draw: st.DrawFn, scale: float = 1.0) -> np.ndarray:
    return scale * np.array([draw(finite) for _ in range(3)])


angles = st.floats(min_value=-np.pi, max_value=np.pi, allow_nan=False)
