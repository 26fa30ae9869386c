"""The schemes and the one small interface they share.

Each scheme is a module (``mpm``, ``gsph``, ``psph``) exposing the names of
:class:`Scheme`. The driver (:mod:`psph_bench.solver`) owns particles,
ghosts, density and time integration; a scheme supplies its force loop and,
where it has one, a correction after the drift. Register a new scheme by
adding its module to ``SCHEMES``: the CLI, docs and tests iterate over it.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Scheme(Protocol):
    NAME: str       # registry key, also the config section
    LABEL: str      # name in tables and figures
    PAPER: str      # what it implements (paper and equation numbers)

    def setup(self, cfg: dict, sim: Any) -> Any:
        """Unpack the scheme's parameters into scalars (may raise Infeasible)."""

    def force_kappa(self, params: Any) -> float:
        """Radius factor kappa of the force pass: pairs with r < kappa max(H_i, H_j)."""

    def forces(self, sim: Any, nl: Any, params: Any, a: np.ndarray, dedt: np.ndarray,
               vsig: np.ndarray) -> float:
        """Fill a (N, d), de/dt (N,) and the signal speed vsig (N,) in place.

        vsig_i = max(c_i, max_j c_i + c_j - beta min(v_ij.e_ij, 0)) over the
        force pass's pairs (``dissipation.signal_term``; ``solver.signal_speed``
        is the reference). Returns the scheme's own dt limit (inf if none).
        """

    def after_drift(self, sim: Any, params: Any, dt: float) -> None:
        """Position correction after the drift (P-SPH's incompressibility control)."""

    def extra_energy(self, sim: Any, params: Any) -> float:
        """Energy the scheme stores outside E_kin + E_int (a potential), else 0."""

    def diagnostics(self, sim: Any, params: Any) -> dict:
        """Scheme-specific numbers for the run's JSON (plain floats/ints)."""

    def snapshot_fields(self, sim: Any, params: Any) -> dict:
        """Extra per-particle snapshot datasets: {name: (array, description)}."""


from psph_bench.schemes import gsph, mpm, psph  # noqa: E402  (after the interface they follow)

#: The registry, in the order of every table.
SCHEMES: dict[str, Scheme] = {m.NAME: m for m in (mpm, gsph, psph)}
