"""The CSR neighbour list every pair loop reads, its index type, and the
reusable storage a caller that builds every few steps writes it into."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: The neighbour index's type: 4 bytes, not 8, because every pair loop
#: streams this array (each step's list refresh, density, force and gather
#: passes read it whole) and a list is millions of entries; 2^31 particles is
#: far beyond what the suite runs (``build`` refuses more).
NBR = np.int32


class NeighbourList(NamedTuple):
    """CSR neighbour list; row i is ``slice(start[i], start[i + 1])``.

    Attributes
    ----------
    start : (n_query + 1,) int64
    nbr : (npairs,) int32 (``NBR``), neighbour index j (into all N particles)
    dx : (npairs, dim) float64, x_i - x_j with the periodic image applied
    r : (npairs,) float64, |dx|
    shift : (npairs, dim) int8 or None, each entry's image shift s (box
        lengths per axis, 0 on open axes) relative to the positions as given,
        so that dx = (x_i - x_j) + s L; only from ``build(shifts=True)``
    """

    start: np.ndarray
    nbr: np.ndarray
    dx: np.ndarray
    r: np.ndarray
    shift: np.ndarray | None = None


class ListBuffers:
    """Entry storage a caller reuses from one build to the next.

    A list's arrays are megabytes (2e5 entries: 6 MB), and fresh arrays that
    large come from the OS as untouched pages: the first write to each page
    faults. On Gresho 64^2 those faults were 4 of the 11 ms of a build. Pages
    already written once cost nothing, so a caller that builds every few
    steps keeps two of these and alternates (the list of the previous build
    stays intact while the next is written). Grows by a quarter beyond need.
    """

    def __init__(self) -> None:
        self.nbr = np.empty(0, NBR)
        self.dx = np.empty((0, 1))
        self.r = np.empty(0)
        self.shift = np.empty((0, 1), np.int8)

    def take(self, npairs: int, dim: int):
        """Views of npairs entries (C-contiguous, as fresh arrays would be)."""
        if self.nbr.size < npairs or self.dx.shape[1] != dim:
            cap = npairs + npairs // 4 + 64
            self.nbr = np.empty(cap, NBR)
            self.dx = np.empty((cap, dim))
            self.r = np.empty(cap)
        return self.nbr[:npairs], self.dx[:npairs], self.r[:npairs]

    def take_shift(self, npairs: int, dim: int) -> np.ndarray:
        """A view of npairs image-shift rows (int8), grown as ``take`` grows."""
        if self.shift.shape[0] < npairs or self.shift.shape[1] != dim:
            self.shift = np.empty((npairs + npairs // 4 + 64, dim), np.int8)
        return self.shift[:npairs]
