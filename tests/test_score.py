"""psph score: readers on real files (tests/data), exact reproduction of a
run's own metrics, and one exit-2 message for each bad input (issue 16)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from psph_bench.config import ConfigError
from psph_bench.peers import readers

REPO = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
SOD = REPO / "configs" / "sod.yaml"
SETTLING = REPO / "configs" / "settling.yaml"
# The committed SWIFT Sod file sits in SWIFT's box [0, 1): the same tube shifted.
SWIFT_TUBE = ("--set", "domain=[0.0, 1.0]", "--set", "x0=0.5")


def _scores(res) -> list[dict]:
    assert res.exit_code == 0, res.output
    return [json.loads(line) for line in res.stdout.splitlines() if line.strip()]


def _bad(res, *words):
    """Exit 2, one line on stderr naming the problem, nothing on stdout, no traceback."""
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.stderr
    for w in words:
        assert w in lines[0], lines[0]


def test_scores_a_suite_run_exactly(cli, tmp_path):
    """Scoring a run's final snapshot gives that run's own metrics, every one, exactly."""
    res = cli("run", SOD, "--scheme", "mpm", "--set", "particles.n=90", "--results", tmp_path,
              "--json", "--quiet")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    final = Path(summary["run_dir"]) / summary["snapshots"][-1]
    (score,) = _scores(cli("score", final, "--case", SOD, "--json"))
    assert score["reader"] == "psph" and score["t_exact"] == summary["t_end"]
    assert score["metrics"] == summary["metrics"]  # widths included


def test_suite_fixture_table_and_json(cli):
    res = cli("score", DATA / "psph_sod_1d.hdf5", "--case", SOD)
    assert res.exit_code == 0, res.output
    assert "l1_rho" in res.stdout and "window [-0.4, 0.4]" in res.stdout
    (s,) = _scores(cli("score", DATA / "psph_sod_1d.hdf5", "--case", SOD, "--json"))
    assert s["reader"] == "psph" and s["n_particles"] == 90 and s["dimension"] == 1
    assert s["time"] == pytest.approx(0.15)
    assert 0 < s["metrics"]["l1_rho"] < 0.05 and s["metrics"]["r2_rho"] > 0.9


def test_swift_1d_reads_through_swiftsimio(cli):
    """The same state in SWIFT's layout (box [0, 1)) scores as the suite's file."""
    import swiftsimio

    data = swiftsimio.load(str(DATA / "swift_sod_1d.hdf5"))
    assert data.metadata.dimension == 1 and data.gas.densities.shape == (90,)
    snap = readers.read(DATA / "swift_sod_1d.hdf5")
    assert snap.reader == "swift" and snap.dim == 1 and snap.pos.shape == (90, 1)
    assert snap.kernel_gamma == pytest.approx(1.732051, rel=1e-6)
    (ref,) = _scores(cli("score", DATA / "psph_sod_1d.hdf5", "--case", SOD, "--json"))
    (sw,) = _scores(cli("score", DATA / "swift_sod_1d.hdf5", "--case", SOD, *SWIFT_TUBE,
                        "--json"))
    assert sw["reader"] == "swift" and sw["code"] == "SWIFT"
    for k in ("l1_rho", "l1_u", "l1_p", "l1_e", "r2_rho", "r2_u"):  # float32 fields in the file
        assert sw["metrics"][k] == pytest.approx(ref["metrics"][k], rel=1e-4), k


def test_swift_2d_settling(cli):
    (s,) = _scores(cli("score", DATA / "swift_2d.hdf5", "--case", SETTLING, "--json"))
    assert s["dimension"] == 2 and s["n_particles"] == 70
    op = s["metrics"]["order_parameter"]
    assert op["final"] > 0 and "initial" not in op
    assert len(s["metrics"]["gr"]["g"]) > 0


def test_missing_file(cli):
    _bad(cli("score", DATA / "nope.hdf5", "--case", SOD), "nope.hdf5", "not found")


def test_text_file(cli, tmp_path):
    p = tmp_path / "notes.txt"
    p.write_text("x rho\n0.1 1.0\n")
    _bad(cli("score", p, "--case", SOD), "notes.txt", "neither HDF5 nor npz")


def test_hdf5_no_reader_knows(cli, tmp_path):
    p = tmp_path / "other.hdf5"
    with h5py.File(p, "w") as f:
        f.create_dataset("data", data=np.arange(3.0))
    _bad(cli("score", p, "--case", SOD), "no reader knows")


def test_2d_snapshot_for_1d_case(cli):
    _bad(cli("score", DATA / "swift_2d.hdf5", "--case", SOD), "2D snapshot", "1D")


def test_snapshot_without_densities(cli):
    _bad(cli("score", DATA / "swift_ic_1d.hdf5", "--case", SOD, *SWIFT_TUBE), "no densities")


def test_domain_mismatch(cli):
    _bad(cli("score", DATA / "swift_sod_1d.hdf5", "--case", SOD), "box [0, 1]",
         "domain [-0.5, 0.5]")


def test_case_it_cannot_score(cli):
    # Receding flows that open a vacuum: no exact solution to score against.
    _bad(cli("score", DATA / "psph_sod_1d.hdf5", "--case", SOD, "--set", "left.u=-20.0",
             "--set", "right.u=20.0"), "vacuum")


def test_one_bad_file_scores_none(cli):
    res = cli("score", DATA / "psph_sod_1d.hdf5", DATA / "swift_2d.hdf5", "--case", SOD)
    _bad(res, "swift_2d.hdf5")


def test_registry_interface():
    assert list(readers.READERS) == ["psph", "swift", "pysph-hdf5", "pysph-npz", "jaxsph"]
    for r in readers.READERS.values():
        assert callable(r.can_read) and callable(r.read)
    assert readers.READERS["psph"].can_read(DATA / "psph_sod_1d.hdf5")
    assert not readers.READERS["psph"].can_read(DATA / "swift_sod_1d.hdf5")


def test_peer_runs_are_cached_and_listed(tmp_path):
    """A run directory whose DONE holds the same spec is not run again (a second
    `make peers` does nothing), and results() lists it for the report."""
    from psph_bench.peers import driver, results

    env = driver.Env(python="/nonexistent/python", version="1.0b2")
    run = driver.RUNS[0]
    rd = tmp_path / "peers" / "pysph" / run.case / run.setting
    rd.mkdir(parents=True)
    rec = {"code": "pysph", "version": "1.0b2", "case": run.case, "scheme": run.scheme,
           "setting": run.setting, "dt": run.dt, "status": "done", "wall_s": 2.0, "steps": 1500,
           "n_particles": 720, "updates_per_s": 540000.0, "metrics": {"l1_rho": 2.38e-3}}
    (rd / "score.json").write_text(json.dumps(rec))
    (rd / "DONE").write_text(json.dumps({"spec": driver._spec(run, env)}))
    assert driver.run_one(run, env, tmp_path) == rec  # would fail to start the interpreter
    (got,) = results(tmp_path)
    assert got["l1_rho"] == 2.38e-3 and got["setting"] == "mpm" and got["dt"] == 1e-4
    assert got["score_file"] == str(rd / "score.json") and got["updates_per_s"] == 540000.0
    assert results(tmp_path / "nothing") == []


def test_peer_runs_go_two_at_a_time_and_keep_their_order(monkeypatch, tmp_path):
    """PySPH's single-threaded runs share the machine (--jobs at once, smallest
    dt first); JAX-SPH's, which thread themselves, run alone; the records come
    back in RUNS order."""
    import threading
    import time

    from psph_bench.peers import driver

    lock, live, seen, started = threading.Lock(), [], [], []

    def fake(run, env, root, log=print):
        with lock:
            live.append(run)
            started.append(run)
            seen.append([r.code for r in live])
        time.sleep(0.2)  # long enough for the pool to start its second
        with lock:
            live.remove(run)
        return {"name": run.name}

    monkeypatch.setattr(driver, "run_one", fake)
    envs = {name: driver.Env(python="py") for name in driver.CODES}
    recs = driver.run_all(list(driver.RUNS), envs, tmp_path, jobs=2)
    assert [r["name"] for r in recs] == [r.name for r in driver.RUNS]
    assert max(len(s) for s in seen) == 2  # two at once
    assert all(s.count("jaxsph") == len(s) == 1 for s in seen if "jaxsph" in s)
    pysph = [r for r in started if r.code == "pysph"]
    # the smallest fixed dt starts first; adaptive runs (dt None: KH's) last
    assert pysph[0].dt == min(r.dt for r in pysph if r.dt is not None)
    assert all(r.dt is None for r in pysph[len(pysph) - sum(r.dt is None for r in pysph):])
    driver.run_all(list(driver.RUNS), envs, tmp_path, jobs=1)
    assert max(len(s) for s in seen[len(driver.RUNS):]) == 1


PYSPH_SOD = REPO / "configs" / "peers" / "pysph_sod.yaml"


def test_pysph_hdf5_and_npz(cli):
    """Real PySPH 1.0b2 output (its Sod example, MPM, --nl 40: 45 particles at
    t = 0.15), HDF5 as it writes it and npz through pysph.solver.utils.dump;
    read without PySPH installed, the two score alike."""
    h5, npz = DATA / "pysph_sod_mpm_nl40.hdf5", DATA / "pysph_sod_mpm_nl40.npz"
    a, b = readers.read(h5), readers.read(npz)
    assert (a.reader, b.reader) == ("pysph-hdf5", "pysph-npz")
    assert a.dim == 1 and a.n == 45 and a.time == pytest.approx(0.15) and a.box is None
    np.testing.assert_array_equal(a.rho, b.rho)
    np.testing.assert_array_equal(a.pos, b.pos)
    assert a.kernel_gamma == 3.0  # PySPH's gas-dynamics Gaussian
    sa, sb = _scores(cli("score", h5, npz, "--case", PYSPH_SOD, "--json"))
    assert sa["metrics"] == sb["metrics"]
    assert sa["metrics"]["l1_rho"] == pytest.approx(0.027312, rel=1e-4)


def test_pysph_hdf5_without_densities(cli, tmp_path):
    import shutil

    p = tmp_path / "no_rho.hdf5"
    shutil.copy(DATA / "pysph_sod_mpm_nl40.hdf5", p)
    with h5py.File(p, "r+") as f:
        del f["particles/fluid/arrays/rho"]
    _bad(cli("score", p, "--case", PYSPH_SOD), "no densities")


JAXSPH = DATA / "jaxsph_tgv" / "traj_25.h5"


def test_jaxsph_state():
    """Real JAX-SPH 0.1.0 output (psph_bench/peers/jaxsph_tgv.py --dx 0.1 --t-end 0.05
    --write-every 5: 26 steps of dt = 0.05/26 on a 10 x 10 lattice): the time comes
    from the run's config.yaml, (k + 1) dt; the velocities are the vortex's, decayed
    a little (viscosity 0.01) and not yet far from the exact field."""
    snap = readers.read(JAXSPH)
    assert snap.reader == "jaxsph" and snap.dim == 2 and snap.n == 100
    assert snap.time == pytest.approx(0.05, rel=1e-12)
    assert snap.box is not None and np.allclose(snap.box[0], 0) and np.allclose(snap.box[1], 1)
    assert np.allclose(snap.H, 3 * 0.1) and snap.kernel_gamma == 3.0  # quintic, h = dx
    assert np.allclose(snap.m, 0.01) and np.all(np.abs(snap.rho - 1) < 0.05)
    x, y = snap.pos[:, 0], snap.pos[:, 1]
    u0 = -np.cos(2 * np.pi * x) * np.sin(2 * np.pi * y)
    assert np.mean(np.abs(snap.vel[:, 0] - u0)) < 0.1
    for other in ("psph", "swift", "pysph-hdf5"):
        assert not readers.READERS[other].can_read(JAXSPH)


def test_jaxsph_state_without_its_config(tmp_path):
    """A JAX-SPH state moved away from its config.yaml has no time: exit 2, one message."""
    import shutil

    f = tmp_path / "traj_25.h5"
    shutil.copy(JAXSPH, f)
    with pytest.raises(ConfigError, match="config.yaml"):
        readers.read(f)


def test_jaxsph_taylor_green_score(cli):
    """psph score on the JAX-SPH state against the suite's Taylor-Green case: the
    vortex's amplitude after t = 0.05 decays at the viscous rate b = -8 pi^2 / Re
    within a few per cent (two-point rate from the exact start), L1(u) small."""
    res = cli("score", JAXSPH, "--case", REPO / "configs" / "taylor_green.yaml", "--json")
    assert res.exit_code == 0, res.output
    (out,) = [json.loads(line) for line in res.stdout.splitlines()]
    m = out["metrics"]
    assert out["case"] == "taylor_green" and out["reader"] == "jaxsph"
    assert m["decay_rate_exact"] == pytest.approx(-8 * np.pi**2 / 100)
    assert m["decay_rate_error"] < 0.05 and m["l1_u"] < 0.1 and m["max_density_error"] < 0.05


def test_taylor_green_score_of_a_lost_vortex(cli, tmp_path):
    """A state whose vortex is gone (the JAX-SPH state's velocities at 0.2 %,
    as PySPH's WCSPH leaves them at t = 2): below the decay fit's 1 % floor,
    so no decay rate, and a note that says why instead of a number."""
    import shutil

    import h5py

    d = tmp_path / "lost"
    shutil.copytree(JAXSPH.parent, d)
    with h5py.File(d / JAXSPH.name, "r+") as f:
        f["u"][...] = 0.002 * f["u"][()]
    res = cli("score", d / JAXSPH.name, "--case", REPO / "configs" / "taylor_green.yaml",
              "--json")
    assert res.exit_code == 0, res.output
    (out,) = [json.loads(line) for line in res.stdout.splitlines()]
    # L1(u) is then a gas at rest's, the mean of |mode| (0.67)
    assert out["metrics"]["decay_rate"] is None and out["metrics"]["l1_u"] > 0.6
    assert any("below the decay fit's floor of 0.01 U" in n and "vortex is lost" in n
               for n in out["notes"]), out["notes"]
    # the intact state has no such note
    res = cli("score", JAXSPH, "--case", REPO / "configs" / "taylor_green.yaml", "--json")
    assert not any("vortex is lost" in n for n in json.loads(res.stdout)["notes"])


def test_score_refuses_a_case_it_cannot_score(cli, monkeypatch):
    """Every case the suite has is scored today; a case psph score does not
    know (one added later) is refused with exit 2 and one message."""
    from psph_bench.cases import CASES
    from psph_bench.peers import score

    assert set(score.SCORED) == set(CASES)
    monkeypatch.setattr(score, "SCORED", tuple(c for c in score.SCORED if c != "taylor_green"))
    res = cli("score", JAXSPH, "--case", REPO / "configs" / "taylor_green.yaml")
    _bad(res, "cannot score", "taylor_green")


def test_pysph_neighbour_count_of_a_lattice(monkeypatch):
    """pysph_neighbours: n V_d (gamma_K h)^d and the count inside the support,
    on a periodic 40^2 lattice at h = 1.2 dx with a Gaussian cut at 3h
    (PySPH's Kelvin-Helmholtz MPM): pi 3.6^2, and the lattice points within
    3.6 spacings less the particle itself."""
    from psph_bench.peers import paired
    from psph_bench.peers.readers import Snapshot

    n = 40
    dx = 1.0 / n
    g = (np.arange(n) + 0.5) * dx
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    N = pos.shape[0]
    snap = Snapshot(time=0.0, dim=2, pos=pos, vel=np.zeros_like(pos), rho=np.ones(N), p=None,
                    u=None, m=np.full(N, dx * dx), h=np.full(N, 1.2 * dx), kernel_gamma=3.0,
                    H=np.full(N, 3.6 * dx),
                    box=(np.zeros(2), np.ones(2)), code="PySPH")
    monkeypatch.setattr(paired, "read", lambda path: snap)
    got = paired.pysph_neighbours(Path("unused"))
    assert got["volume"] == pytest.approx(np.pi * 3.6**2, rel=1e-12)
    a = np.arange(-4, 5)
    inside = int(np.count_nonzero(a[:, None] ** 2 + a[None, :] ** 2 < 3.6**2)) - 1
    assert got["within"] == pytest.approx(inside, abs=1e-9)


# --- the centred scenes: Noh and Sedov (issue #15's peers, PySPH's own examples) ---

NOH = REPO / "configs" / "noh.yaml"
SEDOV = REPO / "configs" / "sedov.yaml"


@pytest.mark.parametrize("config, sets", [
    (NOH, ("particles.n=1200", "t_end=0.1")),
    (SEDOV, ("particles.n=1024", "t_end=0.02")),
    (REPO / "configs" / "gresho.yaml", ("particles.n=256", "t_end=0.05")),
    (REPO / "configs" / "square.yaml", ("particles.n=448", "t_end=0.05")),
])
def test_scores_a_scene_run_exactly(cli, tmp_path, config, sets):
    """A Noh, Sedov, Gresho or square run's final snapshot scores to that
    run's own metrics, less the suite start's description (lattice, glass,
    Noh's disc edge, Gresho's initial L1)."""
    from psph_bench.peers.score import SUITE_START_KEYS

    over = [a for s in sets for a in ("--set", s)]
    res = cli("run", config, "--scheme", "mpm", *over, "--results", tmp_path, "--json", "--quiet")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    final = Path(summary["run_dir"]) / summary["snapshots"][-1]
    (score,) = _scores(cli("score", final, "--case", config, *over, "--json"))
    want = {k: v for k, v in summary["metrics"].items() if k not in SUITE_START_KEYS}
    assert score["metrics"] == want
    assert all("order" in n for n in score["notes"])  # the square's: dense by order


def _noh_lattice(half: float, nx: int, t: float):
    """PySPH's Noh lattice on [-half, half]^2 with Noh's exact density at t."""
    from psph_bench.exact import noh as exact_noh
    from psph_bench.peers.readers import Snapshot

    dx = 2 * half / nx
    g = np.arange(-half + dx / 2, half, dx)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    r = np.hypot(x[:, 0], x[:, 1])
    rho = exact_noh.profile(r, t, 5 / 3)[0]
    n = x.shape[0]
    return Snapshot(time=t, dim=2, pos=x, vel=np.zeros((n, 2)), rho=rho, p=np.full(n, 1e-6),
                    u=None, m=np.full(n, dx * dx), h=np.full(n, 1.2 * dx), kernel_gamma=2.0,
                    H=np.full(n, 2.4 * dx), box=None, code="test", reader="test")


def test_noh_exact_profile_scores_its_plateau_and_radius():
    """Noh's exact density on a lattice about the origin: the plateau is 16 and
    the binned shock within a bin of r_s = 0.2; no box is required of a centred
    scene, and a file filling r < 1 covers the metrics' 0.6 without a note."""
    from psph_bench.peers.score import load_case, score_snapshot

    cfg = load_case(NOH)
    out = score_snapshot(_noh_lattice(1.0, 100, 0.6), cfg, "noh.hdf5")
    m = out["metrics"]
    assert m["plateau_rho"] == pytest.approx(16.0) and m["l1_rho_preshock"] < 1e-12
    assert abs(m["shock_radius"] - 0.2) <= 0.02
    assert not any("fill" in n for n in out["notes"]) and "clean_radius" not in m


def test_centred_scene_reach_note_and_refusal():
    """A file whose free edge lies inside the metrics' outer radius is scored
    with a note saying so; one that does not surround the shock is refused."""
    from psph_bench.peers.score import load_case, score_snapshot

    cfg = load_case(NOH)
    out = score_snapshot(_noh_lattice(0.5, 50, 0.6), cfg, "small.hdf5")
    assert any("fill r < 0.4" in n for n in out["notes"])
    with pytest.raises(ConfigError, match="centred on the origin"):
        score_snapshot(_noh_lattice(0.15, 20, 0.6), cfg, "tiny.hdf5")


def _kh_series(rate: float, times, nx: int = 32):
    """Snapshots of the unit box whose v_y is the seeded mode grown as e^(rate t)."""
    from psph_bench.peers.readers import Snapshot

    g = (np.arange(nx) + 0.5) / nx
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    n = x.shape[0]
    out = []
    for t in times:
        v = np.zeros((n, 2))
        v[:, 1] = 0.01 * np.exp(rate * t) * np.sin(4 * np.pi * x[:, 0])
        out.append((f"kh_{t:.2f}.hdf5", Snapshot(
            time=float(t), dim=2, pos=x, vel=v, rho=np.ones(n), p=np.full(n, 2.5), u=None,
            m=np.full(n, 1.0 / n), h=np.full(n, 1.2 / nx), kernel_gamma=2.0,
            H=np.full(n, 2.4 / nx), box=(np.zeros(2), np.ones(2)), code="test", reader="test")))
    return out


def test_kh_series_scores_its_growth_rate():
    """A series of snapshots whose mode grows as e^(2t) scores a growth rate
    of 2 (McNally's amplitude is exact for the mode on a lattice); outputs
    after the case's t_end are left out with a note, and one file is refused."""
    from psph_bench.peers.score import load_case, score_series

    cfg = load_case(REPO / "configs" / "kelvin_helmholtz.yaml")
    times = np.arange(0.0, 1.61, 0.05)
    out = score_series(_kh_series(2.0, times), cfg)
    m = out["metrics"]
    assert m["growth_rate"] == pytest.approx(2.0, rel=1e-9)
    assert m["growth_rate_ratio"] == pytest.approx(2.0 / m["growth_rate_linear"])
    assert out["time"] == pytest.approx(1.5) and len(out["files"]) == 31
    assert any("after t_end" in n for n in out["notes"]) and "lattice" not in m
    with pytest.raises(ConfigError, match="needs a series"):
        score_series(_kh_series(2.0, [1.0]), cfg)


def test_gresho_start_for_pysph_and_its_score(tmp_path):
    """make peers' Gresho start (ic.npz, the suite's own 64^2 lattice with
    the exact vortex) holds the suite's positions, velocities and pressure
    balance; scored as a snapshot, that exact state has L1(v_phi) = 0 and no
    radial speed, and the suite start's l1_vphi_initial is left out."""
    from psph_bench.exact import gresho as exact_gresho
    from psph_bench.peers import driver
    from psph_bench.peers.readers import Snapshot
    from psph_bench.peers.score import load_case, score_snapshot

    run = next(r for r in driver.RUNS if r.case == "gresho" and r.setting == "mpm_64")
    driver.write_start(driver.start_arrays(run), tmp_path / "ic.npz")
    d = np.load(tmp_path / "ic.npz")
    x = np.stack([d["x"], d["y"]], axis=1)
    assert x.shape == (4096, 2) and np.allclose(d["rho"], 1.0) and np.allclose(d["m"], 1 / 4096)
    v, P = exact_gresho.fields(x, (0.5, 0.5), 1.0, box=(1.0, 1.0))
    np.testing.assert_allclose(np.stack([d["u"], d["v"]], axis=1), v, atol=1e-14)
    np.testing.assert_allclose(d["p"], P, rtol=1e-12)
    n = x.shape[0]
    snap = Snapshot(time=1.0, dim=2, pos=x, vel=v, rho=d["rho"], p=d["p"], u=d["e"], m=d["m"],
                    h=d["h"], kernel_gamma=2.0, H=2 * d["h"], box=(np.zeros(2), np.ones(2)),
                    code="test", reader="test")
    m = score_snapshot(snap, load_case(REPO / "configs" / "gresho.yaml"), "g.hdf5")["metrics"]
    assert m["l1_vphi"] < 1e-12 and m["max_vr"] < 1e-12 and n == 4096
    assert "l1_vphi_initial" not in m and m["l1_vphi_rest"] > 0.2


def test_a_peer_run_from_the_suites_start_is_keyed_by_the_starts_values(tmp_path):
    """A run that begins from ic.npz is current only while the start it read
    is the one the case makes now: its spec holds the start's digest (of the
    values, so the npz's write time does not enter), which an ic.npz read
    back reproduces, and which another start changes."""
    from psph_bench.peers import driver

    env = driver.Env(python="/nonexistent/python", version="1.0b2")
    r32, r64 = (next(r for r in driver.RUNS if r.case == "gresho" and r.setting == s)
                for s in ("mpm_32", "mpm_64"))
    a = driver.start_arrays(r32)
    driver.write_start(a, tmp_path / "ic.npz")
    back = np.load(tmp_path / "ic.npz")
    assert driver.start_sha256({k: back[k] for k in back.files}) == driver.start_sha256(a)
    spec = driver._spec(r32, env)
    assert spec["start_sha256"] == driver.start_sha256(a) == driver._spec(r32, env, a)["start_sha256"]
    assert driver._spec(r64, env)["start_sha256"] != spec["start_sha256"]
    b = dict(a, x=a["x"] + 1e-15)  # one bit of one position
    assert driver.start_sha256(b) != driver.start_sha256(a)
    assert "start_sha256" not in driver._spec(driver.RUNS[0], env)  # PySPH's own start


def test_pysph_at_another_kernel_factor_runs_through_its_wrapper(tmp_path):
    """A run with a kernel_factor goes through pysph_kernel_factor.py (which
    hands the rest to pysph_example.py), and its spec holds the factor and
    that script's digest; a run without one keeps the spec it had before the
    field existed, so the runs already on disk stay current."""
    import hashlib

    from psph_bench.peers import codes, driver

    env = driver.Env(python="/nonexistent/python", version="1.0b2")
    banded = [r for r in driver.RUNS if r.kernel_factor is not None]
    assert sorted(r.kernel_factor for r in banded) == sorted(codes.SCENE_KERNEL_FACTORS * 2)
    r = banded[0]
    cmd = codes.command(r, env, tmp_path)
    assert cmd[1:4] == [str(codes.KERNEL_FACTOR_SCRIPT), "--kernel-factor", repr(r.kernel_factor)]
    assert cmd[4:6] == ["--example", codes.EXAMPLES["gresho"]] and "--alpha1" in cmd
    spec = driver._spec(r, env)
    assert spec["kernel_factor"] == r.kernel_factor
    assert spec["kernel_factor_script_sha256"] == hashlib.sha256(
        codes.KERNEL_FACTOR_SCRIPT.read_bytes()).hexdigest()
    plain = next(x for x in driver.RUNS if x.setting == "mpm_a0.1_64")
    assert "kernel_factor" not in driver._spec(plain, env)
    assert "kernel_factor_script_sha256" not in driver._spec(plain, env)
    assert codes.command(plain, env, tmp_path)[1] == str(codes.SCRIPT)
    # PySPH's Gaussian reaches 3h: its KH example's K = 1.2 is 40.7 neighbours in 2D
    assert codes.pysph_gaussian_neighbours(1.2, 2) == pytest.approx(math.pi * 3.6 ** 2)
    assert codes.pysph_gaussian_neighbours(1.2, 1) == pytest.approx(7.2)


def test_square_needs_the_cases_start_in_order():
    """The square's dense particles are known by their order in the case's
    start, so a file with another particle count is refused."""
    from psph_bench.peers.score import load_case, score_snapshot

    ((_, snap),) = _kh_series(0.0, [1.0], nx=10)  # 100 particles in the unit box
    with pytest.raises(ConfigError, match="dense particles are known by their order"):
        score_snapshot(snap, load_case(REPO / "configs" / "square.yaml"), "s.hdf5")


def test_hydrostatic_box_dense_particles_are_the_heavier_ones():
    """With unequal masses (PySPH's own hydrostatic box) the dense particles
    are known by their mass, in any order: PySPH's start, shuffled, scores 0
    escaped; its dense particles pushed just past the face count as
    escaped strictly and not a spacing out."""
    from psph_bench.peers.readers import Snapshot
    from psph_bench.peers.score import load_case, score_snapshot

    cfg = load_case(REPO / "configs" / "hydrostatic_box.yaml")
    g = (np.arange(50) + 0.5) / 50
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    x = x[np.random.default_rng(3).permutation(len(x))]
    dense = np.all(np.abs(x - 0.5) < 0.25 - 1e-9, axis=1)
    n = len(x)
    rho = np.where(dense, 4.0, 1.0)
    edge = np.nonzero(dense & (x[:, 0] > 0.72))[0][:20]  # of the last column's 24
    x[edge, 0] += 0.015  # the last dense column, 0.73 -> 0.745: still inside
    x[edge[:10], 0] += 0.03  # 0.775: beyond the face and the margin 0.5 / 24
    snap = Snapshot(time=3.0, dim=2, pos=x, vel=np.zeros((n, 2)), rho=rho, p=np.ones(n),
                    u=None, m=rho / n, h=np.full(n, 0.024), kernel_gamma=3.0,
                    H=np.full(n, 0.072), box=(np.zeros(2), np.ones(2)), code="test",
                    reader="test")
    m = score_snapshot(snap, cfg, "box.hdf5")["metrics"]
    assert (m["n_dense"], m["v_rms"], m["l1_p"]) == (576, 0.0, 0.0)
    assert (m["escaped_strict"], m["escaped"]) == (10, 10)
    x[edge[10:], 0] += 0.006  # 0.751: beyond the face, not beyond the margin
    m = score_snapshot(snap, cfg, "box.hdf5")["metrics"]
    assert (m["escaped_strict"], m["escaped"]) == (20, 10)


def test_every_peer_run_has_its_case_file_and_headline():
    """Each make peers run names a case the driver scores against and a metric
    its log line quotes, and a run that starts from the suite's start names
    the script that reads it."""
    from psph_bench.peers import codes, driver

    for r in driver.RUNS:
        assert r.case in driver.CASE_FILES and driver.CASE_FILES[r.case].exists(), r.name
        assert r.case in driver.HEADLINE, r.name
        if r.start:
            assert r.case in codes.SCRIPTS and "--ic" in r.args, r.name


def test_make_peers_succeeds_when_a_peer_crashes_on_its_own_set_up(monkeypatch, tmp_path,
                                                                    capsys):
    """A peer run that fails in the peer code (PySPH's GSPH Noh segfaults) is
    a recorded finding: make peers exits 0 and names it; with no peer code
    found at all it exits 1."""
    import dataclasses

    from psph_bench.peers import driver

    fake = dataclasses.replace(driver.CODES["pysph"], version=lambda python: "1.0b2")
    monkeypatch.setitem(driver.CODES, "pysph", fake)
    recs = [{"code": "pysph", "case": "noh", "setting": "gsph", "status": "failed"},
            {"code": "pysph", "case": "sod", "setting": "mpm", "status": "done",
             "metrics": {"l1_rho": 0.01}, "wall_s": 1.0, "updates_per_s": 1.0}]
    monkeypatch.setattr(driver, "run_all", lambda runs, envs, root, jobs: recs)
    args = ["--results", str(tmp_path), "--code", "pysph", "--no-throughput"]
    assert driver.main(args) == 0
    assert "failed in the peer code itself" in capsys.readouterr().out
    monkeypatch.setitem(driver.CODES, "pysph", dataclasses.replace(
        fake, version=lambda python: (_ for _ in ()).throw(LookupError("no PySPH"))))
    assert driver.main(args) == 1


@pytest.mark.parametrize("field,words", [("short", "has shape (10,)"), ("bytes", "not numbers")])
def test_a_field_that_is_not_a_number_per_particle(cli, tmp_path, field, words):
    """Densities cut to 10 entries for 90 particles, or stored as strings,
    reached the metrics and crashed there (IndexError, ValueError)."""
    p = tmp_path / "bad.hdf5"
    p.write_bytes((DATA / "psph_sod_1d.hdf5").read_bytes())
    with h5py.File(p, "r+") as f:
        d = f["PartType0/Densities"][...]
        del f["PartType0/Densities"]
        f["PartType0/Densities"] = d[:10] if field == "short" else np.array([b"a"] * len(d))
    _bad(cli("score", p, "--case", SOD), "bad.hdf5", words)
