"""Snapshot I/O (docs/outputs.md, "Snapshots") and atomic writes."""

from __future__ import annotations

import os
import re

import h5py
import numpy as np
import pytest

from psph_bench import io

GAMMA_C4 = 1.936492  # Wendland C4 in 1D (Dehnen & Aly 2012)


def _particles(dim: int, n: int = 64, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    lo = np.full(dim, -0.5)
    hi = np.full(dim, 0.5)
    if dim == 2:
        lo, hi = np.array([0.0, 0.0]), np.array([1.0, 0.6])
    return dict(
        x=rng.uniform(lo, hi, (n, dim)),
        v=rng.normal(size=(n, dim)),
        m=rng.uniform(0.5, 1.0, n),
        H=rng.uniform(0.02, 0.05, n),
        e=rng.uniform(1.0, 2.5, n),
        rho=rng.uniform(0.125, 1.0, n),
        P=rng.uniform(0.1, 1.0, n),
        ids=np.arange(n, dtype=np.int64) + 100,
        dim=dim,
        box_lo=lo,
        box_hi=hi,
    )


def _write(path, dim: int, **overrides) -> dict:
    p = _particles(dim)
    kwargs = dict(
        **p,
        time=0.125,
        step=42,
        kernel_name="Wendland C4",
        kernel_gamma=GAMMA_C4,
        n_ngb_target=16.0,
        eta=1.2,
        cfl=0.3,
        scheme_name="mpm",
        scheme_params={"alpha": 1.0, "beta": 2.0, "use_limiter": True, "riemann": {"iter": 20}},
        config_flat={"case": {"name": "sod"}, "run:seed": 7, "output:cadence": None},
        run_attrs={
            "case": "sod",
            "scheme": "mpm",
            "status": "stable",
            "seed": 7,
            "wall": {"setup": 0.5, "compile": 2.0, "run": 10.25},
            "metrics": {"L1_rho": 1.5e-3, "r2_rho": None},
        },
        extra_fields={
            "PressureGradients": (np.linspace(0, 1, p["ids"].size), "|grad P|", {"M": 1, "t": -2}),
            "Flags": (np.ones(p["ids"].size, dtype=np.int32), "per-particle flags"),
        },
        run_name="sod-mpm",
    )
    kwargs.update(overrides)
    io.write_snapshot(path, **kwargs)
    return kwargs


def test_snapshot_name():
    assert io.snapshot_name(0) == "snapshot_0000.hdf5"
    assert io.snapshot_name(17) == "snapshot_0017.hdf5"


def test_code_version_format_and_cache():
    v = io.code_version()
    assert re.fullmatch(r"\d+\.\d+\.\d+(\S*)?(\+g[0-9a-f]{4,40}(-dirty)?)?", v), v
    assert io.code_version() is v


@pytest.mark.parametrize("dim", [1, 2])
def test_swiftsimio_opens_snapshot(tmp_path, dim):
    sw = pytest.importorskip("swiftsimio")
    path = tmp_path / io.snapshot_name(1)
    w = _write(path, dim)
    data = sw.load(str(path))
    n = w["ids"].size

    coords = np.asarray(data.gas.coordinates)
    assert coords.shape == (n, 3)
    np.testing.assert_array_equal(coords[:, :dim], w["x"])
    np.testing.assert_array_equal(coords[:, dim:], 0.0)
    np.testing.assert_array_equal(np.asarray(data.gas.densities), w["rho"])
    np.testing.assert_array_equal(np.asarray(data.gas.smoothing_lengths), w["H"] / GAMMA_C4)
    np.testing.assert_array_equal(np.asarray(data.gas.velocities)[:, :dim], w["v"])
    np.testing.assert_array_equal(np.asarray(data.gas.masses), w["m"])
    np.testing.assert_array_equal(np.asarray(data.gas.internal_energies), w["e"])
    np.testing.assert_array_equal(np.asarray(data.gas.pressures), w["P"])
    np.testing.assert_array_equal(np.asarray(data.gas.particle_ids), w["ids"])
    np.testing.assert_array_equal(
        np.asarray(data.gas.pressure_gradients), w["extra_fields"]["PressureGradients"][0]
    )

    assert str(data.gas.coordinates.units) == "cm"  # code units are cgs with factor 1
    assert str(data.gas.densities.units) == ("g/cm" if dim == 1 else "g/cm**2")
    md = data.metadata
    assert md.dimension == dim
    assert md.n_gas == n
    assert float(md.time) == 0.125
    np.testing.assert_allclose(np.asarray(md.boxsize)[:dim], w["box_hi"] - w["box_lo"])
    assert md.run_name == "sod-mpm"
    assert md.hydro_scheme["Scheme"] == b"mpm"
    assert "Wendland C4" in md.hydro_info
    assert not isinstance(md.snapshot_date, str)  # parsed as a datetime


@pytest.mark.parametrize("dim", [1, 2])
def test_read_snapshot_roundtrip(tmp_path, dim):
    path = tmp_path / io.snapshot_name(3)
    w = _write(path, dim)
    r = io.read_snapshot(path)
    for key in ("x", "v", "m", "e", "rho", "P", "ids"):
        np.testing.assert_array_equal(r[key], w[key], err_msg=key)
    assert r["x"].shape == (w["ids"].size, dim)
    np.testing.assert_allclose(r["H"], w["H"], rtol=1e-15)
    assert r["time"] == 0.125 and r["dim"] == dim
    np.testing.assert_array_equal(r["box_lo"], w["box_lo"])
    np.testing.assert_allclose(r["box_hi"], w["box_hi"], rtol=0, atol=1e-15)

    attrs = r["attrs"]
    assert attrs["case"] == "sod" and attrs["status"] == "stable"
    assert attrs["step"] == 42 and attrs["seed"] == 7
    assert attrs["wall:run"] == 10.25
    assert attrs["metrics:L1_rho"] == 1.5e-3
    assert attrs["metrics:r2_rho"] is None

    hydro = r["hydro"]
    assert hydro["Scheme"] == "mpm" and hydro["Kernel function"] == "Wendland C4"
    assert hydro["Kernel gamma"] == GAMMA_C4 and hydro["Dimension"] == dim
    assert hydro["CFL parameter"] == 0.3 and hydro["Kernel target N_ngb"] == 16.0
    assert hydro["alpha"] == 1.0 and hydro["use_limiter"] is True and hydro["riemann:iter"] == 20

    assert set(r["extra"]) == {"PressureGradients", "Flags"}
    np.testing.assert_array_equal(r["extra"]["Flags"], w["extra_fields"]["Flags"][0])


def test_layout_quirks(tmp_path):
    path = tmp_path / io.snapshot_name(0)
    _write(path, 1)
    with h5py.File(path, "r") as f:
        h = f["Header"].attrs
        for key in ("Time", "Dimension", "NumFilesPerSnapshot", "Scale-factor", "Redshift"):
            assert isinstance(h[key], np.ndarray) and h[key].shape == (1,), key
        for key in ("NumPart_Total", "NumPart_ThisFile", "NumPart_Total_HighWord", "MassTable"):
            assert h[key].shape == (6,), key
        assert h["BoxSize"].shape == (3,) and h["BoxOffset"].shape == (3,)
        np.testing.assert_array_equal(h["BoxOffset"], [-0.5, 0.0, 0.0])
        np.testing.assert_array_equal(h["BoxSize"], [1.0, 1.0, 1.0])
        assert h["Code"] == b"psph" and h["OutputType"] == b"FullVolume"
        for group, key in (("Header", "Code"), ("HydroScheme", "Scheme"), ("psph", "case")):
            raw = f[group].attrs.get_id(key).get_type()
            assert isinstance(raw, h5py.h5t.TypeStringID) and not raw.is_variable_str(), key
        assert f["Units"].attrs["Unit length in cgs (U_L)"].shape == (1,)
        assert f["Parameters"].attrs["case:name"] == b"sod"
        assert f["Parameters"].attrs["output:cadence"] == b"none"
        code = f["Code"].attrs
        assert code["Code Version"].decode() == io.code_version()
        # No machine's paths in a snapshot (a branch name may hold a slash: next/x).
        assert all("/" not in v.decode() for k, v in code.items()
                   if isinstance(v, bytes) and k != "Git Branch")

        g = f["PartType0"]
        assert g["Coordinates"].shape == (64, 3) and g["Velocities"].shape == (64, 3)
        for name in io.snapshots._STANDARD_FIELDS + ("PressureGradients", "Flags"):
            d = g[name]
            assert d.chunks is not None and d.compression == "gzip", name
            assert d.shuffle and d.fletcher32, name
            for key in (
                "Description",
                "U_M exponent",
                "U_L exponent",
                "U_t exponent",
                "U_I exponent",
                "U_T exponent",
                "h-scale exponent",
                "a-scale exponent",
                "Conversion factor to CGS (not including cosmological corrections)",
                "Conversion factor to physical CGS (including cosmological corrections)",
                "Expression for physical CGS units",
                "Lossy compression filter",
            ):
                assert key in d.attrs, (name, key)
        assert g["Velocities"].attrs["U_t exponent"][0] == -1.0
        assert g["Densities"].attrs["U_L exponent"][0] == -1.0  # 1D density: M / L
        assert g["PressureGradients"].attrs["U_M exponent"][0] == 1.0


def test_write_snapshot_rejects_bad_shapes(tmp_path):
    path = tmp_path / "bad.hdf5"
    with pytest.raises(ValueError):
        _write(path, 2, x=np.zeros((10, 2)))
    with pytest.raises(ValueError):
        _write(path, 1, extra_fields={"Masses": (np.zeros(64), "clash")})
    assert os.listdir(tmp_path) == []


def test_atomic_writes_leave_no_temp_file(tmp_path):
    io.atomic_write_text(tmp_path / "log.txt", "hello\n")
    io.atomic_write_bytes(tmp_path / "blob.bin", b"\x00\x01")
    io.atomic_write_text(tmp_path / "log.txt", "replaced\n")
    _write(tmp_path / io.snapshot_name(0), 2)
    assert sorted(os.listdir(tmp_path)) == ["blob.bin", "log.txt", "snapshot_0000.hdf5"]
    assert (tmp_path / "log.txt").read_text() == "replaced\n"
    assert (tmp_path / "blob.bin").read_bytes() == b"\x00\x01"
    assert (tmp_path / "log.txt").stat().st_mode & 0o777 == 0o644


def test_interrupted_snapshot_write_leaves_no_file(tmp_path, monkeypatch):
    real = io.snapshots._write_particle_group

    def crash_midway(f, fields):
        real(f, fields[:3])  # some datasets are already on disk ...
        f.flush()
        raise RuntimeError("simulated crash mid-write")  # ... when the writer dies

    monkeypatch.setattr(io.snapshots, "_write_particle_group", crash_midway)
    path = tmp_path / io.snapshot_name(5)
    with pytest.raises(RuntimeError, match="simulated crash"):
        _write(path, 2)
    assert os.listdir(tmp_path) == []

    # Over an existing snapshot: the old file survives untouched.
    monkeypatch.setattr(io.snapshots, "_write_particle_group", real)
    _write(path, 2, time=1.0)
    before = path.read_bytes()
    monkeypatch.setattr(io.snapshots, "_write_particle_group", crash_midway)
    with pytest.raises(RuntimeError):
        _write(path, 2, time=2.0)
    assert os.listdir(tmp_path) == [path.name]
    assert path.read_bytes() == before
    assert io.read_snapshot(path)["time"] == 1.0


def test_interrupted_text_write_leaves_no_file(tmp_path):
    target = tmp_path / "DONE"
    with pytest.raises(KeyboardInterrupt), io.atomic_path(target) as tmp:
        tmp.write_text("partial")
        raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_snapshot_says_its_units_are_code_units(tmp_path):
    """Issue 13 item 8: swiftsimio labels the values g, cm, s (the /Units factors
    are 1); the snapshot states that they are dimensionless code units, and
    the documented way of reading them (``.to_value()``) gives the numbers."""
    sw = pytest.importorskip("swiftsimio")
    path = tmp_path / io.snapshot_name(1)
    w = _write(path, 2)
    data = sw.load(str(path))
    np.testing.assert_array_equal(data.gas.densities.to_value(), w["rho"])
    units = data.metadata.units
    for q in (units.mass, units.length, units.time):
        assert float(q.value) == 1.0  # a factor 1: values unchanged
    with h5py.File(path) as f:
        note = f["psph"].attrs["units"].decode()
        assert note == io.UNITS_NOTE and "code units" in note and "to_value" in note
        assert set(f["Units"].attrs) == set(f["InternalCodeUnits"].attrs)  # nothing extra
    assert "code units" in io.snapshots.__doc__ and "to_value()" in io.snapshots.__doc__


def test_an_edited_solver_file_marks_the_code_version_dirty(tmp_path, monkeypatch):
    import subprocess

    from psph_bench.io import version

    repo = tmp_path / "repo"
    (repo / "psph_bench").mkdir(parents=True)
    (repo / "configs").mkdir()
    (repo / "psph_bench" / "eos.py").write_text("x = 1\n")
    (repo / "configs" / "defaults.yaml").write_text("a: 1\n")
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "c"], check=True)
    monkeypatch.setattr(version, "_PACKAGE_DIR", repo / "psph_bench")
    assert version.git_info.__wrapped__()["dirty"] == "0"
    (repo / "psph_bench" / "eos.py").write_text("x = 2\n")
    assert version.git_info.__wrapped__()["dirty"] == "1"
