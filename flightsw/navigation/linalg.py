"""Small dense linear algebra without allocation, for the EKF's innovation covariance.

numpy's ``linalg`` allocates its results and scipy is not allowed in a step (design.md),
so the symmetric positive-definite inverse of the (at most 6 x 6) innovation covariance is
done here by Cholesky factorisation into preallocated buffers.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def spd_inverse(S: Array, L: Array, out: Array) -> bool:
    """``out = S^-1`` for a symmetric positive-definite ``S`` (m x m), via ``S = L L^T``.

    ``L`` is an m x m work buffer (receives the Cholesky factor). Returns ``False`` and
    leaves ``out`` undefined when ``S`` is not numerically positive definite or not finite
    (the caller flags the measurement and skips it). Only the lower triangle of ``S`` is read.
    """
    m = S.shape[0]
    # Cholesky, lower triangle (row by row, Cholesky-Banachiewicz)
    for i in range(m):
        for j in range(i + 1):
            s = float(S[i, j])
            for k in range(j):
                s -= float(L[i, k]) * float(L[j, k])
            if i == j:
                if not s > 0.0 or not math.isfinite(s):
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / float(L[j, j])
    # invert L in place into out's lower triangle: W = L^-1 (lower)
    for j in range(m):
        out[j, j] = 1.0 / float(L[j, j])
        for i in range(j + 1, m):
            s = 0.0
            for k in range(j, i):
                s -= float(L[i, k]) * float(out[k, j])
            out[i, j] = s / float(L[i, i])
    # S^-1 = W^T W (symmetric); compute the lower triangle into L, then mirror to out
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for k in range(i, m):
                s += float(out[k, i]) * float(out[k, j])
            L[i, j] = s
    for i in range(m):
        for j in range(i + 1):
            v = float(L[i, j])
            out[i, j] = v
            out[j, i] = v
    return True


def symmetrize(P: Array, work: Array) -> None:
    """``P = (P + P^T) / 2`` in place (``work`` same shape as ``P``)."""
    np.add(P, P.T, out=work)
    np.multiply(work, 0.5, out=P)
