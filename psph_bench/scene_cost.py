"""What "model only what a scene requires" saves: specialised path vs all terms.

For each scene the solver runs a path chosen by what the case declares; this
measures, on the scene's own state, the cost of that path against a path
that evaluates the terms the scene does not need, and checks that the
results are identical where the extra terms are zero:

* settling (2D, no energy equation): MPM's force loop with ``energy=False``
  (the scene's path) against ``energy=True`` (pdV work, viscous heating and
  conduction computed and thrown away); accelerations must be bit-identical;
* the shock tube (1D, walls): the sorted 1D neighbour sweep against the
  general cell-list search with a periodic wrap (a box wide enough that no
  image reaches a particle); the neighbour lists must be identical;
* the shock tube again, against a path that carries every vector in three
  dimensions (positions, velocities, dx and accelerations with y = z = 0,
  the general 3D cell search and three-component force loops, as a code that
  always works in 3D does; the kernel stays 1D): neighbour search plus MPM
  force loop; the neighbours, r and a_x must be identical;
* Gresho (2D, inviscid): MPM's force loop against the same loop followed by
  Taylor-Green's physical-viscosity pair loop at nu = 0 (what a code that
  always carries a Navier-Stokes term computes); a and de/dt must be
  bit-identical.

Writes results/tables/scene_cost.{md,csv}. A measurement, not a test.
"""

# lazy imports: each cost row is measured in a process that imports numba and the schemes only
# once its thread count is set.
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np


def _best(f, reps: int = 20, rounds: int = 5) -> float:
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            f()
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def _mpm_state(preset: str, sets: list[str] | None = None, steps: int = 5):
    """An MPM simulation of ``preset`` a few steps in (a state with velocities)."""
    from psph_bench import config
    from psph_bench.cases import CASES
    from psph_bench.schemes import SCHEMES
    from psph_bench.solver import Simulation

    cfg = config.load(config.CONFIG_DIR / preset, sets or [])
    sim = Simulation(cfg, SCHEMES["mpm"], CASES[cfg["case"]].setup(cfg, "mpm"))
    for _ in range(steps):
        sim.step(cfg["t_end"])
    return sim


def _mpm_force_loop(sim, energy: bool, a: np.ndarray, de: np.ndarray) -> None:
    """MPM's force loop on the simulation's current extended arrays and list."""
    from psph_bench.schemes import mpm

    nl, p = sim.nl, sim.params
    mpm._forces(sim.xe, sim.ve, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
                nl.start, nl.nbr, nl.dx, nl.r, sim.n, sim.dim, sim.kid, p.alpha, p.beta,
                p.alpha_u, energy, a, de)


def _time_paths(sim, required, all_terms):
    """Best time of each path, each filling (a, de) from zero, and what each filled."""
    out = []
    for path in (required, all_terms):
        a = np.zeros((sim.n, sim.dim))
        de = np.zeros(sim.n)

        def call(path=path, a=a, de=de):
            a[:] = 0.0
            de[:] = 0.0
            path(a, de)

        call()
        out.append((_best(call), a.copy(), de.copy()))
    return out


def _settling_energy_terms() -> dict:
    sim = _mpm_state("settling.yaml", ["neighbours.mpm=50"])
    (t0, a0, _), (t1, a1, _) = _time_paths(sim, lambda a, de: _mpm_force_loop(sim, False, a, de),
                                           lambda a, de: _mpm_force_loop(sim, True, a, de))
    return {"scene": "settling (2D, MPM, 980 particles, N_ngb 50)",
            "required": "force loop without the energy equation",
            "all_terms": "energy equation evaluated too (pdV, heating, conduction)",
            "required_us": 1e6 * t0, "all_terms_us": 1e6 * t1, "ratio": t1 / t0,
            "identical": bool(np.array_equal(a0, a1))}


def _tube_periodic_search() -> dict:
    from psph_bench import config, neighbours
    from psph_bench.cases import shock_tube as riemann
    from psph_bench.schemes import SCHEMES
    from psph_bench.solver import SEARCH_SLACK, Simulation

    cfg = config.load(config.CONFIG_DIR / "sod.yaml")
    sim = Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    for _ in range(50):
        sim.step(cfg["t_end"])
    x, H = sim.xe, sim.He * SEARCH_SLACK
    lo, hi = sim.box_lo, sim.box_hi
    pad = 4.0 * float(H.max())  # wide enough that no periodic image reaches

    def sorted_path():
        return neighbours.build(x, H, 1.0, lo, hi, (False,), n_query=sim.n)

    def periodic_path():
        return neighbours.build(x, H, 1.0, lo - pad, hi + pad, (True,), n_query=sim.n)

    a, b = sorted_path(), periodic_path()
    identical = all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))
    ta, tb = _best(sorted_path, 50), _best(periodic_path, 50)
    return {"scene": "Sod (1D, walls, 720 particles + ghosts)",
            "required": "sorted 1D sweep, open axis",
            "all_terms": "general cell lists with a periodic wrap",
            "required_us": 1e6 * ta, "all_terms_us": 1e6 * tb, "ratio": tb / ta,
            "identical": identical}


def _tube_three_vectors() -> dict:
    from psph_bench import config, neighbours
    from psph_bench.cases import shock_tube as riemann
    from psph_bench.schemes import SCHEMES, mpm
    from psph_bench.solver import SEARCH_SLACK, Simulation

    cfg = config.load(config.CONFIG_DIR / "sod.yaml")
    sim = Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    for _ in range(50):
        sim.step(cfg["t_end"])
    p = sim.params
    H = sim.He * SEARCH_SLACK
    pad = np.zeros((sim.xe.shape[0], 2))
    x3 = np.ascontiguousarray(np.hstack([sim.xe, pad]))
    v3 = np.ascontiguousarray(np.hstack([sim.ve, pad]))
    lo3 = np.array([sim.box_lo[0], -1.0, -1.0])
    hi3 = np.array([sim.box_hi[0], 1.0, 1.0])
    out = {}
    for name, x, v, lo, hi, per in (
            ("1d", sim.xe, sim.ve, sim.box_lo, sim.box_hi, (False,)),
            ("3d", x3, v3, lo3, hi3, (False, False, False))):
        a = np.zeros((sim.n, x.shape[1]))
        de = np.zeros(sim.n)

        def call(x=x, v=v, lo=lo, hi=hi, per=per, a=a, de=de):
            nl = neighbours.build(x, H, 1.0, lo, hi, per, n_query=sim.n)
            a[:] = 0.0
            mpm._forces(x, v, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
                        nl.start, nl.nbr, nl.dx, nl.r, sim.n, sim.dim, sim.kid,
                        p.alpha, p.beta, p.alpha_u, sim.energy, a, de)
            return nl

        nl = call()
        out[name] = (_best(call, 50), nl, a.copy(), de.copy())
    (t1, n1, a1, d1), (t3, n3, a3, d3) = out["1d"], out["3d"]
    identical = bool(np.array_equal(n1.start, n3.start) and np.array_equal(n1.nbr, n3.nbr)
                     and np.array_equal(n1.r, n3.r) and np.array_equal(a1[:, 0], a3[:, 0])
                     and np.array_equal(d1, d3) and not np.any(a3[:, 1:]))
    return {"scene": "Sod (1D, walls, 720 particles + ghosts)",
            "required": "1D vectors: sorted sweep + MPM force loop",
            "all_terms": "3D vectors (y = z = 0): 3D cell search + 3-component force loop",
            "required_us": 1e6 * t1, "all_terms_us": 1e6 * t3, "ratio": t3 / t1,
            "identical": identical}


def _gresho_viscous_term() -> dict:
    from psph_bench import viscosity

    sim = _mpm_state("gresho.yaml")
    nl = sim.nl

    def with_nu(a, de):  # what a code that always carries Navier-Stokes viscosity adds
        _mpm_force_loop(sim, sim.energy, a, de)
        viscosity.pair_loop(sim.ve, sim.me, sim.He, sim.rhoe, nl.start, nl.nbr, nl.dx, nl.r,
                            sim.n, sim.dim, sim.kid, 0.0, sim.energy, a, de)

    (t0, a0, d0), (t1, a1, d1) = _time_paths(
        sim, lambda a, de: _mpm_force_loop(sim, sim.energy, a, de), with_nu)
    return {"scene": f"Gresho (2D, inviscid, MPM, {sim.n} particles, N_ngb 40)",
            "required": "force loop without a physical viscosity",
            "all_terms": "Morris viscous term evaluated too (nu = 0: Taylor-Green's loop)",
            "required_us": 1e6 * t0, "all_terms_us": 1e6 * t1, "ratio": t1 / t0,
            "identical": bool(np.array_equal(a0, a1) and np.array_equal(d0, d1))}


def _markdown(df) -> list[str]:
    def cell(v):
        return f"{v:.3g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(df.columns) + " |", "|" + " --- |" * len(df.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return lines


def main(argv: list[str] | None = None) -> int:
    import numba
    import pandas as pd

    from psph_bench.io import atomic_write_text, code_version

    numba.set_num_threads(1)
    rows = [_settling_energy_terms(), _tube_periodic_search(), _tube_three_vectors(),
            _gresho_viscous_term()]
    df = pd.DataFrame(rows)
    out = Path(argv[0] if argv else "results/tables")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "scene_cost.csv", df.to_csv(index=False))
    md = ["# Model only what a scene requires: cost of the scene's path against all terms",
          "", f"Serial, best of 5 rounds; code {code_version()}.", "",
          *_markdown(df), ""]
    atomic_write_text(out / "scene_cost.md", "\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
