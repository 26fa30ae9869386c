"""Glass initial conditions of the periodic scenes (``lattice: glass``, cases/glass.py).

One glass of 256 particles is settled for the module (a few seconds) in a
temporary results root; the tests read it, reuse it and break its writing.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from psph_bench import config, io
from psph_bench.analysis.order import order_parameter
from psph_bench.cases import glass
from psph_bench.cases import gresho as gresho_case
from psph_bench.cases import sedov as sedov_case
from psph_bench.cases import square as square_case
from psph_bench.cases.scene_box import lattice_shape
from psph_bench.lattice import square_lattice
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Simulation
from tests.conftest import CONFIGS

N = 256
#: The density scatter a 256-particle glass must stay below at the scenes'
#: 40 neighbours (measured 1.4e-3; a random start has 0.4, 64^2 glass 1e-3).
SCATTER_BOUND = 4e-3
#: Its order parameter must stay above this: a hexagonal crystal scores 0, a
#: square lattice 15 %, the random start 31 %; the settled glass 14.8 %.
ORDER_MIN = 8.0


def _scene(name: str, root: Path | None, *sets: str) -> dict:
    """A scene configuration as the runner hands it to ``setup`` (glass context included)."""
    cfg = config.load(CONFIGS / f"{name}.yaml", ["lattice=glass", *sets])
    if root is not None:
        cfg["_glass"] = {"root": str(root), "base": config.defaults()}
    return cfg


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """The module's glass: (root, scene cfg, positions, info) of its first make."""
    root = tmp_path_factory.mktemp("glass-root")
    cfg = _scene("gresho", root, f"particles.n={N}")
    x, info = glass.unit_glass(cfg, N)
    return root, cfg, x, info


def test_glass_is_made_once_and_reused(made, monkeypatch):
    root, cfg, x, info = made
    assert not info["reused"] and info["n"] == N
    files = sorted((root / "glass").iterdir())
    assert [f.name for f in files] == [f"{info['key']}.hdf5"]  # no temporary file left

    def no_settle(gcfg):
        raise AssertionError("the cached glass was settled again")

    monkeypatch.setattr(glass, "make_glass", no_settle)
    x2, info2 = glass.unit_glass(cfg, N)
    assert info2["reused"] and info2["key"] == info["key"]
    np.testing.assert_array_equal(x2, x)  # bit for bit what the first make returned
    # The scene set-up reads the same cached glass (in cell order).
    p = gresho_case.setup(cfg, "mpm")
    np.testing.assert_array_equal(p.x, x[p.ids])
    # Another scene and another scheme at the same n share it.
    kh = _scene("kelvin_helmholtz", root, f"particles.n={N}", "mpm.switch=cullen_dehnen")
    assert glass.glass_path(kh, N) == glass.glass_path(cfg, N)


def test_key_follows_what_decides_the_glass(made):
    root, cfg, _, _ = made
    base = glass.glass_path(cfg, N)
    for change in ("glass.seed=2", "glass.neighbours=30", "glass.damping_time=0.2",
                   "glass.scheme=gsph", "glass.t_max=2.0", "kernel=cubic_spline"):
        assert glass.glass_path(_scene("gresho", root, f"particles.n={N}", change), N) != base, \
            change
    assert glass.glass_path(cfg, N + 1) != base
    # A scene's own numbers (its t_end, gamma, its MPM variant) do not re-key it.
    same = _scene("gresho", root, f"particles.n={N}", "t_end=0.3", "gamma=1.4",
                  "mpm.alpha=0.5", "run.threads=1")
    assert glass.glass_path(same, N) == base


def test_glass_density_scatter_is_small_and_unordered(made):
    _, cfg, x, info = made
    assert info["density_scatter"] < SCATTER_BOUND
    assert order_parameter(x, (1.0, 1.0)) == pytest.approx(info["order_parameter"])
    assert ORDER_MIN < info["order_parameter"] < info["order_parameter_raw"]
    # The scene's own density estimate on it (Gresho's MPM at 40 neighbours).
    sim = Simulation(config.for_scheme(cfg, "mpm"), SCHEMES["mpm"],
                     gresho_case.setup(cfg, "mpm"))
    assert np.std(sim.rho) / np.mean(sim.rho) < SCATTER_BOUND
    assert np.mean(sim.rho) == pytest.approx(1.0, rel=2e-3)


def test_interrupted_write_leaves_no_cached_file(tmp_path, monkeypatch):
    # 64 particles: the scene's 40 neighbours must stay below particles.n
    cfg = _scene("gresho", tmp_path, "particles.n=64", "glass.t_max=0.05")
    path = glass.glass_path(cfg, 64)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(io.snapshots, "_write_particle_group", interrupted)
    with pytest.raises(KeyboardInterrupt):
        glass.unit_glass(cfg, 64)
    assert not path.exists()
    assert list(path.parent.iterdir()) == []  # the temporary file is gone too
    monkeypatch.undo()
    _, info = glass.unit_glass(cfg, 64)
    assert path.is_file() and not info["reused"]
    assert glass.unit_glass(cfg, 64)[1]["reused"]


def test_json_reports_the_glass_count(cli, tmp_path):
    """n = 250 is no square: a lattice uses 256 sites, the glass exactly 250."""
    assert lattice_shape(250, "square") == (16, 16)
    args = ["run", CONFIGS / "gresho.yaml", "--scheme", "mpm", "--results", tmp_path, "--json",
            "--quiet", "--set", "lattice=glass", "--set", "particles.n=250",
            "--set", "glass.t_max=0.3", "--set", "t_end=0.01", "--set", "output.snapshots=2"]
    res = cli(*args)
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert s["n_particles"] == 250
    g = s["metrics"]["glass"]
    assert s["metrics"]["lattice"] == "glass" and g["n"] == 250
    assert Path(g["file"]).parent == tmp_path / "glass" and Path(g["file"]).is_file()
    assert io.read_snapshot(Path(s["run_dir"]) / s["snapshots"][0])["x"].shape == (250, 2)


def test_glass_neighbours_checked_only_on_a_glass():
    """glass.neighbours is held below the glass's count only where a glass is made."""
    config.load(CONFIGS / "gresho.yaml", ["glass.neighbours=1e9"])  # a lattice: not read
    with pytest.raises(config.ConfigError) as err:
        config.load(CONFIGS / "gresho.yaml", ["lattice=glass", "particles.n=64",
                                              "glass.neighbours=64"])
    assert err.value.key == "glass.neighbours"
    config.load(CONFIGS / "gresho.yaml", ["lattice=glass", "particles.n=64",
                                          "glass.neighbours=63"])


def test_lattice_shape_refuses_the_glass():
    """A glass is no lattice: asking one of its shape is an error, not a hexagon
    (Taylor-Green's start once took that hexagon and called it a glass)."""
    with pytest.raises(ValueError, match="glass"):
        lattice_shape(256, "glass")


def test_taylor_green_starts_on_the_glass(made):
    """lattice: glass gives Taylor-Green the glass itself, with its record in the metrics."""
    from psph_bench.cases import taylor_green as tg_case

    root, _, x, info = made
    cfg = _scene("taylor_green", root, f"particles.n={N}")
    xs, ids = tg_case.positions(cfg)
    np.testing.assert_array_equal(xs, x[ids])
    p = tg_case.setup(cfg, "mpm")
    assert p.x.shape == (N, 2) and p.info["lattice"] == "glass"
    lat = config.load(CONFIGS / "taylor_green.yaml", [f"particles.n={N}"])
    np.testing.assert_array_equal(tg_case.positions(lat)[0],
                                  square_lattice(16, 16)[tg_case.positions(lat)[1]])


def test_square_glass_layout(made):
    """One glass scaled into the square (density 4) and its part outside (density 1)."""
    root, _, x, _ = made
    n = int(round(1.75 * N))
    cfg = _scene("square", root, f"particles.n={n}")
    assert square_case.glass_count(n) == N
    p = square_case.setup(cfg, "mpm")
    _, dense, _ = square_case.positions(cfg)
    inside = np.all(np.abs(p.x - 0.5) < 0.25, axis=1)
    np.testing.assert_array_equal(dense, inside)
    assert dense.sum() == N  # the whole glass in the square
    outside = np.any(np.abs(x - 0.5) > 0.25, axis=1)
    assert (~dense).sum() == outside.sum()
    assert np.all(p.m == 1.0 / N)  # equal masses: density ratio 4 by number density
    assert p.m[dense].sum() == pytest.approx(4 * 0.25)


def test_sedov_lattice_unchanged_and_glass_shifted(made):
    root, _, x, _ = made
    cfg = config.load(CONFIGS / "sedov.yaml", ["particles.n=1024"])
    xs, ids, dx = sedov_case.positions(cfg)
    nx, ny = lattice_shape(1024, "square")
    np.testing.assert_array_equal(xs, square_lattice(nx, ny, (-0.5, -0.5), (0.5, 0.5))[ids])
    assert dx == 1.0 / 32
    g = _scene("sedov", root, f"particles.n={N}")
    xg, ids, _ = sedov_case.positions(g)
    np.testing.assert_array_equal(xg, x[ids] - 0.5)
