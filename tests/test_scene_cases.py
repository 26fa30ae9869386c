"""The periodic scene cases (issue #15): set-ups, configuration, the record hook, smoke runs.

Set-up checks build particles only (no solver); the smoke runs go through
the CLI with one scheme, a few particles and a few steps.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from psph_bench import config
from psph_bench.analysis.scenes import mode_amplitude
from psph_bench.cases import CASES
from psph_bench.cases import gresho as gresho_case
from psph_bench.cases import kelvin_helmholtz as kh_case
from psph_bench.cases import square as square_case
from psph_bench.cases.scene_box import lattice_shape, unit_box_lattice
from psph_bench.exact import gresho as exact_gresho
from psph_bench.exact.kelvin_helmholtz import MCNALLY, profile
from tests.conftest import CONFIGS

SCENES = ("gresho", "square", "kelvin_helmholtz")  # sedov: below
GAMMA = 5.0 / 3.0


def _cfg(name: str, *sets: str) -> dict:
    return config.load(CONFIGS / f"{name}.yaml", list(sets))


@pytest.mark.parametrize("name", SCENES)
def test_preset_is_the_scene(name):
    cfg = _cfg(name)
    assert cfg["case"] == name and CASES[name].NAME == name
    assert cfg["dimension"] == 2 and cfg["gamma"] == pytest.approx(GAMMA, rel=1e-15)
    assert cfg["lattice"] == "square"  # the default lattice is stated in the preset


@pytest.mark.parametrize("n,kind", [(1024, "square"), (1000, "square"), (4096, "square"),
                                    (1024, "hexagonal"), (300, "hexagonal")])
def test_lattice_is_the_nearest_that_fits(n, kind):
    nx, ny = lattice_shape(n, kind)
    x = unit_box_lattice(n, kind)
    assert x.shape == (nx * ny, 2)
    assert abs(nx * ny - n) <= max(nx, ny)  # nearest: within one row
    assert np.all((x > 0) & (x < 1))
    assert len({tuple(p) for p in np.round(x, 12)}) == len(x)
    if kind == "hexagonal":
        assert ny % 2 == 0  # periodic in y
        assert 1.0 / ny / (1.0 / nx) == pytest.approx(math.sqrt(3) / 2, rel=0.1)


def test_gresho_setup_is_the_exact_field_in_pressure_balance():
    cfg = _cfg("gresho")
    p = gresho_case.setup(cfg, "mpm")
    n = p.x.shape[0]
    assert n == 1024 and p.m.sum() == pytest.approx(1.0, rel=1e-14)
    assert np.ptp(p.m) == 0.0 and p.energy and p.periodic == (True, True)
    assert p.damping_time == 0.0 and not p.walls
    v, P = exact_gresho.fields(p.x, (0.5, 0.5), box=(1.0, 1.0))
    np.testing.assert_array_equal(p.v, v)
    # On the particles the pressure is the exact balance: P_i = (gamma - 1) rho e_i,
    # and P(r) satisfies dP/dr = rho v_phi^2 / r (finite differences at the
    # particles' radii, away from the breaks).
    np.testing.assert_allclose((GAMMA - 1.0) * 1.0 * p.e, P, rtol=1e-14)
    r = np.hypot(*(p.x - 0.5).T)
    for ri in r[(np.abs(r - 0.2) > 0.01) & (np.abs(r - 0.4) > 0.01) & (r > 0.01)][:50]:
        h = 1e-6
        dPdr = (exact_gresho.pressure(ri + h) - exact_gresho.pressure(ri - h)) / (2 * h)
        assert dPdr == pytest.approx(exact_gresho.v_phi(ri) ** 2 / ri, rel=1e-6, abs=1e-9)
    # The particles ids are the lattice numbering (a permutation).
    assert sorted(p.ids) == list(range(n))


def test_gresho_hexagonal_and_count():
    p = gresho_case.setup(_cfg("gresho", "lattice=hexagonal", "particles.n=400"), "mpm")
    nx, ny = lattice_shape(400, "hexagonal")
    assert p.x.shape[0] == nx * ny and p.m.sum() == pytest.approx(1.0, rel=1e-14)


def test_square_setup_equal_masses_and_densities():
    cfg = _cfg("square")
    p = square_case.setup(cfg, "mpm")
    x, dense, _ = square_case.positions(cfg)
    assert p.x.shape[0] == 1792 and int(dense.sum()) == 32 * 32  # 32^2 outside
    assert np.ptp(p.m) == 0.0 and p.m[0] == pytest.approx(1.0 / 32**2, rel=1e-14)
    assert p.m.sum() == pytest.approx(0.75 * 1.0 + 0.25 * 4.0, rel=1e-12)  # the exact mass
    rho = p.m / p.spacing**2  # the lattice density m / dx^2
    np.testing.assert_allclose(rho[dense], 4.0, rtol=1e-12)
    np.testing.assert_allclose(rho[~dense], 1.0, rtol=1e-12)
    np.testing.assert_allclose((GAMMA - 1.0) * rho * p.e, 2.5, rtol=1e-12)  # P = 2.5 everywhere
    assert np.all(p.v == 0.0)
    d = np.abs(x - 0.5)
    assert np.all(np.max(d[dense], axis=1) < 0.25) and np.all(np.max(d[~dense], axis=1) > 0.25)


def test_hydrostatic_box_is_pysphs_set_up():
    """configs/hydrostatic_box.yaml is PySPH's hydrostatic box: one 50^2
    lattice, the 24^2 sites strictly inside the square dense (a site on a
    face is light, as PySPH counts it), masses rho / N, P = 1, gamma 1.5."""
    cfg = _cfg("hydrostatic_box")
    assert (cfg["masses"], cfg["pressure"], cfg["gamma"]) == ("unequal", 1.0, 1.5)
    p = square_case.setup(cfg, "mpm")
    x, dense, _ = square_case.positions(cfg)
    assert p.x.shape[0] == 2500 and int(dense.sum()) == 24 * 24
    d = np.max(np.abs(x - 0.5), axis=1)
    assert np.all(d[dense] < 0.25) and np.all(d[~dense] >= 0.25 - 1e-12)
    assert np.count_nonzero(np.abs(d - 0.25) < 1e-12) == 4 * 25  # sites on the faces: light
    np.testing.assert_allclose(p.m, np.where(dense, 4.0, 1.0) / 2500, rtol=1e-15)
    rho = np.where(dense, 4.0, 1.0)
    np.testing.assert_allclose(0.5 * rho * p.e, 1.0, rtol=1e-12)  # P = (gamma - 1) rho e = 1
    # psph score finds the dense particles of such a state by mass alone, in any order
    order = np.random.default_rng(3).permutation(2500)
    assert np.array_equal(square_case.dense_by_mass(p.m[order]), dense[order])
    # an outer lattice whose faces fall between sites: the square holds exactly a quarter
    q = square_case.positions(_cfg("hydrostatic_box", "particles.n=1600"))[1]
    assert int(q.sum()) == 400


def test_square_pressure_and_masses_keys():
    """``pressure`` sets P0 of the set-up and of L1(P); equal masses take only
    the two lattices or a glass, unequal ones any lattice."""
    cfg = _cfg("square", "pressure=4.0")
    p = square_case.setup(cfg, "mpm")
    x, dense, _ = square_case.positions(cfg)
    rho = np.where(dense, 4.0, 1.0)
    np.testing.assert_allclose((GAMMA - 1.0) * rho * p.e, 4.0, rtol=1e-12)
    m = square_case.analyse({"x": x, "v": np.zeros_like(x), "P": np.full(len(x), 4.0)},
                            None, cfg, {})
    assert m["l1_p"] == 0.0 and m["escaped_strict"] == 0
    with pytest.raises(config.ConfigError, match="masses: unequal takes any lattice"):
        _cfg("square", "lattice=hexagonal")
    hexa = _cfg("square", "lattice=hexagonal", "masses=unequal")
    assert square_case.setup(hexa, "mpm").x.shape[0] == int(np.prod(lattice_shape(1792,
                                                                                  "hexagonal")))
    with pytest.raises(config.ConfigError, match="masses"):
        _cfg("square", "masses=lattice")
    with pytest.raises(config.ConfigError, match="pressure"):
        _cfg("square", "pressure=0")


@pytest.mark.parametrize("n,n_out", [(1792, 32), (1800, 32), (7168, 64), (112, 8)])
def test_square_count_is_the_nearest_layout(n, n_out):
    assert square_case.outer_side(n) == n_out
    p = square_case.setup(_cfg("square", f"particles.n={n}"), "mpm")
    assert p.x.shape[0] == 7 * n_out**2 // 4


def test_kelvin_helmholtz_setup_is_mcnally():
    cfg = _cfg("kelvin_helmholtz")
    p = kh_case.setup(cfg, "mpm")
    n = p.x.shape[0]
    assert n == 48 * 48
    y = p.x[:, 1]
    rho, U, _ = profile(y)
    np.testing.assert_allclose(p.m, rho / n, rtol=1e-14)  # m = rho(y) V on the lattice
    np.testing.assert_allclose(p.v[:, 0], U, rtol=1e-14)
    np.testing.assert_allclose(p.v[:, 1], 0.01 * np.sin(4 * np.pi * p.x[:, 0]), atol=1e-16)
    np.testing.assert_allclose((GAMMA - 1.0) * rho * p.e, MCNALLY["P0"], rtol=1e-13)
    # The profile: rho 1 / 2 away from the layers, +-0.5 shear, the mean across
    # each layer's centre.
    far = np.abs(np.abs(y - 0.5) - 0.25) > 0.2
    inner = np.abs(y - 0.5) < 0.25
    np.testing.assert_allclose(p.m[far & inner] * n, 2.0, rtol=1e-3)
    np.testing.assert_allclose(p.m[far & ~inner] * n, 1.0, rtol=1e-3)
    np.testing.assert_allclose(p.v[far & inner, 0], -0.5, rtol=1e-3)
    assert p.m.sum() == pytest.approx(1.5, rel=1e-3)
    # The seeded mode is what McNally's amplitude measures (0.01).
    assert mode_amplitude(p.x, p.v, p.m, rho) == pytest.approx(0.01, rel=1e-12)


def test_shared_key_stays_in_each_scenes_run_config_only():
    for name in SCENES:
        assert config.for_scheme(_cfg(name), "mpm")["lattice"] == "square"
    assert "lattice" not in config.for_scheme(config.load(CONFIGS / "settling.yaml"), "mpm")
    assert "lattice" not in config.for_scheme(config.load(CONFIGS / "sod.yaml"), "mpm")
    assert config.load(CONFIGS / "gresho.yaml", ["lattice=hexagonal"])["lattice"] == "hexagonal"


# --- smoke runs through the CLI (one scheme, a few particles, a few steps)

SMOKE = {
    "gresho": (["particles.n=64", "t_end=0.05"], ("l1_vphi", "l1_vphi_core", "max_vr")),
    "square": (["particles.n=112", "t_end=0.05"], ("v_rms", "l1_p", "escaped")),
    "kelvin_helmholtz": (["particles.n=64", "t_end=0.4", "output.statistics_every=2"],
                         ("growth_rate", "growth_rate_linear", "mode_amplitude_final")),
}


@pytest.mark.parametrize("name", SCENES)
def test_smoke_run(cli, tmp_path, name):
    sets, keys = SMOKE[name]
    args = ["run", CONFIGS / f"{name}.yaml", "--scheme", "mpm", "--results", tmp_path,
            "--json", "--quiet", "--set", "output.snapshots=2"]
    for s in sets:
        args += ["--set", s]
    res = cli(*args)
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert s["status"] in ("stable", "inaccurate"), s["status_reason"]
    assert s["n_particles"] > 0 and s["steps"] > 0
    for k in keys:
        assert k in s["metrics"], k
        assert isinstance(s["metrics"][k], (int, float)) and math.isfinite(s["metrics"][k]), k
    if name == "kelvin_helmholtz":
        _check_record(tmp_path / "runs" / name / "mpm" / s["hash"], s)


#: Gresho 32^2 to t = 0.05 (21-22 steps), measured 2026-12-25 at source
#: 55feb3290e: (l1_vphi, max_vr). The vortex is steady, so both start at 0
#: and grow with each scheme's error; a gas at rest scores l1_vphi 0.25. Pinned
#: to 10 % as a regression check of the 2D force passes: a sign flipped in
#: GSPH's 2D dP/dy gave max_vr 0.0193 here.
GRESHO_SHORT = {"mpm": (0.01476, 0.01734), "gsph": (0.009188, 0.005966)}


@pytest.mark.parametrize("scheme", list(GRESHO_SHORT))
def test_gresho_short_run_regression(cli, tmp_path, scheme):
    res = cli("run", CONFIGS / "gresho.yaml", "--scheme", scheme, "--results", tmp_path,
              "--json", "--quiet", "--set", "particles.n=1024", "--set", "t_end=0.05",
              "--set", "output.snapshots=2")
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    m = s["metrics"]
    assert s["status"] == "stable", s["status_reason"]
    assert m["l1_vphi"] < 0.1 * m["l1_vphi_rest"]  # the vortex is all there
    assert s["momentum_error"] < 1e-12 and s["energy_error"] < 1e-6
    l1, vr = GRESHO_SHORT[scheme]
    assert m["l1_vphi"] == pytest.approx(l1, rel=0.10)
    assert m["max_vr"] == pytest.approx(vr, rel=0.10)


def _check_record(d, s):
    """The record hook: M at every 2nd step and the last, in both files."""
    stats = np.genfromtxt(d / "statistics.csv", delimiter=",", names=True)
    assert "mode_amplitude" in stats.dtype.names
    assert np.all(np.isfinite(stats["mode_amplitude"]))  # recorded rows only are written
    rec = np.genfromtxt(d / "mode_amplitude.csv", delimiter=",", names=True)
    steps = rec["step"].astype(int)
    assert steps[0] == 0 and steps[-1] == s["steps"]
    assert np.all(steps[:-1] % 2 == 0)
    assert rec["mode_amplitude"][0] == pytest.approx(0.01, rel=1e-12)
    assert s["metrics"]["mode_amplitude_final"] == pytest.approx(rec["mode_amplitude"][-1])
    assert len(s["metrics"]["mode_amplitude"]) == len(s["metrics"]["mode_amplitude_t"])


HOOKS = ("NAME", "DESCRIPTION", "KEYS", "REQUIRED", "RANGES", "validate", "setup", "exact",
         "analyse", "quality", "check_step", "settled", "ANALYSE_PARTIAL", "summary_fields",
         "record", "RECORD_FILE")


@pytest.mark.parametrize("name", list(CASES))
def test_every_case_states_every_hook(name):
    """The runner reads each hook by name (no getattr defaults): all present."""
    missing = [h for h in HOOKS if not hasattr(CASES[name], h)]
    assert not missing, missing


# --- Sedov (item 4)

def test_sedov_setup_deposits_the_energy_at_the_centre():
    from psph_bench.cases import sedov as sedov_case

    cfg = _cfg("sedov")
    p = sedov_case.setup(cfg, "mpm")
    n = p.x.shape[0]
    assert n == 64 * 64 and np.ptp(p.m) == 0.0 and p.m.sum() == pytest.approx(1.0, rel=1e-14)
    assert np.all(p.v == 0.0) and np.all(np.abs(p.x) < 0.5)
    cold = sedov_case.P_COLD / ((GAMMA - 1.0) * 1.0)
    hot = p.e > 2 * cold
    # E = sum m (e - e_cold), in the particles within two spacings of the centre.
    assert np.sum(p.m * (p.e - cold)) == pytest.approx(1.0, rel=1e-12)
    assert np.all(np.hypot(*p.x[hot].T) < 2.0 / 64) and hot.sum() >= 4
    # The four particles nearest the (cell-corner) centre get equal shares.
    r = np.hypot(*p.x.T)
    near = np.argsort(r)[:4]
    assert np.ptp(p.e[near]) <= 1e-12 * p.e[near].max()
    e2 = sedov_case.setup(_cfg("sedov", "energy=2.0"), "mpm").e
    np.testing.assert_allclose(e2 - cold, 2.0 * (p.e - cold), rtol=1e-12)


def test_sedov_refuses_a_blast_that_reaches_the_box():
    from psph_bench.cases import sedov as sedov_case
    from psph_bench.errors import Infeasible

    with pytest.raises(Infeasible, match="box edge"):
        sedov_case.setup(_cfg("sedov", "t_end=0.3"), "mpm")


def test_sedov_refuses_a_blast_still_in_its_deposit():
    """r_s below two deposit supports (four spacings) is infeasible: at 64^2, 4
    dx = 0.0625, and r_s = 1.1538 (E t^2)^(1/4) is 0.0546 at E = 5e-4 (the
    preset's t = 0.1), 0.0718 at E = 1.5e-3."""
    from psph_bench.cases import sedov as sedov_case
    from psph_bench.errors import Infeasible

    with pytest.raises(Infeasible, match="has not left the particles"):
        sedov_case.setup(_cfg("sedov", "energy=5e-4"), "mpm")
    sedov_case.setup(_cfg("sedov", "energy=1.5e-3"), "mpm")


def test_sedov_smoke(cli, tmp_path):
    res = cli("run", CONFIGS / "sedov.yaml", "--scheme", "mpm", "--results", tmp_path, "--json",
              "--quiet", "--set", "particles.n=1024", "--set", "t_end=0.02")
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert s["status"] in ("stable", "inaccurate"), s["status_reason"]
    for k in ("shock_radius", "shock_radius_exact", "peak_rho_ratio", "l1_rho"):
        assert math.isfinite(s["metrics"][k]), k
