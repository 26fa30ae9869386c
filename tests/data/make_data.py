"""Make the small reader fixtures of tests/test_score.py (kept for the record).

    .venv/bin/python tests/data/make_data.py SOD_SNAPSHOT

SOD_SNAPSHOT: the final snapshot of a small suite Sod run
(``psph run configs/sod.yaml --scheme mpm --set particles.n=90``). Writes:

* ``psph_sod_1d.hdf5``: that state, rewritten by io.write_snapshot with few
  attributes (the suite's layout, a few kB);
* ``swift_sod_1d.hdf5``: the same state as SWIFT writes it, shifted into
  SWIFT's box [0, 1): swiftsimio's Writer for the initial-conditions fields,
  then Densities, Pressures, the time and /HydroScheme as a SWIFT run adds them;
* ``swift_ic_1d.hdf5``: swiftsimio's Writer alone (an IC file: no densities);
* ``swift_2d.hdf5``: a jittered 2D lattice in the settling box [1.0, 0.6].

The PySPH fixtures ``pysph_sod_mpm_nl40.hdf5`` and ``.npz`` are real PySPH
1.0b2 output (``make peers`` installs it into .venv-peers):

    .venv-peers/bin/python -m pysph.examples.gas_dynamics.sod_shocktube \
        --scheme mpm --nl 40 -d out --pfreq 10000000
    # out/sod_shocktube_01500.hdf5 as written; the npz by PySPH's own writer:
    .venv-peers/bin/python -c "from pysph.solver.utils import load, dump; \
        d = load('out/sod_shocktube_01500.hdf5'); \
        dump('out/sod_shocktube_01500.npz', [d['arrays']['fluid']], d['solver_data'], compress=True)"
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import numpy as np
import unyt
from swiftsimio import Writer
from swiftsimio.objects import cosmo_array

from psph_bench import io

HERE = Path(__file__).resolve().parent


def _cosmo(a, unit, exp):
    return cosmo_array(np.asarray(a, dtype=np.float64), unit, comoving=True, scale_factor=1.0,
                       scale_exponent=exp)


def swift_file(path: Path, dim: int, box, x, v, m, h, e, rho=None, p=None, t=0.0,
               kernel_gamma=None):
    """A SWIFT-layout file: swiftsimio's Writer, then a SWIFT run's output fields."""
    n = x.shape[0]
    w = Writer(unit_system=unyt.unit_systems.cgs_unit_system,
               boxsize=_cosmo(box, unyt.cm, 1), dimension=dim)
    pad = np.zeros((n, 3))
    pad[:, :dim] = x
    w.gas.coordinates = _cosmo(pad, unyt.cm, 1)
    vpad = np.zeros((n, 3))
    vpad[:, :dim] = v
    w.gas.velocities = _cosmo(vpad, unyt.cm / unyt.s, 0)
    w.gas.masses = _cosmo(m, unyt.g, 0)
    w.gas.smoothing_lengths = _cosmo(h, unyt.cm, 1)
    w.gas.internal_energy = _cosmo(e, unyt.cm**2 / unyt.s**2, -2)
    w.write(str(path))
    with h5py.File(path, "r+") as f:
        f["Header"].attrs["Time"] = np.array([t])
        f["Header"].attrs["Code"] = np.bytes_("SWIFT")
        if kernel_gamma is not None:
            hs = f.require_group("HydroScheme")
            hs.attrs["Kernel gamma"] = np.array([kernel_gamma], dtype=np.float32)
            hs.attrs["Kernel function"] = np.bytes_("Cubic spline (M4)")
        g = f["PartType0"]
        src = g["InternalEnergies"].attrs
        for name, data, uM, uL, ut, desc in (
                ("Densities", rho, 1.0, -float(dim), 0.0, "Co-moving mass densities"),
                ("Pressures", p, 1.0, 2.0 - dim, -2.0, "Co-moving pressures")):
            if data is None:
                continue
            ds = g.create_dataset(name, data=np.asarray(data, dtype=np.float32))
            for k, val in src.items():
                ds.attrs[k] = val
            ds.attrs["U_M exponent"] = np.array([uM], dtype=np.float32)
            ds.attrs["U_L exponent"] = np.array([uL], dtype=np.float32)
            ds.attrs["U_t exponent"] = np.array([ut], dtype=np.float32)
            ds.attrs["a-scale exponent"] = np.array([uL], dtype=np.float32)
            ds.attrs["Description"] = np.bytes_(desc)
            expr = f"g cm**{uL:g} s**{ut:g}" if ut else f"g cm**{uL:g}"
            ds.attrs["Expression for physical CGS units"] = np.bytes_(expr)


def main(sod_snapshot: str) -> None:
    s = io.read_snapshot(sod_snapshot)
    n = s["x"].shape[0]
    gk = float(s["hydro"]["Kernel gamma"])
    io.write_snapshot(
        HERE / "psph_sod_1d.hdf5", x=s["x"], v=s["v"], m=s["m"], H=s["H"], e=s["e"],
        rho=s["rho"], P=s["P"], ids=s["ids"], dim=1, box_lo=s["box_lo"], box_hi=s["box_hi"],
        time=s["time"], step=int(s["attrs"].get("step", 0)), kernel_name="wendland_c4",
        kernel_gamma=gk, n_ngb_target=6.0, eta=1.0, cfl=0.3, scheme_name="MPM",
        scheme_params={}, config_flat={"case": "riemann"},
        run_attrs={"case": "riemann", "scheme": "mpm", "status": "stable"},
        extra_fields={}, run_name="sod/mpm (test fixture)")
    # SWIFT: the box starts at 0, so the tube [-0.5, 0.5] moves to [0, 1).
    swift_file(HERE / "swift_sod_1d.hdf5", 1, [1.0], s["x"] + 0.5, s["v"], s["m"],
               s["H"] / 1.732051, s["e"], rho=s["rho"], p=s["P"], t=s["time"],
               kernel_gamma=1.732051)
    swift_file(HERE / "swift_ic_1d.hdf5", 1, [1.0], s["x"] + 0.5, s["v"], s["m"],
               s["H"] / 1.732051, s["e"])
    rng = np.random.default_rng(3)
    nx, ny = 10, 7
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) / nx, (np.arange(ny) + 0.5) / ny)
    x2 = np.stack([gx.ravel() * 1.0, gy.ravel() * 0.6], axis=1)
    x2 += rng.normal(0.0, 0.01, x2.shape)
    x2 = np.mod(x2, [1.0, 0.6])
    n2 = x2.shape[0]
    m2 = np.full(n2, 0.6 / n2)
    swift_file(HERE / "swift_2d.hdf5", 2, [1.0, 0.6], x2, np.zeros((n2, 2)), m2,
               np.full(n2, 0.1), np.full(n2, 1.5), rho=np.ones(n2), p=np.full(n2, 0.69),
               t=0.5, kernel_gamma=1.778002)
    print(f"wrote fixtures from {sod_snapshot} ({n} particles)")


if __name__ == "__main__":
    main(sys.argv[1])
