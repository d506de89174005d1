"""Scenario epochs: UTC text -> TDB Julian date for DE421 (thesis 6, third bodies).

``TT = UTC + (TAI - UTC) + 32.184 s`` with the IERS leap-second table (fixed facts, here
from 1999 on), and ``TDB - TT = 0.001657 sin g + 0.000014 sin 2g`` [s] (Explanatory
Supplement; |error| < 30 us, i.e. < 3 cm of lunar motion, far below anything here).
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass

from flightsw.errors import ConfigError

#: (UTC date from which it holds, TAI - UTC [s]). IERS Bulletin C; none announced after 2017.
_LEAP_SECONDS = (
    (_dt.datetime(1999, 1, 1), 32),
    (_dt.datetime(2006, 1, 1), 33),
    (_dt.datetime(2009, 1, 1), 34),
    (_dt.datetime(2012, 7, 1), 35),
    (_dt.datetime(2015, 7, 1), 36),
    (_dt.datetime(2017, 1, 1), 37),
)
EPOCH_MIN = _dt.datetime(1999, 1, 1)
EPOCH_MAX = _dt.datetime(2050, 1, 1)  # DE421 ends 2053-10-09
_J2000 = _dt.datetime(2000, 1, 1, 12, 0, 0)  # JD 2451545.0 on the TT scale


@dataclass(frozen=True)
class Epoch:
    """An instant as UTC text and as TDB Julian date split ``jd_whole + jd_frac`` [days]."""

    utc: str
    jd_tdb_whole: float
    jd_tdb_frac: float

    @property
    def days_from_j2000_tdb(self) -> float:
        """TDB days since J2000.0 (the IAU rotation models' argument d)."""
        return (self.jd_tdb_whole - 2451545.0) + self.jd_tdb_frac


def _tai_minus_utc(t: _dt.datetime) -> int:
    value = _LEAP_SECONDS[0][1]
    for start, dat in _LEAP_SECONDS:
        if t >= start:
            value = dat
    return value


def parse_epoch_utc(text: str, key: str = "truth.epoch_utc") -> Epoch:
    """Parse ISO 8601 UTC (``2000-01-01T00:00:00``, optional ``Z``) into an :class:`Epoch`.

    Allowed range [1999-01-01, 2050-01-01) (leap-second table and DE421 coverage).
    """
    raw = text.strip()
    if raw.endswith("Z"):
        raw = raw[:-1]
    try:
        t = _dt.datetime.fromisoformat(raw)
    except ValueError:
        raise ConfigError(
            f"{text!r} is not an ISO 8601 UTC time like 2000-01-01T00:00:00", key=key
        ) from None
    if t.tzinfo is not None:
        t = t.astimezone(_dt.UTC).replace(tzinfo=None)
    if not EPOCH_MIN <= t < EPOCH_MAX:
        raise ConfigError(
            f"{text!r} is out of range; allowed [{EPOCH_MIN:%Y-%m-%d}, {EPOCH_MAX:%Y-%m-%d})",
            key=key,
        )
    tt_minus_utc = _tai_minus_utc(t) + 32.184
    delta = t - _J2000  # UTC days from 2000-01-01T12:00 UTC, exact integer arithmetic
    days = delta.days
    secs = delta.seconds + delta.microseconds * 1e-6 + tt_minus_utc
    jd_tt_frac = secs / 86400.0
    g = math.radians(357.53 + 0.98560028 * (days + jd_tt_frac))
    tdb_minus_tt = 0.001657 * math.sin(g) + 0.000014 * math.sin(2.0 * g)
    return Epoch(
        utc=text,
        jd_tdb_whole=2451545.0 + days,
        jd_tdb_frac=jd_tt_frac + tdb_minus_tt / 86400.0,
    )
