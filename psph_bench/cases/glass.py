"""Glass initial conditions of the periodic scenes (``lattice: glass``; issue #15).

A glass is ``n`` particles in the periodic unit box with no lattice order and
a nearly uniform SPH density. The suite's own settling case
(:mod:`psph_bench.cases.settling`) makes it: ``n`` seeded random positions
(``glass.seed``), at rest, rho0 = 1, a gas with fixed e (sound speed c0 = 1,
no energy equation) whose velocities are damped with the time scale
``glass.damping_time``, run by ``glass.scheme`` at ``glass.neighbours``
until its kinetic energy falls to ``glass.settle_ke_ratio`` of its peak (the
settling case's criterion) or ``glass.t_max`` (box sound-crossing times).
P-SPH is not offered: its random start needs the hard-core pre-pass, and it
settles towards a hexagonal crystal (order parameter 7-8 % in Table 2's
settling), which is what a glass must not be.

Everything else the settle reads comes from ``configs/defaults.yaml`` (the
runner hands the defaults over as ``cfg["_glass"]["base"]``), not from the
scene's variant: every variant of a scene at one ``n`` starts from the same
glass. The kernel is the scene's (the glass is relaxed for the density
estimate the scene makes).

Cache: ``<results root>/glass/<key>.hdf5``, a snapshot in the suite's SWIFT
layout (:func:`psph_bench.io.write_snapshot`, written atomically: an
interrupted make leaves no file that looks whole) whose ``/psph`` attributes
hold the key's inputs, the glass's density scatter and order parameter and
the seconds it took. The key hashes the whole settling configuration (every
key, defaults included) and the source hash, so a glass made by other code
or other settings is never reused. Two processes that need the same missing
glass both make it; the second rename replaces the first with the same file.
Without a results root (``setup`` called outside the runner) nothing is cached.
"""

from __future__ import annotations

import copy
import hashlib
import json
import time as _time
from pathlib import Path

import numpy as np

from psph_bench import io
from psph_bench.analysis.order import order_parameter
from psph_bench.cases import settling
from psph_bench.errors import Infeasible, RunOutcome
from psph_bench.kernels import KERNEL_GAMMA, KERNEL_IDS
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Simulation

__all__ = ["GLASS_SCHEMES", "BOX", "settling_config", "glass_key", "glass_path", "unit_glass",
           "describe"]

BOX = (1.0, 1.0)
#: The schemes that may make a glass (``glass.scheme``; P-SPH: module docstring).
GLASS_SCHEMES = ("mpm", "gsph")
#: c0 = 1 and rho0 = 1: time in box sound-crossing times. gamma only scales
#: the pressure at fixed c0 (P = rho c0^2 / gamma): fixed, so the scene's
#: gamma does not re-key the glass.
C0, RHO0, GAMMA = 1.0, 1.0, 5.0 / 3.0
#: The settling preset's Verlet skin (fastest for 2D lists; exact, so it
#: decides no number).
SKIN = 0.1


def settling_config(cfg: dict, n: int) -> dict:
    """The settling configuration that makes the glass of ``n`` particles for scene ``cfg``.

    The base is the defaults the runner passes (``cfg["_glass"]["base"]``),
    else the scene's own configuration; the case, box, gas, start and stop
    come from ``cfg["glass"]``, the kernel and thread count from the scene.
    """
    g = cfg["glass"]
    scheme = g["scheme"]
    ctx = cfg.get("_glass") or {}
    base = copy.deepcopy(ctx.get("base") or cfg)
    out = {k: v for k, v in base.items()
           if not k.startswith("_") and (k not in SCHEMES or k in (scheme, "mpm"))}
    out.pop("glass", None)
    out.pop("lattice", None)
    out.pop("energy", None)
    out.update(case="settling", dimension=2, gamma=GAMMA, box=list(BOX), rho0=RHO0, c0=C0,
               damping_time=float(g["damping_time"]), seed=int(g["seed"]),
               shared_start=False, t_end=float(g["t_max"]), kernel=cfg["kernel"],
               schemes=[scheme], neighbours={scheme: float(g["neighbours"])},
               particles={"n": int(n)})
    out["time"] = {**out["time"], "dt": 0.0}  # adaptive: a scene's fixed dt need not fit
    out["stability"] = {**out["stability"], "settle_ke_ratio": float(g["settle_ke_ratio"])}
    out["run"] = {**out["run"], "neighbour_skin": SKIN, "threads": cfg["run"]["threads"]}
    out["output"] = {**out["output"], "snapshots": 2}
    return out


def glass_key(gcfg: dict) -> str:
    """Hash of what decides the glass: the settling configuration (less the
    run's threads and wall guard, which decide no number) and the source hash."""
    decisive = {k: v for k, v in gcfg.items() if k not in ("run", "output")}
    decisive["neighbour_skin"] = gcfg["run"]["neighbour_skin"]
    payload = json.dumps(decisive, sort_keys=True, default=str) + io.source_hash()
    return hashlib.sha256(payload.encode()).hexdigest()[:12]


def glass_path(cfg: dict, n: int) -> Path | None:
    """Where the glass of ``n`` particles for ``cfg`` is cached (None: no results root)."""
    root = (cfg.get("_glass") or {}).get("root")
    if root is None:
        return None
    return Path(root) / "glass" / f"{glass_key(settling_config(cfg, n))}.hdf5"


def _density_scatter(rho: np.ndarray) -> float:
    """std(rho) / mean(rho): 0 on a lattice."""
    return float(np.std(rho) / np.mean(rho))


def make_glass(gcfg: dict) -> tuple[object, dict]:
    """Settle ``gcfg``'s random start; returns the final Simulation and the numbers.

    Raises Infeasible when the settle fails (the scene cannot start): a
    classified outcome of the run that asked for it, naming the glass.
    """
    scheme = gcfg["schemes"][0]
    t0 = _time.perf_counter()
    particles = settling.setup(gcfg, scheme)
    history: dict[str, list] = {"t": [], "E_kin": []}

    def on_step(s):
        en = s.energies()
        history["t"].append(s.t)
        history["E_kin"].append(en["E_kin"])
        settling.check_step(s, en, gcfg)

    try:
        sim = Simulation(gcfg, SCHEMES[scheme], particles)
        on_step(sim)
        sim.run(gcfg["t_end"], [gcfg["t_end"]], lambda s: None, on_step,
                max_steps=int(gcfg["time"]["max_steps"]),
                stop=lambda s: settling.settled(history, gcfg))
    except RunOutcome as out:
        raise Infeasible(f"the glass ({scheme}, n = {gcfg['particles']['n']}) could not be "
                         f"made: {out.status}: {out.reason}", t=0.0) from None
    ek = np.asarray(history["E_kin"])
    numbers = {"n": int(sim.n), "scheme": scheme, "steps": int(sim.step_count),
               "t_settled": float(sim.t), "ke_ratio": float(ek[-1] / max(ek.max(), 1e-300)),
               "density_scatter": _density_scatter(sim.rho),
               "order_parameter": float(order_parameter(sim.x, BOX)),
               "order_parameter_raw": float(order_parameter(settling.raw_positions(gcfg), BOX)),
               "made_s": _time.perf_counter() - t0}
    return sim, numbers


def _write(path: Path, sim, gcfg: dict, key: str, numbers: dict) -> None:
    kid = KERNEL_IDS[gcfg["kernel"]]
    path.parent.mkdir(parents=True, exist_ok=True)
    io.write_snapshot(
        path, x=sim.x, v=sim.v, m=sim.m, H=sim.H, e=sim.e, rho=sim.rho, P=sim.P,
        ids=np.arange(sim.n), dim=2, box_lo=np.zeros(2), box_hi=np.asarray(BOX),
        time=sim.t, step=sim.step_count, kernel_name=gcfg["kernel"],
        kernel_gamma=KERNEL_GAMMA[(kid, 2)], n_ngb_target=sim.n_ngb, eta=sim.eta,
        cfl=gcfg["time"]["cfl"], scheme_name=sim.scheme.LABEL, scheme_params={},
        config_flat=io.flatten(gcfg, ":", private=False),
        run_attrs={"case": "glass", "glass_key": key, "code_version": io.code_version(),
                   "source_hash": io.source_hash(), **numbers},
        run_name=f"glass/{key}", periodic=True)


#: The numbers a glass file's attributes carry into a scene's JSON (``describe``).
NUMBERS = ("n", "scheme", "steps", "t_settled", "ke_ratio", "density_scatter",
           "order_parameter", "order_parameter_raw", "made_s")


def unit_glass(cfg: dict, n: int) -> tuple[np.ndarray, dict]:
    """The glass of ``n`` particles in the periodic unit box for scene ``cfg``.

    Returns
    -------
    x : ndarray, shape (n, 2)
        Positions in [0, 1)^2, in the settled state's order.
    info : dict
        ``key``, ``file`` (None when not cached), ``reused`` (read from the
        cache) and the glass's numbers (:data:`NUMBERS`).
    """
    gcfg = settling_config(cfg, n)
    key = glass_key(gcfg)
    path = glass_path(cfg, n)
    if path is not None and path.is_file():
        snap = io.read_snapshot(path)
        info = {k: snap["attrs"].get(k) for k in NUMBERS}
        return np.ascontiguousarray(snap["x"]), {"key": key, "file": str(path), "reused": True,
                                                 **info}
    sim, numbers = make_glass(gcfg)
    if path is not None:
        _write(path, sim, gcfg, key, numbers)
    return sim.x.copy(), {"key": key, "file": str(path) if path else None, "reused": False,
               **{k: numbers[k] for k in NUMBERS}}


def describe(cfg: dict, n: int) -> dict:
    """The glass's part of a scene's metrics: its key, file and numbers (read from
    the cache; without one only the key, as describing would mean remaking it)."""
    path = glass_path(cfg, n)
    key = glass_key(settling_config(cfg, n))
    if path is None or not path.is_file():
        return {"key": key, "file": None}
    attrs = io.read_snapshot(path)["attrs"]
    return {"key": key, "file": str(path), **{k: attrs.get(k) for k in NUMBERS}}
