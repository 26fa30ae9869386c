"""Configuration layering and bad input: exit 2, one message, nothing left behind."""

from __future__ import annotations

import json

import pytest

from psph_bench import config
from psph_bench.config import ConfigError
from tests.conftest import CONFIGS


def test_layering_defaults_case_set():
    cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=100", "mpm.alpha=0.5"])
    assert cfg["particles"]["n"] == 100
    assert cfg["mpm"]["alpha"] == 0.5 and isinstance(cfg["mpm"]["alpha"], float)
    assert cfg["gamma"] == 1.46 and cfg["t_end"] == 0.15
    assert cfg["_name"] == "sod"


def test_presets_times():
    assert config.load(CONFIGS / "blast.yaml")["t_end"] == 0.0075
    assert config.load(CONFIGS / "blast_toro.yaml")["t_end"] == 0.012
    assert config.load(CONFIGS / "blast_paper_time.yaml")["t_end"] == 0.00075
    s = config.load(CONFIGS / "settling.yaml")
    assert s["particles"]["n"] == 980 and s["box"] == [1.0, 0.6]


def test_every_default_has_a_comment():
    for line in config.DEFAULTS_PATH.read_text().splitlines():
        s = line.strip()
        if s and not s.startswith("#") and not s.endswith(":"):
            assert "#" in s, f"default without a comment: {line!r}"


BAD = [
    ("case: riemann\nleft: {rho: 1.0, u: 0.0, p: 1.0\n", None, "YAML syntax error at line"),
    ("case: riemann\ngamam: 1.4\n", "gamam", "did you mean 'gamma'"),
    ("case: riemann\ntime: {cfll: 0.3}\n", "time.cfll", "did you mean 'time.cfl'"),
    ("case: riemann\ngamma: fast\n", "gamma", "must be a number"),
    ("case: riemann\nleft: {rho: -1.0, u: 0.0, p: 1.0}\n", "left.rho", "must be > 0"),
    ("case: riemann\nright: {rho: 1.0, u: 0.0, p: 0.0}\n", "right.p", "must be > 0"),
    ("case: riemann\ngamma: 1.0\n", "gamma", "must be > 1"),
    ("case: riemann\nt_end: 0\n", "t_end", "must be > 0"),
    ("case: riemann\ndomain: [0.5, -0.5]\n", "domain", "inverted"),
    ("case: riemann\nx0: 0.7\n", "x0", "outside the domain"),
    ("case: riemann\nparticles: {n: 1}\n", "particles.n", "at least 2 particles"),
    ("case: riemann\nschemes: [sph]\n", "schemes", "unknown scheme 'sph'"),
    ("case: vortex\n", "case", "unknown case 'vortex'"),
    ("case: riemann\nbox: [1, 1]\n", "box", "does not apply to case 'riemann'"),
    ("case: settling\ndimension: 2\nbox: [1.0, -0.6]\n", "box", "must be > 0"),
    ("case: riemann\ngsph: {riemann: roe}\n", "gsph.riemann", "must be one of"),
    ("case: riemann\nmpm: {alpha_u: -0.1}\n", "mpm.alpha_u", "must be >= 0"),
    ("case: riemann\npsph: {alpha_u: -1.0}\n", "psph.alpha_u", "must be >= 0"),
]


@pytest.mark.parametrize("text,key,phrase", BAD)
def test_bad_config_raises_with_key(write_yaml, text, key, phrase):
    path = write_yaml(text)
    with pytest.raises(ConfigError) as err:
        config.load(path)
    assert phrase in str(err.value)
    assert str(path) in str(err.value)
    if key:
        assert err.value.key == key


@pytest.mark.parametrize("text,key,phrase", BAD)
def test_bad_config_cli_exit2_nothing_written(cli, write_yaml, tmp_path, text, key, phrase):
    path = write_yaml(text)
    res = cli("run", path, "--results", tmp_path / "res")
    assert res.exit_code == 2, res.output
    assert phrase in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "res" / "runs").exists()


def test_bad_set_override(cli, tmp_path):
    res = cli("run", CONFIGS / "sod.yaml", "--set", "particles.m=3", "--results", tmp_path)
    assert res.exit_code == 2 and "particles.m" in res.output and "unknown key" in res.output
    res = cli("run", CONFIGS / "sod.yaml", "--set", "noequals", "--results", tmp_path)
    assert res.exit_code == 2 and "KEY=VALUE" in res.output


def test_missing_config_file(cli, tmp_path):
    res = cli("run", tmp_path / "nope.yaml", "--results", tmp_path)
    assert res.exit_code == 2 and "not found" in res.output


def test_unknown_scheme_option(cli, tmp_path):
    res = cli("run", CONFIGS / "sod.yaml", "--scheme", "sph", "--results", tmp_path / "r")
    assert res.exit_code == 2 and "unknown scheme 'sph'" in res.output
    assert not (tmp_path / "r" / "runs").exists()


def test_unwritable_results_dir(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    res = cli("run", CONFIGS / "sod.yaml", "--results", blocker / "sub")
    assert res.exit_code == 2 and "not writable" in res.output


def test_results_dir_the_filesystem_refuses(cli, tmp_path, monkeypatch):
    """A root whose mode bits allow writing (as they do for root anywhere) but
    whose filesystem refuses (/proc, a read-only mount): exit 2 before any run,
    one message naming --results and the OS's reason, nothing written."""
    import errno
    import tempfile

    def refuse(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkdtemp", refuse)
    res = cli("run", CONFIGS / "sod.yaml", "--results", tmp_path / "r")
    assert res.exit_code == 2, res.output
    assert "--results" in res.output and "not writable" in res.output
    assert "(Read-only file system)" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "r").exists()


def test_neighbour_count_must_stay_below_the_particle_count(cli, tmp_path):
    """neighbours >= particles.n would hold every particle in one support (1e9
    once asked a 2048^3 search grid and died of a MemoryError): exit 2."""
    res = cli("run", CONFIGS / "gresho.yaml", "--scheme", "mpm", "--set", "neighbours.mpm=1e9",
              "--results", tmp_path / "r")
    assert res.exit_code == 2, res.output
    assert "neighbours.mpm" in res.output and "below particles.n = 1024" in res.output
    assert not (tmp_path / "r").exists()


def test_exact_json(cli):
    res = cli("exact", CONFIGS / "sod.yaml", "--json", "--points", "5")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert abs(out["p_star"] - 0.300765) < 1e-5 and abs(out["u_star"] - 0.905878) < 1e-5
    kinds = [w["kind"] for w in out["waves"]]
    assert kinds == ["rarefaction", "contact", "shock"]
    assert len(out["x"]) == 5 and len(out["rho"]) == 5


def test_exact_plot_whole_or_nothing(cli, tmp_path):
    out = tmp_path / "sod_exact.png"
    res = cli("exact", CONFIGS / "sod.yaml", "--plot", out)
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["sod_exact.png"]  # no temporary left
    for bad, words in ((tmp_path / "x.gif", "must end in"),
                       (tmp_path / "missing" / "x.png", "does not exist")):
        res = cli("exact", CONFIGS / "sod.yaml", "--plot", bad)
        assert res.exit_code == 2 and "--plot" in res.output and words in res.output
        assert "Traceback" not in res.output
    assert [p.name for p in tmp_path.iterdir()] == ["sod_exact.png"]


def test_exact_rejects_settling(cli):
    res = cli("exact", CONFIGS / "settling.yaml")
    assert res.exit_code == 2 and "riemann" in res.output


def test_list(cli):
    res = cli("list")
    assert res.exit_code == 0
    for word in ("mpm", "gsph", "psph", "riemann", "settling", "configs/sod.yaml"):
        assert word in res.output


def test_run_hash_changes_with_config():
    a = config.for_scheme(config.load(CONFIGS / "sod.yaml"), "mpm")
    b = config.for_scheme(config.load(CONFIGS / "sod.yaml", ["mpm.alpha=0.5"]), "mpm")
    c = config.for_scheme(config.load(CONFIGS / "sod.yaml", ["gsph.order=1"]), "mpm")
    assert config.run_hash(a, "v") != config.run_hash(b, "v")
    assert config.run_hash(a, "v") == config.run_hash(c, "v")  # other schemes' keys
    assert config.run_hash(a, "v") != config.run_hash(a, "w")


def test_exponent_numbers_without_a_dot(write_yaml):
    """YAML 1.1 reads 1e-4 as a string; the configs read it as the number users mean."""
    path = write_yaml("case: riemann\nleft: {rho: 1, u: 0, p: 1}\nright: {rho: 0.125, u: 0, p: 0.1}\n"
                      "time: {dt: 1e-4}\n")
    assert config.load(path)["time"]["dt"] == 1e-4
    cfg = config.load(CONFIGS / "sod.yaml", ["density.tol=1e-7", "mpm.alpha=2"])
    assert cfg["density"]["tol"] == 1e-7 and isinstance(cfg["mpm"]["alpha"], float)
    assert config.read_yaml("1e5") == 1e5 and config.read_yaml("12") == 12
    assert config.read_yaml("e5") == "e5"


def test_neighbour_count_is_checked_for_the_schemes_that_run():
    """psph run --scheme psph on settling at 150 particles: MPM's and GSPH's
    counts (180, 165) hold every particle, but neither runs, so only a load
    for all the listed schemes refuses them."""
    path = config.CONFIG_DIR / "settling.yaml"
    cfg = config.load(path, ["particles.n=150"], schemes=["psph"])
    assert cfg["particles"]["n"] == 150
    with pytest.raises(ConfigError, match=r"neighbours\.mpm.*below particles\.n = 150"):
        config.load(path, ["particles.n=150"])
    with pytest.raises(ConfigError, match=r"neighbours\.gsph.*got 165"):
        config.load(path, ["particles.n=150"], schemes=["psph", "gsph"])
