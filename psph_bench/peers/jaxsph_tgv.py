"""JAX-SPH's weakly compressible SPH on the suite's Taylor--Green vortex (issue 16).

    <jax-sph python> psph_bench/peers/jaxsph_tgv.py OUT_DIR [--dx 0.02] [--t-end 2]
                     [--solver SPH|RIE] [--tvf 0|1] [--write-every 100]

This file is run by the interpreter that has JAX-SPH 0.1.0 (``make peers-jaxsph``
installs it into ``.venv-peers-jaxsph``), never imported by the suite: it
needs ``jax_sph`` and nothing of ``psph_bench``. JAX-SPH ships its library on
the registry but its case set-ups (``cases/tgv.py``) only in its source
repository, so the case is stated here through JAX-SPH's own
``SimulationSetup`` interface: the periodic unit box, a Cartesian lattice of
spacing dx, u = -cos 2pi x sin 2pi y, v = sin 2pi x cos 2pi y (U = 1),
rho0 = 1, dynamic viscosity 0.01 (Re = 100), c0 = 10 U, Tait EOS with
gamma 1 (P = c0^2 (rho - rho0)), no background pressure, quintic spline
with h = dx: the suite's configs/taylor_green.yaml set-up and JAX-SPH's
defaults for its TGV example. JAX-SPH writes ``traj_<k>.h5`` every
``--write-every`` steps with its ``config.yaml`` beside them; the file k
holds the state after k + 1 steps of the fixed dt stated there, which gives
each file's time; ``psph score`` reads them (reader ``jaxsph``).

The class name is the file name in capitals: JAX-SPH's ``load_case``
finds the set-up that way.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import jax.numpy as jnp
import numpy as np
from jax import config as jax_config
from jax_sph.case_setup import SimulationSetup

jax_config.update("jax_enable_x64", True)


class JAXSPH_TGV(SimulationSetup):
    """The 2D Taylor--Green vortex in the periodic unit box."""

    def _box_size2D(self, n_walls):
        return np.array([1.0, 1.0])

    def _box_size3D(self, n_walls):
        raise NotImplementedError("the suite's Taylor-Green scene is 2D")

    def _init_walls_2d(self):
        return None  # periodic: no walls

    def _init_walls_3d(self):
        return None

    def _init_velocity2D(self, r):
        x, y = r[0], r[1]
        return jnp.array([-jnp.cos(2.0 * jnp.pi * x) * jnp.sin(2.0 * jnp.pi * y),
                          jnp.sin(2.0 * jnp.pi * x) * jnp.cos(2.0 * jnp.pi * y)])

    def _init_velocity3D(self, r):
        raise NotImplementedError("the suite's Taylor-Green scene is 2D")

    def _external_acceleration_fn(self, r):
        return jnp.zeros_like(r)

    def _boundary_conditions_fn(self, state):
        return state


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--dx", type=float, default=0.02)
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--solver", default="SPH", choices=("SPH", "RIE"))
    ap.add_argument("--tvf", type=float, default=0.0)
    ap.add_argument("--write-every", type=int, default=100)
    args = ap.parse_args(argv)

    from jax_sph.defaults import set_defaults
    from jax_sph.simulate import simulate

    here = os.path.dirname(os.path.abspath(__file__))
    name = os.path.splitext(os.path.basename(__file__))[0]
    cfg = set_defaults()
    # JAX-SPH finds the set-up as <dirname(config)>/<case.source>, class NAME.upper().
    cfg.config = os.path.join(here, name + ".yaml")
    cfg.case.source = name + ".py"
    cfg.case.dim = 2
    cfg.case.dx = args.dx
    cfg.case.viscosity = 0.01
    cfg.case.u_ref = 1.0
    cfg.case.c_ref_factor = 10.0
    cfg.solver.name = args.solver
    cfg.solver.tvf = args.tvf
    # JAX-SPH's own step, cfl h / (c0 + U), shortened a little so that the
    # last file lands on t_end: JAX-SPH 0.1.0 writes traj_<k> after k + 1
    # steps (its loop writes before it advances, after one step already
    # taken), so the run takes every * m + 1 steps and the file k = every * m
    # is at t_end; t_end half a step long so that int(t_end / dt) counts them.
    dt = cfg.solver.cfl * args.dx / (cfg.case.c_ref_factor * cfg.case.u_ref + cfg.case.u_ref)
    every = max(1, args.write_every)
    steps = every * max(1, math.ceil((args.t_end / dt - 1.0) / every - 1e-9)) + 1
    cfg.solver.dt = args.t_end / steps
    cfg.solver.t_end = args.t_end + 0.5 * cfg.solver.dt
    cfg.kernel.name = "QSK"
    cfg.eos.p_bg_factor = 0.0
    cfg.io.write_type = ["h5"]
    cfg.io.write_every = every
    cfg.io.data_path = os.path.abspath(args.out_dir)
    cfg.gpu = -1
    t0 = time.perf_counter()
    simulate(cfg)
    print(f"[jaxsph_tgv] {steps} steps of dt = {cfg.solver.dt:.6g}, "
          f"total {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
