"""The cases (scenes) the suite runs; each is data (a YAML) plus one module.

A case module exposes ``NAME``, ``DESCRIPTION``, ``KEYS`` (the top-level keys
only it reads), ``REQUIRED`` (what a case file must state: its physical
states), ``RANGES`` (its keys' ranges, config.py's notation),
``validate(cfg, err)`` (checks beyond ranges; ``err(key, problem)`` returns
the ConfigError naming the value's true source),
``setup(cfg, scheme) -> Particles``, ``exact(cfg)`` (an exact solution or
None), ``analyse(final, initial, cfg, history) -> dict`` and
``quality(metrics, cfg, history) -> (ok, reason)``, and the runner's hooks:
``check_step(sim, energies, cfg)`` (raise Unstable on a per-step criterion),
``settled(history, cfg)`` (stop early) or None, ``ANALYSE_PARTIAL`` (analyse
the last state of an unstable or timed-out run too) and
``summary_fields(metrics) -> dict`` (the case's part of the run's JSON),
``record(sim) -> dict`` or None (numbers of the current state, called every
``output.statistics_every`` steps and at the last: they become columns of
the history ``analyse`` reads and of statistics.csv) and ``RECORD_FILE``
(a file name in the run directory for that series alone, or None).
A case states only the hooks where it differs from :data:`HOOK_DEFAULTS`.
The runner knows no case by name.
"""

from __future__ import annotations

from psph_bench.cases import (
    gresho,
    kelvin_helmholtz,
    noh,
    sedov,
    settling,
    shock_tube,
    square,
    taylor_green,
)


def no_step_check(sim, energies: dict, cfg: dict) -> None:
    """No per-step criterion beyond the driver's (energy, dt, H bound)."""


def metrics_only(metrics: dict) -> dict:
    """The case's part of the run's JSON: its metrics (None if none)."""
    return {"metrics": metrics or None}


#: The runner's hooks a case need not state, and what it gets without them:
#: the last state of a broken run is still scored, no early stop, no per-step
#: series, no per-step criterion, the metrics as the case's JSON.
HOOK_DEFAULTS = {"ANALYSE_PARTIAL": True, "settled": None, "record": None,
                 "RECORD_FILE": None, "check_step": no_step_check,
                 "summary_fields": metrics_only}

#: The registry, by config name (``case: riemann`` is the shock-tube module).
CASES = {m.NAME: m for m in (shock_tube, settling, gresho, square, kelvin_helmholtz,
                                     sedov, noh, taylor_green)}
for _case in CASES.values():
    for _hook, _default in HOOK_DEFAULTS.items():
        if not hasattr(_case, _hook):
            setattr(_case, _hook, _default)
