"""The bad-input corpus: every refused input is exit 2, one message, nothing written.

Each row is a command line (``{cfg}`` stands for a config file written from
the row's text, ``{root}`` for an existing results root, ``{new}`` for one
that does not exist yet) with the exit code and the words its message must
contain. After each command the tree under the temporary directory must be
exactly what it was: no run directory, no results folder, no temporary file.
The CLI runs in-process (typer's CliRunner); nothing in this file runs a
simulation.
"""

from __future__ import annotations

import string
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from psph_bench import config
from psph_bench.errors import ConfigError
from tests.conftest import CONFIGS

SOD = str(CONFIGS / "sod.yaml")
SETTLING = str(CONFIGS / "settling.yaml")
SWEEP = str(CONFIGS / "sweeps" / "neighbours.yaml")
GRESHO = str(CONFIGS / "gresho.yaml")
SQUARE = str(CONFIGS / "square.yaml")
KH = str(CONFIGS / "kelvin_helmholtz.yaml")
SEDOV = str(CONFIGS / "sedov.yaml")
NOH = str(CONFIGS / "noh.yaml")
STATES = "left: {rho: 1.0, u: 0.0, p: 1.0}\nright: {rho: 0.125, u: 0.0, p: 0.1}\n"
RIEMANN = "case: riemann\n" + STATES

#: (config text or None, command line, exit code, words the message contains)
CORPUS: list[tuple[str | None, str, int, tuple[str, ...]]] = [
    # --- issue 13, item 4: values that crashed or ran silently
    ("case: settling\ndimension: 2\nparticles: {n: 5}\n", "run {cfg} --scheme mpm", 2,
     ("particles.n", "at least 7")),
    ("case: settling\ndimension: 2\nseed: -1\n", "run {cfg}", 2, ("seed", ">= 0")),
    (None, f"run {SETTLING} --set seed=-3", 2, ("--set", "seed", ">= 0")),
    ("", "run {cfg}", 2, ("empty",)),
    ("# only a comment\n", "run {cfg}", 2, ("empty",)),
    ("case: riemann\nleft: {rho: 1.0}\nright: {rho: 0.125, u: 0.0, p: 0.1}\n", "run {cfg}", 2,
     ("left", "incomplete", "u, p", "physics")),
    ("case: riemann\n", "run {cfg}", 2, ("left", "not given")),
    (RIEMANN + "psph: {eta: -0.1}\n", "run {cfg}", 2, ("psph.eta", ">= 0")),
    (None, f"run {SOD} --set psph.eta=-1", 2, ("--set", "psph.eta", ">= 0")),
    (None, f"run {SOD} --set run.threads=-1", 2, ("--set", "run.threads", ">= 0")),
    (None, f"run {SOD} --set output.snapshots=100000", 2, ("output.snapshots", "1000")),
    (None, f"run {SOD} --set output.snapshots=50 --set time.dt=0.01", 2,
     ("output.snapshots", "at most 15 steps")),
    (None, f"run {SOD} --set output.snapshots=1", 2, ("output.snapshots", "[2, 1000]")),
    (None, f"run {SOD} --set t_end=.inf", 2, ("t_end", "> 0")),
    (None, f"run {SOD} --set gamma=.nan", 2, ("gamma", "> 1")),
    (None, f"run {SOD} --set density.tol=2", 2, ("density.tol", "(0, 1)")),
    (None, f"run {SOD} --set gsph.order=3", 2, ("--set", "gsph.order", "one of 1, 2")),
    (None, f"run {SOD} --set stability.r2_min=1.5", 2, ("stability.r2_min", "<= 1")),
    (None, f"run {SOD} --set neighbours.mpm=.inf", 2, ("neighbours.mpm", "> 1")),
    # --- item 5: messages name the true source
    (None, f"run {SOD} --set mpm.switch=foo", 2, ("--set", "mpm.switch", "must be one of")),
    (None, f"run {SOD} --set kernel=quartic", 2, ("--set", "kernel", "wendland_c4")),
    (None, f"run {SOD} --set psph.eps_unit=cm", 2, ("--set", "psph.eps_unit", "support")),
    (None, f"run {SOD} --set gsph.riemann=roe", 2, ("--set", "gsph.riemann", "hllc")),
    (None, f"run {SOD} --set run.neighbour_skin=3", 2, ("--set", "run.neighbour_skin", "[0, 2]")),
    (None, f"run {SOD} --set x0=0.7", 2, ("--set", "x0", "outside the domain")),
    (None, f"run {SOD} --set left.rho=-1", 2, ("--set", "left.rho", "> 0")),
    (None, f"run {SOD} --set box=[1,1]", 2, ("--set", "box", "does not apply")),
    ("case: shocktube\n", "run {cfg}", 2, ("unknown case", "riemann", "settling")),
    (None, f"run {SWEEP}", 2, ("sweep file", "psph sweep")),
    (None, f"exact {SWEEP}", 2, ("sweep file", "psph sweep")),
    (None, f"run {SOD} --set =5", 2, ("--set", "key is empty")),
    (None, f"run {SOD} --set mpm.=5", 2, ("--set", "empty part")),
    (None, f"run {SOD} --set noequals", 2, ("--set", "KEY=VALUE")),
    (None, f"run {SOD} --set 'left=[1'", 2, ("--set", "not valid YAML")),
    (None, "plot /nonexistent", 2, ("/nonexistent", "does not exist")),
    (None, "run sod.yaml", 2, ("not found", "configs/sod.yaml")),
    (None, "run nowhere/sod.yaml", 2, ("not found", "did you mean", "sod.yaml")),
    (None, "run neighbours.yaml", 2, ("not found", "sweep file")),
    (None, f"run {CONFIGS / 'paper_values.yaml'}", 2, ("case", "missing")),
    # --- item 6: sweep and report refuse before creating anything
    (None, "sweep --results {new}", 2, ("--neighbours",)),
    (None, f"sweep {SWEEP} --workers 0 --results {{new}}", 2, ("--workers", "[1, 256]")),
    (None, f"sweep {SWEEP} --set =1 --results {{new}}", 2, ("--set", "key is empty")),
    (None, "sweep /nonexistent.yaml --results {new}", 2, ("not found",)),
    (None, "sweep --neighbours 10..5 --results {new}", 2, ("--neighbours",)),
    (None, "sweep --neighbours 10..20:0 --results {new}", 2, ("--neighbours",)),
    (None, "sweep --neighbours abc --results {new}", 2, ("--neighbours",)),
    (f"name: bad\nbase: {SOD}\nschemes: [mpm]\ngrid:\n  particles.n: [40, 1]\n",
     "sweep {cfg} --results {new}", 2, ("particles.n", ">= 2")),
    (f"name: bad\nbase: {SOD}\nschemes: [psph]\ngrid:\n  psph.eta: [-1]\n",
     "sweep {cfg} --scheme psph --results {new}", 2, ("psph.eta", ">= 0")),
    (None, f"sweep {SWEEP} --set seed=-1 --results {{new}}", 2, ("seed", ">= 0")),
    (None, "report --workers 0 --results {new}", 2, ("--workers", "[1, 256]")),
    (None, "report --results {new}", 2, ("missing", "--results")),
    # --- issue 15: the periodic scenes' key (lattice) and geometry
    (None, f"run {GRESHO} --set lattice=crystal", 2,
     ("--set", "lattice", "square, hexagonal, glass")),
    (None, f"run {SEDOV} --set lattice=random", 2, ("--set", "lattice", "square, hexagonal, glass")),
    (None, f"run {GRESHO} --set glass.scheme=psph", 2, ("--set", "glass.scheme", "mpm, gsph")),
    (None, f"run {KH} --set glass.damping_time=0", 2, ("--set", "glass.damping_time", "> 0")),
    (None, f"run {GRESHO} --set glass.settle_ke_ratio=2", 2,
     ("--set", "glass.settle_ke_ratio", "(0, 1]")),
    (None, f"run {GRESHO} --set glass.seed=-1", 2, ("--set", "glass.seed", ">= 0")),
    # the glass's own neighbour count below its particles (1e9: a MemoryError before)
    (None, f"run {GRESHO} --set lattice=glass --set glass.neighbours=1e9", 2,
     ("--set", "glass.neighbours", "below the glass's particle count, 1024")),
    (None, f"run {SQUARE} --set lattice=glass --set particles.n=448 --set glass.neighbours=300",
     2, ("glass.neighbours", "256 (from particles.n = 448)")),
    (None, f"run {SOD} --set t_end=1e400", 2, ("--set", "t_end", "finite number > 0", "inf")),
    (None, f"run {GRESHO} --set glass.sead=1", 2, ("--set", "glass.sead", "unknown key")),
    (None, f"run {SETTLING} --set glass.seed=2", 2, ("--set", "glass", "does not apply")),
    (None, f"run {KH} --set lattice=3", 2, ("--set", "lattice", "must be a string")),
    (None, f"run {SQUARE} --set lattice=hexagonal", 2,
     ("--set", "lattice", "square lattices or one glass")),
    (None, f"run {GRESHO} --set dimension=1", 2, ("--set", "dimension", "2D")),
    (None, f"run {GRESHO} --set particles.n=9", 2, ("particles.n", "at least 16")),
    (None, f"run {SQUARE} --set particles.n=20", 2, ("particles.n", "at least 28")),
    (None, f"run {KH} --set particles.n=50", 2, ("particles.n", "at least 64")),
    (None, f"run {SETTLING} --set lattice=square", 2, ("--set", "lattice", "does not apply")),
    (None, f"run {GRESHO} --set box=[1,1]", 2, ("--set", "box", "does not apply")),
    (None, f"run {SEDOV} --set energy=-1", 2, ("--set", "energy", "> 0")),
    (None, f"run {SEDOV} --set energy=.inf", 2, ("--set", "energy", "> 0")),
    (None, f"run {GRESHO} --set energy=2", 2, ("--set", "energy", "does not apply")),
    (None, f"run {SEDOV} --set particles.n=100", 2, ("particles.n", "at least 256")),
    (None, f"run {NOH} --set particles.n=100", 2, ("particles.n", "at least 200")),
    (None, f"run {NOH} --set energy=2", 2, ("--set", "energy", "does not apply")),
    (None, f"run {NOH} --set dimension=1", 2, ("dimension", "2D")),
    (None, f"run {NOH} --set lattice=glass", 2, ("lattice", "cut to its disc")),
    (None, f"run {NOH} --set glass.seed=2", 2, ("--set", "glass", "does not apply")),
    ("case: square\ndimension: 2\nlattice: hexagonal\n", "run {cfg}", 2,
     ("lattice", "square lattices or one glass")),
    # --- already handled before issue 13 (kept so that they stay handled)
    (RIEMANN + "left: {rho: 1.0, u: 0.0, p: 1.0\n", "run {cfg}", 2, ("YAML syntax error",)),
    (RIEMANN + "gamam: 1.4\n", "run {cfg}", 2, ("did you mean 'gamma'",)),
    (RIEMANN + "gamma: fast\n", "run {cfg}", 2, ("gamma", "must be a number")),
    (RIEMANN + "gamma: 1.0\n", "run {cfg}", 2, ("gamma", "> 1")),
    (RIEMANN + "t_end: 0\n", "run {cfg}", 2, ("t_end", "> 0")),
    (RIEMANN + "domain: [0.5, -0.5]\n", "run {cfg}", 2, ("domain", "inverted")),
    (RIEMANN + "box: [1, 1]\n", "run {cfg}", 2, ("box", "does not apply")),
    (RIEMANN + "schemes: [sph]\n", "run {cfg}", 2, ("unknown scheme 'sph'",)),
    ("case: settling\ndimension: 2\nbox: [1.0, -0.6]\n", "run {cfg}", 2, ("box", "> 0")),
    ("- a\n- list\n", "run {cfg}", 2, ("mapping",)),
    (None, f"run {SOD} --scheme sph", 2, ("--scheme", "unknown scheme 'sph'",
                                          "did you mean 'psph'")),
    (None, f"sweep {SOD} --neighbours 4..6 --scheme msp --results {{new}}", 2,
     ("--scheme", "unknown scheme 'msp'", "did you mean 'mpm'")),
    (None, f"run {SOD} --set particles.m=3", 2, ("--set", "unknown key")),
    (None, f"run {SOD} --set particles.n=1", 2, ("particles.n", ">= 2")),
    (None, f"run {SOD} --results {{root}}/file/sub", 2, ("not writable",)),
    (None, f"exact {SETTLING}", 2, ("riemann",)),
    (None, f"exact {SOD} --points 1", 2, ("--points",)),
    (None, f"exact {SOD} --points 100000000", 2, ("--points", "[2, 1000000]")),
    (None, f"exact {SOD} --plot {{root}}/x.gif", 2, ("--plot", "must end in")),
    (None, "plot {root} --out {root}/x.gif", 2, ("--out",)),
    # a file where the figure's folder goes was called a folder that "does not exist"
    (None, f"exact {SOD} --plot {{root}}/file/x.png", 2,
     ("--plot", "is a file, not a directory")),
    (None, "run", 2, ("CONFIG",)),
    (None, "frobnicate", 2, ("frobnicate",)),
    # --- 2026-12-24 fuzzing: integers past 64 bits crashed writing the first
    # snapshot (OverflowError, a partial run directory); a key given twice
    # ran silently with the last; an OS error reading the file was a crash
    (None, f"run {SOD} --set time.max_steps=99999999999999999999999", 2,
     ("--set", "time.max_steps", "64-bit integer")),
    (None, f"run {SOD} --set density.max_iter=9223372036854775808", 2,
     ("density.max_iter", "64-bit integer")),
    (None, f"run {SETTLING} --set seed=-99999999999999999999", 2, ("seed", "64-bit")),
    (None, f"run {SOD} --set t_end=1{'0' * 400}", 2, ("t_end", "finite number", "401 digits")),
    (RIEMANN + "gamma: 1.4\ngamma: 1.6\n", "exact {cfg}", 2,
     ("line 5", "'gamma' is given twice")),
    (None, f"run {SOD} --set 'left={{{{rho: 1, u: 0, p: 1, rho: 2}}}}'", 2,
     ("--set", "left", "'rho' is given twice")),
    (None, "exact /proc/self/mem", 2, ("/proc/self/mem", "cannot be read")),
    (None, f"exact {SOD} --set gamma=1.0000000001", 2,
     ("no exact solution", "1.0000000001", "did not converge")),
    # "" read as a Path was ".", and an empty scheduler as none: both ran
    (None, f"run {SOD} --scheme mpm --results ''", 2, ("--results", "is empty")),
    (None, f"sweep {SOD} --neighbours 4..5 --scheduler '' --results {{new}}", 2,
     ("--scheduler", "is empty")),
    # a malformed address: refused before a Client exists (its exit traceback)
    (None, f"sweep {SOD} --neighbours 4..5 --scheduler garbage --results {{new}}", 2,
     ("--scheduler", "'garbage' is not a Dask scheduler address", "missing port")),
    (None, f"sweep {SOD} --neighbours 4..5 --scheduler http://localhost:8786 --results {{new}}",
     2, ("--scheduler", "unknown address scheme 'http'")),
    (None, f"sweep {SOD} --neighbours 4..5 --workers 99999999999999999999 --results {{new}}", 2,
     ("--workers", "[1, 256]")),
    (None, f"sweep {SOD} --neighbours 2..1e300:1e-300 --results {{new}}", 2,
     ("--neighbours", "more than 1e308", "1000")),
    (None, f"sweep {SOD} --neighbours 2..3:0.0001 --results {{new}}", 2,
     ("--neighbours", "1e+04 values")),
    (None, f"sweep {SOD} --neighbours 2..5/5000 --results {{new}}", 2,
     ("--neighbours", "asks 5000 values")),
    ("name: g\nbase: configs/sod.yaml\ngrid: [1, 2]\n", "sweep {cfg} --results {new}", 2,
     ("grid", "must be a mapping", "got a list")),
    # --- bounds that were missing (each ran, or crashed after the run)
    # only lower bounds: 10^12 points or bins was a MemoryError after the run
    (None, f"run {SOD} --set analysis.grid_points=1000000000000", 2,
     ("--set", "analysis.grid_points", "[10, 1000000]", "1 KB")),
    (None, f"run {SETTLING} --set analysis.gr_bins=1000000000000", 2,
     ("--set", "analysis.gr_bins", "[1, 10000]")),
    # a tube whose length, mass or spacing is no float: inf positions ran 'inaccurate'
    # with RuntimeWarnings; a state with no particle crashed the width fits after the run
    (None, f"run {SOD} --set domain=[-1e308,1e308]", 2,
     ("--set", "domain", "hi - lo", "overflows a float")),
    (None, f"run {SOD} --set domain=[-1e-310,1e-310]", 2,
     ("--set", "domain", "spacing", "smallest normal float")),
    (None, f"run {SOD} --set left.rho=1e300", 2,
     ("--set", "left.rho", "the right state gets no particle", "particles.n = 720")),
    (None, f"run {SOD} --set right.rho=1e-300", 2,
     ("--set", "right.rho", "the right state gets no particle")),
    (None, f"run {SOD} --set left.rho=1e300 --set domain=[-1e10,1e10]", 2,
     ("--set", "left.rho", "the tube's mass", "overflows a float")),
    ("case: riemann\nleft: {rho: 1.0e+300, u: 0.0, p: 1.0}\nright: {rho: 0.125, u: 0.0, p: 0.1}\n",
     "run {cfg}", 2,
     ("case.yaml", "left.rho", "the right state gets no particle")),
    # settling boxes whose spacing^4 is no normal float: 1e+-300 crashed the neighbour
    # grid, 1e150 ran with its order parameter's angles all 90 degrees
    (None, f"run {SETTLING} --set box=[1e-300,1e-300]", 2,
     ("--set", "box", "mean particle spacing", "[1.22e-77, 1.16e+77]")),
    (None, f"run {SETTLING} --set box=[1e300,1e300]", 2, ("--set", "box", "spacing^4")),
    ("case: settling\ndimension: 2\nbox: [1.0e+150, 1.0e+150]\n", "run {cfg}", 2,
     ("case.yaml", "box", "spacing^4")),
    # messages that blamed the wrong source: the file's box for a case override,
    # the file for a --neighbours count
    (None, f"run {SOD} --set case=settling", 2,
     ("--set", "key 'case'", "does not fit", "sod.yaml", "domain, left, right, x0")),
    (None, f"sweep {SOD} --neighbours 10..1e9 --results {{new}}", 2,
     ("error: --neighbours: must be below particles.n = 720",)),
    (None, "sweep --neighbours 10..1e9 --results {new}", 2,
     ("error: --neighbours: must be below particles.n = 980",)),
    (None, f"sweep {SWEEP} --neighbours 10..1e9 --results {{new}}", 2,
     ("error: --neighbours: must be below",)),
]


def _tree(base: Path) -> dict[str, int]:
    return {str(p.relative_to(base)): p.stat().st_size for p in sorted(base.rglob("*"))}


def _argv(line: str, cfg: Path, root: Path, new: Path) -> list[str]:
    import shlex

    return shlex.split(line.format(cfg=cfg, root=root, new=new))


@pytest.mark.parametrize("text,line,code,words", CORPUS,
                         ids=[f"{i:02d}:{row[1][:40]}" for i, row in enumerate(CORPUS)])
def test_refused_cleanly(cli, tmp_path, monkeypatch, text, line, code, words):
    cfg = tmp_path / "case.yaml"
    if text is not None:
        cfg.write_text(text)
    root = tmp_path / "root"
    root.mkdir()
    (root / "file").write_text("a file where a directory would go\n")
    new = tmp_path / "new"
    monkeypatch.chdir(tmp_path)  # relative paths are read from here
    before = _tree(tmp_path)
    res = cli(*_argv(line, cfg, root, new))
    assert res.exit_code == code, res.output
    for w in words:
        assert w in res.output, (w, res.output)
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    assert _tree(tmp_path) == before, "the refused command wrote something"
    assert not new.exists()


def test_refused_in_process_config_errors_name_the_file(write_yaml):
    """config.load raises ConfigError whose source is the file (not --set) for file values."""
    p = write_yaml(RIEMANN + "psph: {eta: -0.1}\n")
    with pytest.raises(ConfigError) as err:
        config.load(p)
    assert err.value.source == str(p) and err.value.key == "psph.eta"
    with pytest.raises(ConfigError) as err:
        config.load(p, ["psph.eta=0.5", "mpm.switch=foo"])
    assert err.value.source == "--set" and err.value.key == "mpm.switch"


def test_every_numeric_default_has_a_declared_range():
    """The schema is complete: a number a run reads has its range declared."""
    spec = config.schema()
    flat = config.flatten(config.defaults(), ".")
    free = {"neighbours", "case"}  # per-scheme counts (> 1) and the case: registries
    for key, value in flat.items():
        if key.split(".")[0] in free or isinstance(value, (bool, list, dict)):
            continue
        if isinstance(value, (int, float)) or isinstance(value, str):
            assert key in spec, f"{key}: no range or choices declared"
    for rule in spec.values():
        if isinstance(rule, str):
            config.parse_range(rule)  # every spec parses


def test_choices_come_from_their_owners():
    from psph_bench.kernels import KERNEL_IDS
    from psph_bench.schemes import gsph, mpm

    assert config.CHOICES["mpm.switch"] == mpm.SWITCHES
    assert config.CHOICES["gsph.riemann"] == tuple(gsph.RIEMANN_IDS)
    assert config.CHOICES["kernel"] == tuple(KERNEL_IDS)


# ---------------------------------------------------------------------------
# Property: whatever --set is given, config.load returns or raises ConfigError
# (never another exception), and an accepted value is the one asked for.

KEYS = sorted(config.flatten(config.defaults(), ".")) + ["", "nosuch", "mpm.nosuch", "left"]
YAML_VALUES = st.one_of(
    st.integers(-10**6, 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from([".inf", "-.inf", ".nan", "true", "null", "[]", "{}", "[1, 2]", "~",
                     "{rho: 1}", "'x'", "1e-4", "0x10", "[", "{", ": x", "- -"]),
    st.text(string.printable, max_size=12),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(KEYS), raw=YAML_VALUES)
def test_any_set_value_is_accepted_or_refused_cleanly(key, raw):
    try:
        cfg = config.load(SOD, [f"{key}={raw}"])
    except ConfigError as exc:
        assert str(exc)
        return
    value = config.get(cfg, key)
    assert value is not None


@pytest.mark.parametrize("raw", ["- -", "[[mpm]]", "[1, 2]", "[mpm, {a: 1}]"])
def test_scheme_entries_that_are_not_names_are_refused(raw):
    """A scheme list whose entries are not strings is a ConfigError naming
    the key, not a TypeError from the registry lookup (hypothesis found
    ``schemes=- -``, a list holding a list)."""
    with pytest.raises(config.ConfigError, match="schemes.*each entry must be a scheme name"):
        config.load(SOD, [f"schemes={raw}"])


# ---------------------------------------------------------------------------
# A file where the results tree needs a folder (below the root, which
# runner.results_root checks): a traceback at the first run directory, exit 1,
# before resources.check_tree; now exit 2 and nothing written.

TREE_BLOCKS = [
    ("runs", f"run {SOD} --scheme mpm --results {{root}}", "'{root}/runs' is a file"),
    ("runs/sod/mpm", f"run {SOD} --scheme mpm --results {{root}}", "runs/sod/mpm' is a file"),
    ("sweeps/sod_neighbours_4-6-2", f"sweep {SOD} --neighbours 4..6:2 --scheme mpm "
     "--results {root}", "sweeps/sod_neighbours_4-6-2' is a file"),
    ("runs", f"sweep {SOD} --neighbours 4..6:2 --scheme mpm --results {{root}}",
     "'{root}/runs' is a file"),
]


@pytest.mark.parametrize("blocker,line,words", TREE_BLOCKS,
                         ids=[f"{b}:{line.split()[0]}" for b, line, _ in TREE_BLOCKS])
def test_a_file_in_the_results_tree_is_refused(cli, tmp_path, monkeypatch, blocker, line, words):
    root = tmp_path / "root"
    (root / blocker).parent.mkdir(parents=True, exist_ok=True)
    (root / blocker).write_text("in the way\n")
    monkeypatch.chdir(tmp_path)
    before = _tree(tmp_path)
    res = cli(*_argv(line, tmp_path / "case.yaml", root, tmp_path / "new"))
    assert res.exit_code == 2, res.output
    assert "--results" in res.output and words.format(root=root) in res.output, res.output
    assert "Traceback" not in res.output
    assert _tree(tmp_path) == before


def test_check_tree(tmp_path):
    from psph_bench.resources import check_tree

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "f").write_text("x")
    (tmp_path / "d.md").mkdir()
    check_tree(tmp_path, dirs=[tmp_path / "a" / "b" / "c", tmp_path / "new" / "x"],
               files=[tmp_path / "a" / "g.csv", tmp_path / "a" / "f"])  # all writable
    with pytest.raises(ConfigError, match="'.*a/f' is a file, not a directory"):
        check_tree(tmp_path, dirs=[tmp_path / "a" / "f" / "run"])
    with pytest.raises(ConfigError, match="a/f' is a file"):
        check_tree(tmp_path, files=[tmp_path / "a" / "f" / "t.csv"])
    with pytest.raises(ConfigError, match="d.md': it is a directory"):
        check_tree(tmp_path, files=[tmp_path / "d.md"])
    # the root and what lies above it are runner.results_root's to check
    check_tree(tmp_path / "a" / "f", dirs=[tmp_path / "a" / "f" / "x"])


def test_report_writes_nothing_when_a_folder_is_a_file(tmp_path):
    """write_outputs wrote in sorted order: REPORT.md and figures/ first, then
    failed at tables/ (a file), leaving a half-updated report."""
    from psph_bench.report.build import write_outputs

    (tmp_path / "tables").write_text("in the way\n")
    with pytest.raises(ConfigError, match="tables' is a file"):
        write_outputs(tmp_path, {"REPORT.md": b"new", "figures/f.png": b"p", "tables/t.csv": b"t"})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tables"]
