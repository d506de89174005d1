"""The 2 rad/s first-order low-pass at 10 Hz (thesis 8.4)."""

from __future__ import annotations

import math

import numpy as np

from flightsw.navigation import FirstOrderLowPass


def test_coefficient_is_the_exact_discretisation() -> None:
    f = FirstOrderLowPass(6, 2.0, 0.1)
    assert math.isclose(f.alpha, 1.0 - math.exp(-0.2), rel_tol=0, abs_tol=1e-16)
    assert abs(f.alpha - 0.18127) < 1e-5


def test_step_response_matches_continuous_filter_at_samples() -> None:
    f = FirstOrderLowPass(1, 2.0, 0.1)
    f.reset(np.zeros(1))
    x = np.ones(1)
    for k in range(1, 31):
        y = f.step(x)
        assert abs(y[0] - (1.0 - math.exp(-2.0 * 0.1 * k))) < 1e-14


def test_first_sample_passes_through_and_dc_gain_is_one() -> None:
    f = FirstOrderLowPass(3, 2.0, 0.1)
    v = np.array([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(f.step(v), v)
    for _ in range(200):
        f.step(v)
    np.testing.assert_allclose(f.y, v, rtol=0, atol=1e-12)


def test_noise_is_attenuated() -> None:
    rng = np.random.default_rng(0)
    f = FirstOrderLowPass(1, 2.0, 0.1)
    out = [f.step(rng.normal(size=1))[0] for _ in range(20000)]
    # variance ratio of a first-order filter on white noise: alpha / (2 - alpha)
    a = f.alpha
    assert abs(np.var(out[100:]) - a / (2 - a)) < 0.02
