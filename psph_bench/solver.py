"""The driver shared by every scheme: particles, ghosts, density, time steps.

``Simulation.step()`` picks the time step and hands the update to the
run's integrator (:mod:`psph_bench.integrators`, ``time.integrator``: the
KDK leapfrog by default), which composes the driver's sub-steps (``wrap``,
the scheme's after-drift correction, ``evaluate_forces``) around its one
force evaluation a step. A scheme module only supplies its force loop (and,
for P-SPH, the after-drift correction).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numba import njit, prange

from psph_bench import integrators, neighbours
from psph_bench import viscosity as ns_viscosity
from psph_bench.boundaries import mirror_positions, mirror_sources
from psph_bench.density import eta_for_neighbours, solve_density
from psph_bench.eos import IdealGas
from psph_bench.errors import Infeasible, Timeout, Unstable
from psph_bench.kernels import KERNEL_IDS

# Newton steps are clamped to +-20 %, so a neighbour search at 1.25 H_prev
# holds every neighbour the solve can reach in one step; a particle that
# reaches that radius triggers a rebuild.
SEARCH_SLACK = 1.25
# The list itself need only reach LIST_COVER H_prev: H moves far less than 20 %
# in a step, and every pair between the two radii is one every pair loop
# walks and skips ((1.25/1.05)^2 = 1.42x the entries in 2D). A particle whose
# Newton iterate passes LIST_COVER H_prev sends the step back to a list at
# SEARCH_SLACK H_prev (``solve_density``'s flag 4): the same numbers, bit for
# bit, as a list built at SEARCH_SLACK every step.
LIST_COVER = 1.05


class _KeptList(NamedTuple):
    """A neighbour list (and ghost set, or image shifts) kept across steps."""

    x0: np.ndarray       # real positions at the build
    H_build: np.ndarray  # (real) radii the list was built with
    src: np.ndarray      # ghost sources (open boxes)
    wall: np.ndarray     # the wall each ghost is reflected in
    nl: neighbours.NeighbourList
    wraps0: np.ndarray | None = None  # periodic: wrap counts at the build


@njit(cache=True)
def _extend_block(e, H, rho, omega, P, c, src):
    """The six scalar fields the pair loops read, each extended by its ghosts'
    copies (rows of one (6, n + n_ghost) block: one compiled gather per step)."""
    n, ng = e.shape[0], src.shape[0]
    out = np.empty((6, n + ng))
    for k in range(n):
        out[0, k] = e[k]
        out[1, k] = H[k]
        out[2, k] = rho[k]
        out[3, k] = omega[k]
        out[4, k] = P[k]
        out[5, k] = c[k]
    for g in range(ng):
        j = src[g]
        out[0, n + g] = e[j]
        out[1, n + g] = H[j]
        out[2, n + g] = rho[j]
        out[3, n + g] = omega[j]
        out[4, n + g] = P[j]
        out[5, n + g] = c[j]
    return out


@njit(cache=True)
def _extend_vector(q, src):
    """An (n, d) vector field and its ghosts' mirror copies (axis-0 component negated)."""
    n, d = q.shape
    out = np.empty((n + src.shape[0], d))
    for k in range(n):
        for a in range(d):
            out[k, a] = q[k, a]
    for g in range(src.shape[0]):
        j = src[g]
        out[n + g, 0] = -q[j, 0]
        for a in range(1, d):
            out[n + g, a] = q[j, a]
    return out


@dataclass
class Particles:
    """What a case's setup hands to the solver (real particles only).

    Arrays: x, v (N, d); m, e (N,); spacing (N,) the initial (m/rho)^(1/d)
    used to bound H. ``rho0`` is the case's rest density (None for a gas
    without one); ``energy`` says whether e is integrated; ``viscosity``
    is the kinematic viscosity nu of a Navier--Stokes term
    (:mod:`psph_bench.viscosity`), 0 for the inviscid gas of every case
    that declares none; ``eos`` the equation of state
    (:mod:`psph_bench.eos`; the run's ideal gas unless the case declares
    another: a barotropic one comes with ``energy=False``).
    """

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    e: np.ndarray
    spacing: np.ndarray
    dim: int
    box_lo: np.ndarray
    box_hi: np.ndarray
    periodic: tuple
    walls: bool
    energy: bool = True
    rho0: float | None = None
    damping_time: float = 0.0
    viscosity: float = 0.0
    ids: np.ndarray | None = None
    info: dict = field(default_factory=dict)
    eos: Any = field(default_factory=IdealGas)


@njit(cache=True, parallel=True)
def signal_speed(v, c, start, nbr, dx, r, H, n_real, kappa, beta, out):
    """Time-step signal speed c_max,i = max_j (c_i + c_j - beta min(v_ij.e_ij, 0)).

    The reference: each scheme's force loop computes the same numbers over its
    own pairs (``Scheme.forces`` fills ``vsig``), saving a pass over the list;
    a test checks them against this, bit for bit.
    """
    dim = v.shape[1]
    for i in prange(n_real):
        best = c[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if r[k] <= 0.0 or r[k] >= kappa * max(H[i], H[j]):
                continue
            vr = 0.0
            for a in range(dim):
                vr += (v[i, a] - v[j, a]) * dx[k, a]
            vr /= r[k]
            s = c[i] + c[j] - beta * min(vr, 0.0)
            if s > best:
                best = s
        out[i] = best


@njit(cache=True)
def _wrap_axis(x, wraps, ax, lo, L):
    """x = lo + mod(x - lo, L) on axis ``ax`` (Python's float mod, numpy's
    np.mod bit for bit), counting in ``wraps`` the whole box lengths removed:
    the kept list's image shifts follow them. One pass instead of numpy's
    four temporaries (1.3 ms a step on KH 200^2, 2 % of an MPM step)."""
    for i in range(x.shape[0]):
        old = x[i, ax]
        new = lo + (old - lo) % L
        x[i, ax] = new
        wraps[i, ax] += np.int64(np.rint((old - new) / L))


@njit(cache=True)
def _dt_limits(H, vsig, a, cfl, force):
    """min_i C_cfl h_i / c_max,i and min_i C_force sqrt(h_i / |a_i|), h = H/2."""
    dt_cfl = np.inf
    dt_force = np.inf
    for i in range(H.shape[0]):
        h = 0.5 * H[i]
        dt_cfl = min(dt_cfl, cfl * h / max(vsig[i], 1e-300))
        s = 0.0
        for d in range(a.shape[1]):
            s += a[i, d] * a[i, d]
        norm = np.sqrt(s)
        if norm == np.inf:
            # |a| past 1e154 overflows its square: a finite |a| read as inf
            # made this limit 0 (Taylor-Green at viscosity = 1e300 stepped by
            # 0 until its wall-clock guard). Scaled only here, so every
            # other step's limit keeps its bits.
            big = 0.0
            for d in range(a.shape[1]):
                big = max(big, abs(a[i, d]))
            s = 0.0
            for d in range(a.shape[1]):
                s += (a[i, d] / big) * (a[i, d] / big)
            norm = big * np.sqrt(s)
        dt_force = min(dt_force, force * np.sqrt(h / max(norm, 1e-300)))
    return dt_cfl, dt_force


@njit(cache=True)
def _density_tallies(flags, iters):
    """(particles needing a wider search, particles at an H bound, Newton
    iterations, particles whose iterates left the list's reach)."""
    n2 = 0
    n1 = 0
    n4 = 0
    it = 0
    for i in range(flags.shape[0]):
        n2 += flags[i] == 2
        n1 += flags[i] == 1
        n4 += flags[i] == 4
        it += iters[i]
    return n2, n1, it, n4


@njit(cache=True)
def _first_bad_state(rho, P, p_min):
    """First particle with a non-finite or non-positive density or a pressure
    below p_min (0 for the ideal gas, -inf for a barotropic EOS); -1 if none."""
    for i in range(rho.shape[0]):
        if not (np.isfinite(rho[i]) and rho[i] > 0.0 and np.isfinite(P[i]) and P[i] >= p_min):
            return i
    return -1


class Simulation:
    """State and step of one run of one scheme on one case.

    Arrays of length N_tot = N + N_ghost hold ghosts after the real
    particles: ``x, v, m, e, H, rho, omega, P, c``. Force outputs ``a``,
    ``dedt`` are for the real particles. ``v`` and ``e`` of the extended
    arrays are the *predicted* values during a force evaluation.
    """

    def __init__(self, cfg: dict, scheme, particles: Particles):
        self.cfg = cfg
        self.scheme = scheme
        self.p = particles
        self.dim = particles.dim
        self.n = particles.x.shape[0]
        self.gamma = float(cfg["gamma"])
        self.kid = KERNEL_IDS[cfg["kernel"]]
        self.n_ngb = float(cfg["neighbours"][scheme.NAME])
        self.eta = eta_for_neighbours(self.n_ngb, self.dim)
        self.energy = particles.energy
        self.eos = particles.eos
        if self.eos.barotropic and self.energy:
            raise ValueError(f"the {self.eos.name} equation of state has no energy equation "
                             "(the case must set energy=False)")
        self.tau = particles.damping_time
        self.nu = float(particles.viscosity)
        self.box_lo = np.asarray(particles.box_lo, dtype=np.float64)
        self.box_hi = np.asarray(particles.box_hi, dtype=np.float64)
        self.periodic = tuple(bool(b) for b in particles.periodic)
        self.x = np.ascontiguousarray(particles.x, dtype=np.float64).copy()
        self.v = np.ascontiguousarray(particles.v, dtype=np.float64).copy()
        self.m = np.asarray(particles.m, dtype=np.float64).copy()
        self.e = np.asarray(particles.e, dtype=np.float64).copy()
        hb = float(cfg["density"]["h_bound"])
        H0 = self.eta * particles.spacing
        self.H_lo, self.H_hi = H0 / hb, H0 * hb
        self.H = H0.copy()
        self.a = np.zeros((self.n, self.dim))
        self.dedt = np.zeros(self.n)
        self.t = 0.0
        self.step_count = 0
        self.dt = 0.0
        self.dt0: float | None = None
        self.phase_s = {"neighbours": 0.0, "density": 0.0, "force": 0.0, "integrate": 0.0}
        self.dt_binding = {"cfl": 0, "force": 0, "scheme": 0, "fixed": 0, "output": 0}
        self._integrate = integrators.INTEGRATORS[cfg["time"]["integrator"]]
        if self.nu > 0.0:  # only a viscous case has (and reports) the diffusion limit
            self.dt_binding["viscous"] = 0
        self.dt_viscous = np.inf
        if self.nu > 0.0:
            self._check_viscous_steps()
        self.newton_iters = 0
        # Verlet-skin reuse of the neighbour list: open boxes (with mirror
        # ghosts) and periodic boxes without walls (image shifts follow the
        # wrap counts); a box with both is rebuilt every step.
        mixed = any(self.periodic) and self.p.walls
        self.skin = 0.0 if mixed else float(cfg["run"]["neighbour_skin"])
        # Box lengths subtracted from each position by wrap (periodic axes).
        self.wraps = np.zeros((self.n, self.dim), dtype=np.int64)
        self._L = np.array([(self.box_hi[a] - self.box_lo[a]) if per else 0.0
                            for a, per in enumerate(self.periodic)])
        self._kept: _KeptList | None = None
        self.list_builds = 0
        self.list_reuses = 0
        self.list_short = 0  # density solves repeated on a list reaching H_search
        self._list_buffers = (neighbours.ListBuffers(), neighbours.ListBuffers())
        self._m_ext: tuple = (None, None)
        self.n_at_bound = 0
        self.threads = _set_threads(cfg, self.n)
        self._density_tol = float(cfg["density"]["tol"])
        self._density_max_iter = int(cfg["density"]["max_iter"])
        self.params = scheme.setup(cfg, self)
        self.kappa = float(scheme.force_kappa(self.params))
        self.evaluate_forces()
        self.E0 = self.energies()["E_tot"]

    # --- geometry -----------------------------------------------------------
    def _extend(self, x_real: np.ndarray, depth: float):
        """Real positions plus mirror ghosts; sets self.src and self.wall."""
        if not self.p.walls:
            self.src = np.empty(0, dtype=np.int64)
            self.wall = np.empty(0)
            return x_real
        self.src, self.wall = mirror_sources(x_real, self.box_lo[0], self.box_hi[0], depth)
        return mirror_positions(x_real, self.src, self.wall)

    def _neighbour_list(self, H_search: np.ndarray, kappa: float):
        """Positions with ghosts, and a list of every pair within kappa max(H_search)
        (the caller passes the radius the list must cover, LIST_COVER H or the full
        search radius).

        With run.neighbour_skin > 0, the list is built at H_b = (1 + skin)
        H_search and kept while it still covers the step (the test in
        ``neighbours.reuse_open`` / ``reuse_periodic``): in an open box with
        its ghost set, in a periodic one with every entry's image shift,
        which follows the particles' wrap counts. Kept entries beyond the
        support are skipped by every pair loop, the rows stay in j order and
        a kept ghost set is a superset of a fresh one in the same order, so
        results are bit-identical to a rebuild every step.
        """
        keep = self._kept
        if keep is not None:
            nl = keep.nl
            if keep.wraps0 is not None:
                if neighbours.reuse_periodic(self.x, keep.x0, self.wraps - keep.wraps0, H_search,
                                             keep.H_build, kappa, self._L, self.box_hi,
                                             nl.start, nl.nbr, nl.shift, nl.dx, nl.r):
                    self.list_reuses += 1
                    return self.x, nl
            else:
                x_ext = np.empty((self.n + keep.src.size, self.dim))
                if neighbours.reuse_open(self.x, keep.x0, H_search, keep.H_build, kappa,
                                         keep.src, keep.wall, x_ext, nl.start, nl.nbr, nl.dx,
                                         nl.r):
                    self.src, self.wall = keep.src, keep.wall
                    self.list_reuses += 1
                    return x_ext, nl
        H_build = H_search * (1.0 + self.skin) if self.skin > 0.0 else H_search
        depth = kappa * float(H_build.max()) * 1.0001
        x_ext = self._extend(self.x, depth)
        # Alternate two storages: this build never overwrites the list of the
        # previous one (ListBuffers says why they are kept at all).
        # A list kept in a periodic box is refreshed through its entries'
        # image shifts, which the build writes as it goes.
        kept_periodic = self.skin > 0.0 and any(self.periodic)
        nl = neighbours.build(x_ext, self.ghost(H_build), kappa, self.box_lo, self.box_hi,
                              self.periodic, n_query=self.n,
                              out=self._list_buffers[self.list_builds % 2],
                              shifts=kept_periodic)
        self.list_builds += 1
        self._kept = None
        if kept_periodic:
            self._kept = _KeptList(self.x.copy(), H_build, self.src, self.wall, nl,
                                   self.wraps.copy())
        elif self.skin > 0.0:
            self._kept = _KeptList(self.x.copy(), H_build, self.src, self.wall, nl)
        return x_ext, nl

    def ghost(self, q: np.ndarray, parity: float = 1.0) -> np.ndarray:
        """Extend a real-particle array with its ghost copies (parity -1 negates)."""
        if self.src.size == 0:
            return q
        g = q[self.src]
        if parity != 1.0:
            g = parity * g
        return np.concatenate([q, g])

    def ghost_vector(self, q: np.ndarray) -> np.ndarray:
        """Extend an (N, d) vector field: the wall-normal component flips."""
        if self.src.size == 0:
            return q
        return _extend_vector(np.ascontiguousarray(q), self.src)

    # --- forces ---------------------------------------------------------------
    def evaluate_forces(self, v_hat: np.ndarray | None = None, e_hat: np.ndarray | None = None):
        """Density, EOS and the scheme's force at the current positions."""
        v_hat = self.v if v_hat is None else v_hat
        e_hat = self.e if e_hat is None else e_hat
        t0 = _time.perf_counter()
        # One list serves the density pass (kappa 1) and the force pass.
        kappa_max = max(1.0, self.kappa)
        full = False  # True once this step needs the list to reach H_search
        for _attempt in range(6):
            H_search = np.minimum(self.H * SEARCH_SLACK, self.H_hi)
            while True:
                if full:
                    # The list reaches H_search and no iterate is flagged short
                    # (not even an H above H_search that a wider-search retry
                    # left): exactly the solve on a list built at H_search.
                    H_list, H_cover = H_search, np.full(self.n, np.inf)
                else:
                    H_list = H_cover = np.minimum(self.H * LIST_COVER, H_search)
                x_ext, nl = self._neighbour_list(H_list, kappa_max)
                t1 = _time.perf_counter()
                self.phase_s["neighbours"] += t1 - t0
                if self._m_ext[0] is not self.src:  # masses are fixed: extend once per ghost set
                    self._m_ext = (self.src, self.ghost(self.m))
                m_ext = self._m_ext[1]
                rho = np.empty(self.n)
                omega = np.empty(self.n)
                iters = np.empty(self.n, dtype=np.int64)
                flags = np.empty(self.n, dtype=np.int64)
                inside = np.empty(self.n, dtype=np.int64)
                H = self.H.copy()
                solve_density(m_ext, H, H_search, H_cover, self.H_lo, self.H_hi, nl.start,
                              nl.nbr, nl.r, self.n, self.dim, self.kid, self.eta,
                              self._density_tol, self._density_max_iter, rho, omega, iters,
                              flags, inside)
                t0 = _time.perf_counter()
                self.phase_s["density"] += t0 - t1
                n_wider, n_bound, n_iters, n_short = _density_tallies(flags, iters)
                if n_short == 0:
                    break
                full = True  # an iterate left the list's reach: again on one that holds H_search
                self.list_short += 1
            if n_wider == 0:
                break
            self.H = np.where(flags == 2, H * SEARCH_SLACK, H)
        else:
            raise Unstable("smoothing lengths kept growing past the neighbour search",
                           t=self.t)
        self.H = H
        self.newton_iters += n_iters
        self.n_at_bound = n_bound
        self.rho, self.omega = rho, omega
        self.n_inside = inside
        P = np.empty(self.n)
        c = np.empty(self.n)
        self.eos.fill(rho, e_hat, self.gamma, P, c)
        if self.eos.barotropic:  # e = e(rho): the work the pressure stores
            self.e[:] = e_hat
        self.P, self.c = P, c
        # Extended arrays the scheme's pair loops read: the scalars are extended
        # as the rows of one block (one gather instead of six).
        self.xe = x_ext
        self.ve = self.ghost_vector(np.ascontiguousarray(v_hat))
        self.me = m_ext
        self.ee, self.He, self.rhoe, self.omegae, self.Pe, self.ce = _extend_block(
            e_hat, H, rho, omega, P, c, self.src)
        self.nl = nl
        self.check_state()
        a = np.zeros((self.n, self.dim))
        dedt = np.zeros(self.n)
        vsig = np.empty(self.n)
        t1 = _time.perf_counter()
        # The force loop also takes the time step's signal speed over its pairs.
        self.dt_scheme = float(self.scheme.forces(self, nl, self.params, a, dedt, vsig))
        if self.nu > 0.0:  # a case that declares a viscosity: its term after the scheme's
            self.dt_viscous = ns_viscosity.add(self, nl, a, dedt)
        self.phase_s["force"] += _time.perf_counter() - t1
        if self.tau > 0.0:
            a -= v_hat / self.tau
        self.a = a
        self.dedt = dedt if self.energy else np.zeros(self.n)
        self.vsig = vsig

    def check_state(self):
        i = _first_bad_state(self.rho, self.P, float(self.eos.p_min))
        if i >= 0:
            raise Unstable(f"non-finite or negative state at particle {i} "
                           f"(rho={self.rho[i]:.4g}, P={self.P[i]:.4g})", t=self.t)
        frac = self.n_at_bound / self.n
        if frac > float(self.cfg["stability"]["h_bound_fraction"]):
            raise Unstable(f"{self.n_at_bound} particles ({100 * frac:.1f} %) at the H bound "
                           f"(density.h_bound = {self.cfg['density']['h_bound']})", t=self.t)

    def _check_viscous_steps(self) -> None:
        """Infeasible when the diffusion limit alone needs more than
        time.max_steps steps to reach t_end, whatever the flow does.

        Every step is at most C_NU (min H / 2)^2 / nu and H never passes
        H_hi (density.h_bound times its start), so t_end needs at least
        t_end over that bound's value at H_hi: a bound, not a projection (the
        real steps are shorter). Taylor-Green at viscosity = 1e300 ran to its
        wall-clock guard at 1e-304 a step.
        """
        dt_max = ns_viscosity.time_step(self.H_hi, self.nu)
        need = float(self.cfg["t_end"]) / dt_max
        max_steps = int(self.cfg["time"]["max_steps"])
        if not need <= max_steps:
            raise Infeasible(f"viscosity = {self.nu:.4g} bounds every step by the diffusion "
                             f"limit, at most {dt_max:.3g} even at H's upper bound "
                             f"(density.h_bound), so t_end = {self.cfg['t_end']:g} needs at "
                             f"least {need:.3g} steps, more than time.max_steps = "
                             f"{max_steps}", t=0.0)

    # --- time step --------------------------------------------------------------
    def timestep(self) -> float:
        tc = self.cfg["time"]
        dt_cfl, dt_force = _dt_limits(self.H, self.vsig, self.a, float(tc["cfl"]),
                                      float(tc["force"]))
        limits = {"cfl": dt_cfl, "force": dt_force, "scheme": self.dt_scheme}
        if self.nu > 0.0:
            limits["viscous"] = self.dt_viscous
        which = min(limits, key=limits.get)
        dt = limits[which]
        fixed = float(tc["dt"])
        if fixed > 0:
            if self.step_count == 0 and fixed > dt:
                raise Infeasible(f"fixed time.dt = {fixed:.4g} exceeds the stability limit "
                                 f"{dt:.4g} ({which} criterion) at t = 0", t=0.0)
            dt, which = fixed, "fixed"
        return dt, which

    # --- the step ---------------------------------------------------------------
    def step(self, t_stop: float) -> None:
        """Advance one step of the run's integrator, landing exactly on ``t_stop`` if it is near."""
        dt, which = self.timestep()
        if not self.t + dt > self.t:
            # A step that leaves t where it is (0, NaN, or below t's last bit)
            # repeats forever; the collapse test below cannot see it when the
            # first step is already such a step.
            cls = Infeasible if self.step_count == 0 else Unstable
            raise cls(f"the time step {dt:.3g} ({which} criterion) does not advance "
                      f"t = {self.t:.6g}", t=self.t)
        if self.dt0 is None:
            self.dt0 = dt
        if dt < float(self.cfg["stability"]["min_dt_fraction"]) * self.dt0:
            raise Unstable(f"time step collapsed to {dt:.3g} ({which}), "
                           f"{dt / self.dt0:.2g} of its initial value", t=self.t)
        remaining = t_stop - self.t
        if dt >= remaining * (1 - 1e-12):
            dt, which = remaining, "output"
        elif dt > 0.5 * remaining:
            dt = 0.5 * remaining  # avoid a sliver of a last step
        self.dt_binding[which] += 1
        self._integrate(self, dt, t_stop if which == "output" else self.t + dt)
        self.dt = dt
        self.step_count += 1

    def wrap(self):
        for ax, per in enumerate(self.periodic):
            if per:
                _wrap_axis(self.x, self.wraps, ax, float(self.box_lo[ax]),
                           float(self.box_hi[ax] - self.box_lo[ax]))

    # --- diagnostics --------------------------------------------------------------
    def energies(self) -> dict:
        ek = 0.5 * float(np.sum(self.m[:, None] * self.v**2))
        ei = float(np.sum(self.m * self.e))
        extra = float(self.scheme.extra_energy(self, self.params))
        return {"E_kin": ek, "E_int": ei, "E_pot": extra, "E_tot": ek + ei + extra}

    def momentum(self) -> np.ndarray:
        return np.sum(self.m[:, None] * self.v, axis=0)

    def neighbour_count(self) -> tuple[float, float]:
        """Mean and spread of the entries inside each H_i (r/H_i < 1), as the
        last density solve counted them (neighbours.count_inside's numbers)."""
        c = self.n_inside.astype(np.float64)
        mean = float(c.mean()) if c.size else 0.0
        return mean, float(np.sqrt(max(float((c * c).mean()) - mean * mean, 0.0))) if c.size else 0.0

    def run(self, t_end: float, outputs: list[float], on_output, on_step=None,
            max_wall_s: float = np.inf, max_steps: int = 10**9, stop=None,
            clock=None) -> None:
        """Integrate to ``t_end``, calling ``on_output(sim)`` at each output time.

        ``stop(sim)`` returning True ends the run early (a settled state); the
        last state is then output too. ``max_wall_s`` is measured by ``clock``
        (default ``time.perf_counter``; the runner passes one that stops
        while numba compiles).
        """
        clock = clock or _time.perf_counter
        wall0 = clock()
        pending = [t for t in outputs if t > 0]
        on_output(self)
        while self.t < t_end * (1 - 1e-14):
            target = pending[0] if pending else t_end
            self.step(target)
            if on_step is not None:
                on_step(self)
            if pending and self.t >= pending[0] * (1 - 1e-14):
                pending.pop(0)
                on_output(self)
            if stop is not None and stop(self):
                return
            if clock() - wall0 > max_wall_s:
                raise Timeout(f"wall-clock guard run.max_wall_s = {max_wall_s:g} s hit "
                              f"after {self.step_count} steps", t=self.t)
            if self.step_count >= max_steps:
                raise Timeout(f"time.max_steps = {max_steps} reached", t=self.t)


def _set_threads(cfg: dict, n: int) -> int:
    """Apply the run's numba thread count (run.threads; 0 = auto).

    A 1D shock-tube step takes ~0.3 ms: splitting its loops over threads
    costs more in synchronisation than it saves (measured 40x slower on a
    loaded 2-core machine), so small runs go serial.
    """
    import numba

    want = int(cfg["run"]["threads"])
    if want <= 0:
        want = 1 if n < int(cfg["run"]["parallel_min"]) else numba.config.NUMBA_NUM_THREADS
    want = max(1, min(want, numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(want)
    return want

