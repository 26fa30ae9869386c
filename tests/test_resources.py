"""What a run asks of the machine (psph_bench.resources), refused before it starts."""

from __future__ import annotations

import pytest

from psph_bench import config as config_mod
from psph_bench import resources
from psph_bench.config import ConfigError
from tests.conftest import CONFIGS


def test_memory_floor_is_the_neighbour_list_alone():
    """n N_ngb entries of an index, r and a dim-vector: 8 bytes each."""
    cfg = config_mod.load(CONFIGS / "gresho.yaml", ["particles.n=4096"])
    assert resources.memory_floor(cfg, "mpm") == 4096 * 40 * (16 + 8 * 2)
    sod = config_mod.load(CONFIGS / "sod.yaml")
    assert resources.memory_floor(sod, "mpm") == 720 * 6 * (16 + 8 * 1)


def test_a_run_that_fits_passes_and_one_that_does_not_is_refused():
    cfg = config_mod.load(CONFIGS / "gresho.yaml", ["particles.n=4096"])
    need = resources.memory_floor(cfg, "mpm")
    resources.check_memory(cfg, ["mpm"], "x.yaml", memory=need)  # exactly fits
    with pytest.raises(ConfigError, match=r"particles.n.*4096 particles at 40 neighbours "
                                          r"\(mpm\) need at least 5.24 MB .* 5 MB of memory"):
        resources.check_memory(cfg, ["mpm"], "x.yaml", memory=5_000_000)
    resources.check_memory(cfg, ["mpm"], "x.yaml", memory=0)  # the OS does not say: no check


def test_the_machine_says_how_much_memory_it_has():
    mem = resources.physical_memory()
    assert mem is None or mem > 2**28


def test_run_and_sweep_refuse_what_the_machine_cannot_hold(cli, tmp_path, monkeypatch):
    """particles.n = 1e9 on Gresho was killed by the OOM killer minutes in
    (exit 137, no message); it is exit 2 now, one line, nothing written."""
    monkeypatch.setattr(resources, "physical_memory", lambda: 8 * 2**30)
    res = cli("run", CONFIGS / "gresho.yaml", "--scheme", "mpm", "--set",
              "particles.n=1000000000", "--results", tmp_path / "r")
    assert res.exit_code == 2, res.output
    assert "particles.n" in res.output and "1.28 TB" in res.output
    assert "8.59 GB of memory" in res.output and "Traceback" not in res.output
    res = cli("sweep", CONFIGS / "gresho.yaml", "--neighbours", "20..40:20", "--scheme", "mpm",
              "--set", "particles.n=1000000000", "--results", tmp_path / "r")
    assert res.exit_code == 2, res.output
    assert "neighbours=20" in res.output and "640 GB" in res.output
    assert not (tmp_path / "r").exists()
    # a count the case file sets is the file's, whatever else --set changes
    big = tmp_path / "big.yaml"
    big.write_text("case: gresho\ndimension: 2\nparticles: {n: 1000000000}\n")
    res = cli("run", big, "--scheme", "mpm", "--set", "t_end=0.1", "--results", tmp_path / "r")
    assert res.exit_code == 2 and f"error: {big}: key 'particles.n'" in res.output, res.output
