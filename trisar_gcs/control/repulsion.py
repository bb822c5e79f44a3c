"""The paper's linear repulsion term for neighbours and obstacles, for all agents in one call.

r_i = k_rep * sum_j unit(p_i - p_j) * (d_safe - d_ij) / d_safe over every neighbour or obstacle j
strictly closer than d_safe; for an obstacle p_j is the nearest point of its (uninflated) box.
A coincident pair (d = 0) has no direction and contributes nothing.

Pure core: the loops are compiled (`kernels.repulsion`).
"""

from __future__ import annotations

import numpy as np

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.params import AvoidanceParams


def repulsion_velocities(
    pos_enu_m: np.ndarray, boxes: BoxArrays, avoidance: AvoidanceParams
) -> np.ndarray:
    """Return the repulsion velocity (N, 3) in m/s of every agent from neighbours and boxes."""
    from trisar_gcs.control import kernels  # numba, loaded on first use (kernels.py says why)

    return kernels.repulsion(
        kernels.frozen(pos_enu_m),
        kernels.frozen(boxes.min_enu_m),
        kernels.frozen(boxes.max_enu_m),
        float(avoidance.d_safe_m),
        float(avoidance.k_rep_m_s),
    )
