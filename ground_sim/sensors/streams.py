"""One numpy random stream per sensor, all derived from one scenario seed.

Each stream is ``SeedSequence(seed, spawn_key=(crc32(name),))``: it depends on the seed
and the sensor's name only, so adding, removing or reordering sensors does not change the
noise of the others, and the same seed gives bit-identical noise.
"""

from __future__ import annotations

import zlib

import numpy as np


def sensor_generator(seed: int, name: str) -> np.random.Generator:
    """The PCG64 generator of sensor ``name`` for scenario ``seed``."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(zlib.crc32(name.encode("utf-8")),))
    return np.random.Generator(np.random.PCG64(ss))


def error_matrix(
    rng: np.random.Generator, scale_sigma: float, misalignment_sigma: float
) -> np.ndarray:
    """``M = I + [[s_x, m_xy, m_xz], [m_yx, s_y, m_yz], [m_zx, m_zy, s_z]]`` (eqs. 8.12/8.13),
    scale factors ~ N(0, scale_sigma), misalignments ~ N(0, misalignment_sigma), drawn once.
    """
    draws = rng.standard_normal((3, 3))
    M = np.eye(3)
    for i in range(3):
        for j in range(3):
            M[i, j] += draws[i, j] * (scale_sigma if i == j else misalignment_sigma)
    return M
