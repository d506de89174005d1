"""What the truth model takes from the flight software each step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass
class ActuatorInput:
    """Main-engine thrust command [N] along +z_B and RCS torque command in B [N m].

    Held constant over an integrator step (zero-order hold, thesis A.3). ``thrust_N <= 0``
    means engine off. The SIL harness fills one instance from the flight software's
    command and reuses it.
    """

    thrust_N: float = 0.0
    torque_B_Nm: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
