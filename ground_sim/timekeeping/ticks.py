"""Integer time (thesis A.3; design.md, deterministic time).

One integer tick counter; every rate is an integer divisor of the tick rate; seconds are
derived as ``tick / rate`` and never accumulated.
"""

from __future__ import annotations

from dataclasses import dataclass

from flightsw.errors import ConfigError


def divisor(tick_rate_hz: int, rate_hz: float, key: str) -> int:
    """Ticks per period of ``rate_hz``; ConfigError unless it divides ``tick_rate_hz``."""
    d = tick_rate_hz / rate_hz if rate_hz > 0.0 else 0.0
    n = round(d)
    if not rate_hz > 0.0 or n < 1 or abs(d - n) > 1e-9 * n:
        allowed = [tick_rate_hz // k for k in range(1, tick_rate_hz + 1) if tick_rate_hz % k == 0]
        shown = ", ".join(f"{a:g}" for a in sorted(allowed, reverse=True)[:12])
        raise ConfigError(
            f"{rate_hz:g} Hz does not divide the tick rate {tick_rate_hz} Hz into an integer "
            f"number of ticks; allowed: {tick_rate_hz} Hz / k for an integer k ({shown} Hz...)",
            key=key,
        )
    return int(n)


@dataclass(frozen=True)
class TickClock:
    """``tick_rate_hz`` ticks per second; :meth:`seconds` converts without accumulation."""

    tick_rate_hz: int

    def seconds(self, tick: int) -> float:
        """Time of ``tick`` [s] since PDI (one division, exact for every representable tick)."""
        return tick / self.tick_rate_hz

    def ticks(self, seconds: float, key: str = "time") -> int:
        """The integer tick of ``seconds``; ConfigError if it is not on the tick grid."""
        x = seconds * self.tick_rate_hz
        n = round(x)
        if abs(x - n) > 1e-6:
            raise ConfigError(
                f"{seconds!r} s is not a multiple of 1/{self.tick_rate_hz} s", key=key
            )
        return int(n)
