"""The disjoint annuli of the joint streams, and the cells each data mode sums them into.

Around the AOA the pixels split into disjoint annuli A = [0, 2.5), B = [2.5, 10), C = [10, 14),
D = [14, 45) deg: the rho window is A + B, ring 1 is A, ring 2 is B + C and ring 3 is D (the thesis
geometry, rings 2.5, 14, 45 deg and the 10 deg window). A model of the four annuli serves every
data mode: the joint estimators use A, B, C, D; the rings alone A, B + C, D; the window alone A + B.
"""
from __future__ import annotations

import numpy as np

#: Outer radii of the disjoint annuli A, B, C, D (deg).
ANNULUS_RADII_DEG = (2.5, 10.0, 14.0, 45.0)
#: Outer radii of the sums the annuli make: the three rings (A, C, D) and the window (B).
RING_OUTER_RADII_DEG = tuple(ANNULUS_RADII_DEG[k] for k in (0, 2, 3))
WINDOW_OUTER_RADII_DEG = (ANNULUS_RADII_DEG[1],)
#: Cells per bin of each data mode, as sums of the annuli A, B, C, D (rows).
MODES = {
    "joint": np.eye(4),  # A, B, C, D
    "rings": np.array([[1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1]], float),  # A, B + C, D
    "window": np.array([[1], [1], [0], [0]], float),  # A + B
}


def mode_cells(annuli: np.ndarray, mode: str) -> np.ndarray:
    """A mode's cells (..., bins x cells) of per-bin annulus values annuli (..., bins, 4)."""
    cells = annuli if mode == "joint" else annuli @ MODES[mode]
    return cells.reshape(cells.shape[:-2] + (-1,))
