"""The cases (scenes) the suite runs; each is data (a YAML) plus one module.

A case module exposes ``NAME``, ``DESCRIPTION``, ``validate(cfg, source)``,
``setup(cfg, scheme) -> Particles``, ``exact(cfg)`` (an exact solution or
None), ``analyse(final, initial, cfg, history) -> dict`` and
``quality(metrics, cfg, history) -> (ok, reason)``.
"""

from __future__ import annotations

from psph_bench.cases import riemann, settling

CASES = {m.NAME: m for m in (riemann, settling)}
