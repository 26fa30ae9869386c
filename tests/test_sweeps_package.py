"""The sweeps package's parts on their own: range syntax (property-based), stable ranges
(both rules), undefined metrics, the executor and its progress lines (docs/outputs.md)."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from psph_bench import sweeps as sw
from psph_bench.config import ConfigError
from psph_bench.sweeps import execute, progress
from psph_bench.sweeps.index import SweepState
from tests.conftest import CONFIGS

# ----------------------------------------------------------------------------
# Range syntax


@settings(max_examples=200, deadline=None)
@given(a=st.integers(-50, 500), span=st.integers(0, 500), step=st.integers(1, 97))
def test_integer_step_range_is_pythons_range(a, span, step):
    b = a + span
    assert sw.parse_range(f"{a}..{b}:{step}") == list(range(a, b + 1, step))


@settings(max_examples=200, deadline=None)
@given(a=st.integers(1, 1000), span=st.integers(0, 10_000), n=st.integers(1, 40))
def test_integer_log_range_is_sorted_unique_and_inclusive(a, span, n):
    b = a + span
    vals = sw.parse_range(f"{a}..{b}/{n}")
    assert vals == sorted(set(vals)) and all(isinstance(v, int) for v in vals)
    assert vals[0] == a and (vals[-1] == b or n == 1)
    assert len(vals) <= max(n, 2) and all(a <= v <= b for v in vals)
    default = sw.parse_range(f"{a}..{b}")
    assert default[0] == a and default[-1] == b and len(default) <= 12


@settings(max_examples=200, deadline=None)
@given(a=st.floats(1e-3, 1e3), factor=st.floats(1.0, 1e3), n=st.integers(2, 30))
def test_float_log_range_keeps_its_ends(a, factor, n):
    b = a * factor
    text = f"{a!r}..{b!r}/{n}"
    vals = sw.parse_range(text)
    assert vals == sorted(set(vals)) and vals[0] == a and vals[-1] == b  # ends exact, inside them
    assert all(math.isfinite(v) and a <= v <= b for v in vals) and len(vals) <= n


@settings(max_examples=400, deadline=None)
@given(text=st.text(alphabet="0123456789.:/-+e a", max_size=14))
def test_any_text_is_a_range_or_a_message_naming_the_forms(text):
    try:
        vals = sw.parse_range(text)
    except ConfigError as exc:
        assert exc.source == "--neighbours" and sw.RANGE_FORMS in str(exc), str(exc)
    else:
        assert vals and vals == sorted(vals)


def test_range_help_and_errors_name_every_form():
    for form in ("A..B", "A..B:STEP", "A..B/N"):
        assert form in sw.RANGE_HELP and form in sw.RANGE_FORMS
    for bad in ("10", "10..5", "..", "a..b", "10..20:0", "10..20/0", "0..10"):
        with pytest.raises(ConfigError, match="A..B:STEP or A..B/N"):
            sw.parse_range(bad)
    with pytest.raises(ConfigError, match=r"grid.particles.n.*A..B, A..B:STEP"):
        sw.parse_range("100..", "sweep.yaml", "grid.particles.n")


def test_schema_documents_every_key_it_accepts():
    from psph_bench.sweeps import schema

    text = sw.schema_text()
    for key in schema.SPEC_KEYS | schema.PART_KEYS:
        assert f"\n{key}: " in f"\n{text}", key
    with pytest.raises(ConfigError, match="did you mean 'grid'.*valid here"):
        schema._parse_file({"base": str(CONFIGS / "sod.yaml"), "gird": {}},
                           CONFIGS / "x.yaml", {"mpm"})


# ----------------------------------------------------------------------------
# Stable ranges: the sweep's rule and the report's former fallback


def _rows(statuses: dict, values: dict | None = None, metric="order_parameter_final"):
    return [{"neighbours": n, "status": s, metric: (values or {}).get(n)}
            for n, s in statuses.items()]


def test_stable_range_rules_without_a_metric():
    st_ = {10: "unstable", 20: "stable", 30: "stable", 40: "stable", 50: "timeout"}
    rows = _rows(st_)  # every metric undefined (None)
    assert sw.stable_range(rows) == (20, 40, 30)                      # middle (Table 1)
    assert sw.stable_range(rows, no_metric="lowest") == (20, 40, 20)  # the report's fallback
    with pytest.raises(ValueError):
        sw.stable_range(rows, no_metric="highest")


def test_stable_range_rules_agree_when_the_metric_is_defined():
    st_ = {10: "unstable", 20: "stable", 30: "stable", 40: "stable", 50: "stable", 60: "unstable"}
    rows = _rows(st_, {20: 3.0, 30: float("nan"), 40: 2.0, 50: None})
    for rule in ("middle", "lowest"):
        assert sw.stable_range(rows, no_metric=rule) == (20, 50, 40)
        assert sw.stable_range(pd.DataFrame(rows), no_metric=rule) == (20, 50, 40)
    # repeated counts count once (the first row), undefined counts are ignored
    rows += [{"neighbours": 40, "status": "unstable"}, {"neighbours": None, "status": "stable"}]
    assert sw.stable_range(rows) == (20, 50, 40)
    # r2(rho): higher is better; an undefined r2 never wins
    r2 = _rows(st_, {20: 0.9, 30: None, 40: 0.95, 50: 0.97}, "r2_rho")
    assert sw.stable_range(r2) == (20, 50, 50)


# ----------------------------------------------------------------------------
# Undefined metrics: index, progress, summary


def _tiny_sweep(tmp_path):
    spec = tmp_path / "undef.yaml"
    spec.write_text(f"name: undef\nbase: {CONFIGS / 'sod.yaml'}\nschemes: [mpm]\n"
                    "set: {t_end: 0.02, right.p: 1.0}\ngrid:\n  particles.n: [100, 120]\n")
    return sw.load_sweep(spec)


def test_undefined_metrics_are_empty_cells_and_undefined_in_progress(tmp_path, capsys):
    sweep = _tiny_sweep(tmp_path)
    root = tmp_path / "res"
    state = SweepState(sweep, root, sw.expand(sweep, root))
    metrics = {"l1_rho": 1e-3, "r2_rho": None, "r2_u": None, "w_cd_u": float("nan")}
    summary = {"config": "sod", "status": "inaccurate", "status_reason": "r2 undefined",
               "metrics": metrics, "total_s": None, "hash": "x", "code_version": "t"}
    p = state.points[0]
    state.finish(p.run_dir, summary)
    info = state.write()
    assert info["done"] == 1
    df = pd.read_csv(root / "sweeps" / "undef" / "index.csv", dtype={"hash": str})
    assert df.loc[0, "l1_rho"] == pytest.approx(1e-3)
    assert df[["r2_rho", "r2_u", "w_cd_u", "total_s"]].isna().all(axis=None)
    text = (root / "sweeps" / "undef" / "index.csv").read_text().splitlines()
    header = text[0].split(",")
    assert text[1].split(",")[header.index("r2_u")] == ""
    note = progress.detail(summary)
    assert "r2 rho undefined" in note
    with progress.RunsProgress("sweep undef") as bar:
        bar.add(1)
        bar.finished(p.label, "inaccurate", note)
    assert "r2 rho undefined" in capsys.readouterr().err
    assert sw.stable_range(state.rows(), "particles.n") == (None, None, None)


# ----------------------------------------------------------------------------
# The executor (inline backend: the run function replaced, nothing compiled)


def _fake_run(cfg, scheme, root, expect):
    if cfg["particles"]["n"] == 120:
        return {"ok": False, "error": "Traceback (most recent call last):\nValueError: boom"}
    return {"ok": True, "summary": {"status": "stable", "metrics": {"r2_rho": None},
                                    "total_s": 0.5}}


def test_executor_yields_every_result_and_prints_start_and_end(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(execute, "_run", _fake_run)
    sweep = _tiny_sweep(tmp_path)
    pts = sw.expand(sweep, tmp_path)
    tasks = [sw.RunTask(p.cfg, p.scheme, tmp_path, p.label, p.run_dir, ref=p) for p in pts]
    results = sw.run_tasks(tasks, workers=1, title="report")
    assert [r.task.ref for r in results] == pts
    assert [r.status for r in results] == ["stable", "failed"]
    assert results[1].error_line == "ValueError: boom" and not results[1].ok
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "[report] 2 runs on this process"
    for p in pts:
        assert f"[report] start {p.label}" in err
    assert f"[report] 1/2 {pts[0].label}: stable (r2 rho undefined, 0.5 s)" in err
    assert f"[report] 2/2 {pts[1].label}: failed (ValueError: boom)" in err
    assert err.index(f"[report] start {pts[1].label}") > err.index(
        f"[report] 1/2 {pts[0].label}: stable (r2 rho undefined, 0.5 s)")
    assert sw.run_tasks([], quiet=True) == []
    for bad in ({"workers": 0}, {"workers": 2, "scheduler": "tcp://x:1"}):
        with pytest.raises(ConfigError, match="--workers"):
            sw.run_tasks(tasks, **bad)


def test_executor_stops_on_an_exception_in_the_caller(tmp_path, monkeypatch):
    monkeypatch.setattr(execute, "_run", _fake_run)
    pts = sw.expand(_tiny_sweep(tmp_path), tmp_path)
    tasks = [sw.RunTask(p.cfg, p.scheme, tmp_path, p.label, p.run_dir) for p in pts]
    seen = []
    with pytest.raises(KeyboardInterrupt), sw.Executor(inline=True) as ex:
        for r in ex.run(tasks):
            seen.append(r)
            raise KeyboardInterrupt
    assert len(seen) == 1  # the second run never started


def test_quiet_progress_prints_nothing(capsys):
    with progress.RunsProgress("x", quiet=True) as bar:
        bar.add(1)
        bar.started("a")
        bar.finished("a", "stable")
        bar.say("hello")
    assert capsys.readouterr().err == ""
    assert json.dumps(progress.detail({"metrics": {"r2_rho": float("nan")}})) == \
        '"r2 rho undefined"'


def test_a_long_reason_is_cut_at_a_word_and_marked():
    """The progress line shortens a run's reason at a word with a mark, not mid-number."""
    from psph_bench.sweeps import progress

    reason = ("lattice neighbour inside the hard core: q = 0.3817 <= 0.9 eps = 0.4050 "
              "(N_ngb = 25, 2D lattice, H = 2.6201 spacings) " + "and more words " * 10)
    note = progress.detail({"status": "infeasible", "total_s": 0.0, "status_reason": reason})
    assert note.endswith(" …") and len(note) < 140
    assert "H = 2.6201 spacings)" in note  # the number whole
    short = progress.detail({"status": "unstable", "status_reason": "dt collapse"})
    assert short == "dt collapse"
