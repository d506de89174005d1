"""Gravity model (issue 4, item 1): GRGM1200A coefficients, cache, spherical harmonics.

References independent of the code under test: pyshtools (when installed), a plain numpy
forward-column evaluation of the potential written here (thesis eqs. 3.23/3.24 with the
standard normalised recursion, evaluated by numerical differentiation for the gradient),
and rows read directly from the PDS table.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsw.errors import ConfigError
from ground_sim.environment import SphericalHarmonicGravity, load_gravity_field, point_mass_accel
from ground_sim.environment import gravity_field as gf

R_MOON = 1738.0e3


def _random_points(rng: np.random.Generator, n: int, alt_lo: float, alt_hi: float) -> np.ndarray:
    v = rng.standard_normal((n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    r = R_MOON + rng.uniform(alt_lo, alt_hi, n)
    return v * r[:, None]


def reference_potential(field: gf.GravityField, degree: int, r_C: np.ndarray) -> float:
    """Eq. 3.23 with fully normalised Legendre functions from the standard forward-column
    recursion on Pbar_nm itself (no scaling, no Horner), cos/sin(m lambda) from numpy."""
    x, y, z = (float(c) for c in r_C)
    r = math.sqrt(x * x + y * y + z * z)
    t = z / r
    u = math.sqrt(max(0.0, 1.0 - t * t))
    lam = math.atan2(y, x)
    P = np.zeros((degree + 1, degree + 1))
    P[0, 0] = 1.0
    for m in range(1, degree + 1):
        f = math.sqrt(3.0) if m == 1 else math.sqrt((2 * m + 1) / (2 * m))
        P[m, m] = f * u * P[m - 1, m - 1]
    for m in range(0, degree + 1):
        for n in range(m + 1, degree + 1):
            a = math.sqrt((2 * n - 1) * (2 * n + 1) / ((n - m) * (n + m)))
            b = 0.0
            if n - m > 1:
                b = math.sqrt(
                    (2 * n + 1) * (n + m - 1) * (n - m - 1) / ((n - m) * (n + m) * (2 * n - 3))
                )
            P[n, m] = a * t * P[n - 1, m] - (b * P[n - 2, m] if n >= 2 else 0.0)
    m = np.arange(degree + 1)
    cos_m, sin_m = np.cos(m * lam), np.sin(m * lam)
    total = 0.0
    for n in range(degree + 1):
        row = P[n, : n + 1] * (
            field.C[n, : n + 1] * cos_m[: n + 1] + field.S[n, : n + 1] * sin_m[: n + 1]
        )
        total += (R_MOON / r) ** n * float(np.sum(row))
    return field.gm_m3_s2 / r * total


def fd_gradient(fun, x: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order central differences of a scalar function."""
    g = np.zeros(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        g[i] = (-fun(x + 2 * e) + 8 * fun(x + e) - 8 * fun(x - e) + fun(x - 2 * e)) / (12 * h)
    return g


@pytest.fixture(scope="module")
def field150() -> gf.GravityField:
    return load_gravity_field(150)


def test_header_constants_and_rows_match_the_pds_table(field150: gf.GravityField) -> None:
    path = gf.grgm1200a_path()
    with path.open() as fh:
        header = fh.readline().split(",")
        rows = [fh.readline().split(",") for _ in range(200)]
    assert field150.radius_m == float(header[0]) * 1e3 == 1738.0e3
    assert field150.gm_m3_s2 == float(header[1]) * 1e9
    for row in rows:
        n, m = int(row[0]), int(row[1])
        assert field150.C[n, m] == float(row[2])
        assert field150.S[n, m] == float(row[3])
    assert field150.C[0, 0] == 1.0
    assert field150.C[2, 0] == pytest.approx(-9.0884339347424299e-05, rel=0, abs=0)
    assert not np.any(field150.C[1]) and not np.any(field150.S[1])
    assert field150.degree == 150


def test_cache_is_written_atomically_and_reused(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PINPOINT_CACHE_DIR", str(tmp_path))
    gf._load_cached.cache_clear()
    try:
        f1 = load_gravity_field(30)
        files = sorted(tmp_path.glob("grgm1200a_*_n*.npz"))
        assert len(files) == 1 and files[0].name.endswith("_n200.npz")
        assert not list(tmp_path.glob("*.tmp"))
        gf._load_cached.cache_clear()
        f2 = load_gravity_field(120)  # served by the degree-200 cache file
        assert sorted(tmp_path.glob("*.npz")) == files
        np.testing.assert_array_equal(f2.C[:31, :31], f1.C)
        np.testing.assert_array_equal(f2.S[:31, :31], f1.S)
        direct_C, direct_S, _, _ = gf.parse_shadr(gf.grgm1200a_path(), 120)
        np.testing.assert_array_equal(f2.C, direct_C)
        np.testing.assert_array_equal(f2.S, direct_S)
        # a damaged cache file is re-parsed and replaced
        files[0].write_bytes(b"not a zip file")
        gf._load_cached.cache_clear()
        f3 = load_gravity_field(120)
        np.testing.assert_array_equal(f3.C, direct_C)
    finally:
        gf._load_cached.cache_clear()


@pytest.mark.parametrize("bad", [-1, 1201, 2.5, True, "100"])
def test_bad_degree_is_a_config_error(bad) -> None:
    with pytest.raises(ConfigError, match=r"gravity degree.*\[0, 1200\]"):
        load_gravity_field(bad)


def test_degree_zero_is_the_point_mass(field150: gf.GravityField) -> None:
    g = SphericalHarmonicGravity(field150, 0)
    rng = np.random.default_rng(3)
    for r in _random_points(rng, 20, 0.0, 5e6):
        a = g.accel_C(r)
        np.testing.assert_allclose(a, point_mass_accel(r, field150.gm_m3_s2), rtol=1e-14)
        assert g.potential(r) == pytest.approx(field150.gm_m3_s2 / np.linalg.norm(r), rel=1e-15)


def test_degree_150_vs_pyshtools(field150: gf.GravityField) -> None:
    pysh = pytest.importorskip("pyshtools")
    g = SphericalHarmonicGravity(field150, 150)
    cilm = np.zeros((2, 151, 151))
    cilm[0], cilm[1] = field150.C, field150.S
    rng = np.random.default_rng(7)
    worst = worst_pert = 0.0
    for r_C in _random_points(rng, 25, -2.0e3, 150e3):
        r = float(np.linalg.norm(r_C))
        lat = math.degrees(math.asin(r_C[2] / r))
        lon = math.degrees(math.atan2(r_C[1], r_C[0]))
        g_r, g_th, g_ph = pysh.gravmag.MakeGravGridPoint(
            cilm, field150.gm_m3_s2, field150.radius_m, r, lat, lon
        )
        th, lo = math.radians(90.0 - lat), math.radians(lon)
        e_r = r_C / r
        e_th = np.array([math.cos(th) * math.cos(lo), math.cos(th) * math.sin(lo), -math.sin(th)])
        e_ph = np.array([-math.sin(lo), math.cos(lo), 0.0])
        a_ref = g_r * e_r + g_th * e_th + g_ph * e_ph
        a = g.accel_C(r_C)
        worst = max(worst, np.linalg.norm(a - a_ref) / np.linalg.norm(a_ref))
        pert, pert_ref = (
            a - point_mass_accel(r_C, field150.gm_m3_s2),
            a_ref - point_mass_accel(r_C, field150.gm_m3_s2),
        )
        worst_pert = max(worst_pert, np.linalg.norm(pert - pert_ref) / np.linalg.norm(pert_ref))
    assert worst < 1e-10
    assert worst_pert < 1e-8  # the non-central part alone (~1e-4 of the total)


def test_potential_matches_an_independent_evaluation(field150: gf.GravityField) -> None:
    g = SphericalHarmonicGravity(field150, 150)
    rng = np.random.default_rng(11)
    for r_C in _random_points(rng, 6, 0.0, 100e3):
        V_ref = reference_potential(field150, 150, r_C)
        assert g.potential(r_C) == pytest.approx(V_ref, rel=1e-13)


def test_acceleration_is_the_gradient_of_the_independent_potential(
    field150: gf.GravityField,
) -> None:
    """Finite differences of the reference potential (always runs, no optional package)."""
    degree = 60
    g = SphericalHarmonicGravity(field150, degree)
    rng = np.random.default_rng(5)
    for r_C in _random_points(rng, 4, 5e3, 50e3):
        grad = fd_gradient(lambda x: reference_potential(field150, degree, x), r_C, 25.0)
        a = g.accel_C(r_C)
        assert np.linalg.norm(a - grad) / np.linalg.norm(a) < 1e-10
        # the perturbation part alone, so the check is not hidden behind the central term
        pert = a - point_mass_accel(r_C, field150.gm_m3_s2)
        pert_fd = grad - point_mass_accel(r_C, field150.gm_m3_s2)
        assert np.linalg.norm(pert - pert_fd) / np.linalg.norm(pert) < 1e-6


def test_kernel_gradient_of_own_potential_at_degree_150(field150: gf.GravityField) -> None:
    g = SphericalHarmonicGravity(field150, 150)
    rng = np.random.default_rng(13)
    for r_C in _random_points(rng, 10, 0.0, 100e3):
        grad = fd_gradient(g.potential, r_C, 100.0)
        a = g.accel_C(r_C)
        assert np.linalg.norm(a - grad) / np.linalg.norm(a) < 1e-10


def test_degree_660_is_finite_everywhere_including_the_poles() -> None:
    field = load_gravity_field(660)
    g = SphericalHarmonicGravity(field, 660)
    rng = np.random.default_rng(17)
    pts = list(_random_points(rng, 20, -1e3, 20e3))
    for z_sign in (1.0, -1.0):
        pts.append(np.array([0.0, 0.0, z_sign * 1.7474e6]))  # exactly on the spin axis
        pts.append(np.array([1e-3, 2e-3, z_sign * 1.7474e6]))  # 1 mm off it
        pts.append(np.array([1.7474e6 * 1e-9, 0.0, z_sign * 1.7474e6]))
    accs = []
    for r in pts:
        a = g.accel_C(r)
        V = g.potential(r)
        assert np.all(np.isfinite(a)) and math.isfinite(V)
        assert 1.55 < np.linalg.norm(a) < 1.67  # lunar surface gravity
        accs.append(a)
    # continuity at the poles: 1-2 mm off the axis the field differs only by its gradient
    for k in (20, 23):
        np.testing.assert_allclose(accs[k + 1], accs[k], rtol=0, atol=1e-8)
        np.testing.assert_allclose(accs[k + 2], accs[k], rtol=0, atol=1e-8)


def test_high_degree_converges_and_deep_below_reference_sphere_does_not_overflow() -> None:
    field = load_gravity_field(660)
    r = np.array([1.2e6, -0.8e6, 0.7e6])
    r *= 1737.4e3 / np.linalg.norm(r)
    a600 = SphericalHarmonicGravity(field, 600).accel_C(r)
    a660 = SphericalHarmonicGravity(field, 660).accel_C(r)
    assert np.linalg.norm(a660 - a600) < 5e-4  # degrees 601..660 add < 50 mGal
    far = SphericalHarmonicGravity(field, 660).accel_C(r * 40.0)  # (R/r)^660 underflows
    np.testing.assert_allclose(far, point_mass_accel(r * 40.0, field.gm_m3_s2), rtol=1e-6)
