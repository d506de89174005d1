"""Main-engine limits and the guidance/tracker thrust split (thesis 2.4, 4.1, 7.2.1)."""

from __future__ import annotations

from dataclasses import dataclass

from flightsw.mission.scenario import EngineConfig


@dataclass(frozen=True)
class EngineLimits:
    """Thrust bounds [N] for guidance and the whole engine, and the mass-flow constant.

    ``alpha_s_m = 1 / (g0 Isp)`` is eq. 4.4's ``a`` [s/m]; guidance plans with at most
    ``guidance_fraction * thrust_max_N`` so the tracker keeps the rest (7.2.1).
    """

    thrust_min_N: float
    thrust_max_N: float
    guidance_thrust_max_N: float
    tracker_margin_N: float
    isp_s: float
    g0_m_s2: float

    @classmethod
    def from_config(cls, engine: EngineConfig) -> EngineLimits:
        g_max = engine.guidance_fraction * engine.thrust_max_N
        return cls(
            thrust_min_N=engine.thrust_min_N,
            thrust_max_N=engine.thrust_max_N,
            guidance_thrust_max_N=g_max,
            tracker_margin_N=engine.thrust_max_N - g_max,
            isp_s=engine.isp_s,
            g0_m_s2=engine.g0_m_s2,
        )

    @property
    def exhaust_velocity_m_s(self) -> float:
        """v_e = g0 Isp (eq. 3.22) [m/s]."""
        return self.g0_m_s2 * self.isp_s

    @property
    def alpha_s_m(self) -> float:
        """Thrust-to-mass-flow ratio a = 1/(g0 Isp) (eq. 4.4) [s/m]."""
        return 1.0 / self.exhaust_velocity_m_s
