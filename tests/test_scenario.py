"""Scenario files: the shipped reference mission and every class of bad input (issue 2)."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flightsw.errors import ConfigError
from flightsw.mission import load_scenario, reference_scenario_path
from flightsw.mission.geometry import gate_state_I, pdi_state_I, site_frame


@pytest.fixture(scope="module")
def ref():
    return load_scenario()


@pytest.fixture()
def ref_text() -> str:
    return reference_scenario_path().read_text()


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scenario.toml"
    p.write_text(text)
    return p


def replace_line(text: str, key: str, new_value: str, table: str | None = None) -> str:
    """Replace ``key = ...`` (first occurrence after ``[table]`` if given)."""
    start = text.index(f"[{table}]") if table else 0
    m = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M).search(text, start)
    assert m, key
    return text[: m.start()] + f"{key} = {new_value}" + text[m.end() :]


def test_reference_matches_thesis_chapter_2(ref):
    assert ref.vehicle.dry_mass_kg == 900.0
    assert ref.vehicle.wet_mass_kg == pytest.approx(1757.66, abs=0.01)  # 50 % fuel, Table 2.1
    assert ref.vehicle.propellant_mass_kg == pytest.approx(0.5 * ref.vehicle.propellant_capacity_kg)
    assert ref.approach_gate.r_L_m == (0.0, -1265.0, 1625.0)  # eq. 2.7
    assert ref.approach_gate.v_L_m_s == (0.0, 67.0, -60.0)
    assert ref.terminal_gate.r_L_m == (0.0, 0.0, 15.0)  # eq. 2.8
    assert ref.terminal_gate.v_L_m_s == (0.0, 0.0, -1.5)
    assert ref.approach_gate.time_of_flight_s == 660.0
    assert ref.terminal_gate.time_of_flight_s == 52.0
    assert ref.total_time_of_flight_s == 712.0
    assert ref.requirements.position_m == (1.5, 1.5, 1.0)  # Table 2.3
    assert ref.requirements.rate_deg_s == (2.5, 2.5, 2.5)
    assert ref.vehicle.engine.thrust_min_N == 416.5 and ref.vehicle.engine.thrust_max_N == 3820.0


def test_pdi_state_10_km_perilune_about_1_7_km_s(ref):
    r_I, v_I = pdi_state_I(ref)
    altitude = np.linalg.norm(r_I) - ref.moon.surface_radius_m
    assert altitude == pytest.approx(10_000.0, abs=1e-6)
    assert np.linalg.norm(v_I) == pytest.approx(1695.9, abs=0.5)  # "1.7 km/s" (A.3)
    assert abs(r_I @ v_I) < 1e-3 * np.linalg.norm(r_I)  # perilune: horizontal velocity
    # 630 km of surface arc before the site, flying east on the equator
    site = site_frame(ref).r_site_C
    arc = ref.moon.surface_radius_m * math.acos(
        r_I @ site / (np.linalg.norm(r_I) * np.linalg.norm(site))
    )
    assert arc == pytest.approx(630e3, rel=1e-9)
    assert r_I[1] < 0 and v_I[1] > 0  # approaching from the west, heading east
    # energy of the 10 x 100 km ellipse
    a = ref.moon.surface_radius_m + 55e3
    eps = 0.5 * v_I @ v_I - ref.moon.gm_m3_s2 / np.linalg.norm(r_I)
    assert eps == pytest.approx(-ref.moon.gm_m3_s2 / (2 * a), rel=1e-12)


def test_gate_moves_with_surface(ref):
    r0, _ = gate_state_I(ref, ref.approach_gate, 0.0)
    r1, v1 = gate_state_I(ref, ref.approach_gate, 660.0)
    # ch. 6: the AG moves about 3 km in 660 s at the equator, and its velocity gains ~4.6 m/s
    assert 2.8e3 < np.linalg.norm(r1 - r0) < 3.2e3
    _, v_static = gate_state_I(ref, ref.approach_gate, 660.0, rotation=False)
    assert 4.5 < np.linalg.norm(v1 - v_static) < 4.7


# --- bad input: each class gives a clear error naming file, key path and allowed range ---


def expect(tmp_path, text, *fragments):
    p = write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_scenario(p)
    msg = str(exc.value)
    assert str(p) in msg
    for f in fragments:
        assert f in msg, msg
    return msg


def test_wrong_type(tmp_path, ref_text):
    text = replace_line(ref_text, "dry_mass_kg", '"heavy"')
    expect(tmp_path, text, "vehicle.dry_mass_kg", "expected a number", "kg")


def test_bool_is_not_a_number(tmp_path, ref_text):
    expect(
        tmp_path,
        replace_line(ref_text, "isp_s", "true"),
        "vehicle.engine.isp_s",
        "expected a number",
    )


def test_negative_mass(tmp_path, ref_text):
    expect(
        tmp_path,
        replace_line(ref_text, "dry_mass_kg", "-900.0"),
        "vehicle.dry_mass_kg",
        "out of range",
        "(0, inf) kg",
    )


def test_nan_rejected(tmp_path, ref_text):
    expect(
        tmp_path,
        replace_line(ref_text, "thrust_max_N", "nan"),
        "vehicle.engine.thrust_max_N",
        "finite",
    )


def test_inf_rejected(tmp_path, ref_text):
    expect(tmp_path, replace_line(ref_text, "downrange_m", "inf"), "pdi.downrange_m", "finite")


def test_thrust_min_not_below_max(tmp_path, ref_text):
    text = replace_line(ref_text, "thrust_min_N", "4000.0")
    expect(tmp_path, text, "vehicle.engine.thrust_min_N", "must be smaller than thrust_max_N")


def test_dt_not_dividing_tf(tmp_path, ref_text):
    text = replace_line(ref_text, "dt_s", "7.0", table="guidance.mbp")
    expect(tmp_path, text, "guidance.mbp.dt_s", "does not divide", "660")


def test_unknown_key_lists_allowed(tmp_path, ref_text):
    text = ref_text.replace("[pdi]\n", "[pdi]\nperilune_alt_m = 3.0\n")
    msg = expect(tmp_path, text, "pdi.perilune_alt_m", "unknown key")
    assert "allowed keys: perilune_altitude_m, apolune_altitude_m, downrange_m" in msg


def test_unknown_table(tmp_path, ref_text):
    expect(tmp_path, ref_text + "\n[wind]\nspeed = 3\n", "unknown key 'wind'", "allowed keys:")


def test_missing_key(tmp_path, ref_text):
    text = re.sub(r"^isp_s\s*=.*$", "", ref_text, flags=re.M)
    expect(tmp_path, text, "vehicle.engine.isp_s", "missing key", "(0, 10000] s")


def test_missing_table(tmp_path, ref_text):
    data = tomllib.loads(ref_text)
    del data["requirements"]
    text = (
        ref_text[: ref_text.index("[requirements]")] + ref_text[ref_text.index("[guidance.mbp]") :]
    )
    assert "requirements" not in tomllib.loads(text)
    expect(tmp_path, text, "requirements", "missing table")


def test_wrong_vector_length(tmp_path, ref_text):
    text = replace_line(ref_text, "r_L_m", "[0.0, -1265.0]", table="approach_gate")
    expect(tmp_path, text, "approach_gate.r_L_m", "3 values")


def test_out_of_range_latitude(tmp_path, ref_text):
    expect(
        tmp_path, replace_line(ref_text, "lat_deg", "95.0"), "landing_site.lat_deg", "[-90, 90] deg"
    )


def test_propellant_over_capacity(tmp_path, ref_text):
    text = replace_line(ref_text, "propellant_mass_kg", "2000.0")
    expect(tmp_path, text, "vehicle.propellant_mass_kg", "exceeds the tank capacity", "1715.32")


def test_invalid_toml_syntax(tmp_path):
    expect(tmp_path, "[moon\nx = 1", "invalid TOML")


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read file"):
        load_scenario(tmp_path / "nope.toml")
