"""What the run hash covers (docs/architecture.md, "What the run hash covers").

A file that enters or leaves :func:`psph_bench.solver_sources` decides
whether editing it invalidates every finished run and the compiled cache;
this list makes that a visible decision. Add a new physics module here;
put a new presentation module or package in ``psph_bench.PRESENTATION``.
"""

from __future__ import annotations

import psph_bench

HASHED = """
psph_bench/analysis/__init__.py
psph_bench/analysis/metrics.py
psph_bench/analysis/order.py
psph_bench/analysis/scenes.py
psph_bench/boundaries.py
psph_bench/cases/__init__.py
psph_bench/cases/glass.py
psph_bench/cases/gresho.py
psph_bench/cases/kelvin_helmholtz.py
psph_bench/cases/noh.py
psph_bench/cases/scene_box.py
psph_bench/cases/sedov.py
psph_bench/cases/settling.py
psph_bench/cases/shock_tube.py
psph_bench/cases/square.py
psph_bench/cases/taylor_green.py
psph_bench/config.py
psph_bench/density.py
psph_bench/dissipation.py
psph_bench/eos.py
psph_bench/errors.py
psph_bench/exact/__init__.py
psph_bench/exact/gresho.py
psph_bench/exact/kelvin_helmholtz.py
psph_bench/exact/noh.py
psph_bench/exact/riemann.py
psph_bench/exact/sedov.py
psph_bench/exact/square.py
psph_bench/exact/taylor_green.py
psph_bench/integrators.py
psph_bench/io/__init__.py
psph_bench/io/atomic.py
psph_bench/io/snapshots.py
psph_bench/io/version.py
psph_bench/io/yaml_reader.py
psph_bench/kernels.py
psph_bench/lattice.py
psph_bench/neighbours/__init__.py
psph_bench/neighbours/brute.py
psph_bench/neighbours/cells.py
psph_bench/neighbours/csr.py
psph_bench/neighbours/reuse.py
psph_bench/neighbours/sweep1d.py
psph_bench/runner.py
psph_bench/schemes/__init__.py
psph_bench/schemes/gsph/__init__.py
psph_bench/schemes/gsph/gradients.py
psph_bench/schemes/gsph/pairs.py
psph_bench/schemes/mpm.py
psph_bench/schemes/psph/__init__.py
psph_bench/schemes/psph/control.py
psph_bench/schemes/psph/loops.py
psph_bench/schemes/psph/potential.py
psph_bench/solver.py
psph_bench/viscosity.py
configs/defaults.yaml
""".split()


def _listed() -> list[str]:
    root = psph_bench._PKG.parent
    return [f.relative_to(root).as_posix() for f in psph_bench.solver_sources()]


def test_the_hash_covers_exactly_the_physics_files():
    assert _listed() == HASHED


def test_presentation_code_is_outside_the_hash():
    listed = _listed()
    for name in ("report", "sweeps", "figures.py", "cli.py", "plot.py", "bench.py"):
        assert not any(f.startswith(f"psph_bench/{name}") for f in listed), name


def test_a_comment_in_a_hashed_file_changes_the_digest(tmp_path, monkeypatch):
    # The digest reads the files' bytes: any edit of a hashed file is a new hash.
    before = psph_bench.sources_digest()
    src = tmp_path / "psph_bench"
    src.mkdir()
    f = src / "eos.py"
    f.write_text("x = 1\n")
    monkeypatch.setattr(psph_bench, "_PKG", src)
    first = psph_bench.sources_digest()
    f.write_text("x = 1  # a comment\n")
    assert psph_bench.sources_digest() != first != before
