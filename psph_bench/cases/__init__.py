"""The cases (scenes) the suite runs; each is data (a YAML) plus one module.

A case module exposes ``NAME``, ``DESCRIPTION``, ``KEYS`` (the top-level keys
only it reads), ``REQUIRED`` (what a case file must state: its physical
states), ``RANGES`` (its keys' ranges, config.py's notation),
``validate(cfg, err)`` (checks beyond ranges; ``err(key, problem)`` returns
the ConfigError naming the value's true source),
``setup(cfg, scheme) -> Particles``, ``exact(cfg)`` (an exact solution or
None), ``analyse(final, initial, cfg, history) -> dict`` and
``quality(metrics, cfg, history) -> (ok, reason)``.
"""

from __future__ import annotations

from psph_bench.cases import riemann, settling

CASES = {m.NAME: m for m in (riemann, settling)}
