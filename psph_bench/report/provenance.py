"""Where the numbers come from: the paper's values, the suite's runs with a
result, and the "Run settings" lines (config, N, neighbours, t_end, gamma,
code version, summary) printed under each table."""

from __future__ import annotations

from pathlib import Path

import yaml

from psph_bench.config import ConfigError
from psph_bench.report.gathering import Entry, Gathered, SweepData, summary_relpath
from psph_bench.report.model import fmt_num, scheme_label
from psph_bench.report.plan import PAPER_VALUES, RunSpec


def load_paper(path: Path = PAPER_VALUES) -> dict:
    try:
        return yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(str(path), None, f"cannot read the paper's values: {exc}") from None


def suite_sources(g: Gathered) -> list[tuple[RunSpec, Entry]]:
    """The paper suite's runs with a summary (no side study's: parity, dissipation)."""
    return [(spec, g.entries[spec.id]) for spec in g.plan.runs
            if g.entries[spec.id].summary is not None and spec.side is None]


def sweep_scheme_versions(sw: SweepData, scheme: str) -> str:
    """The code versions of one scheme's runs in a sweep, joined."""
    rows = sw.rows[sw.rows["scheme"] == scheme]["_summary"]
    return ", ".join(sorted({str(s.get("code_version")) for s in rows if s}))

def sweep_versions(sw: SweepData) -> list[str]:
    vs = sorted({str(s.get("code_version")) for s in sw.rows["_summary"] if s})
    return [f"code version {', '.join(vs)}"] if vs else []

def run_settings(g: Gathered, role: str) -> list[str]:
    """One line per run feeding a role: config, N, neighbours, t_end, gamma, code version, trace."""
    out = []
    for spec in g.plan.runs:
        if spec.role != role:
            continue
        e = g.entries[spec.id]
        if e.summary is None:
            if spec.fallback_for is None:
                out.append(f"{spec.id}: not run")
            continue
        s, c = e.summary, e.cfg
        extra = ""
        if c["case"] == "settling":
            extra = (
                f", box {c['box'][0]:g} × {c['box'][1]:g}, damping_time "
                f"{c['damping_time']:g}, shared_start {c['shared_start']}, seed {c['seed']}"
            )
        elif c["case"] == "riemann":
            extra = (
                f", left (ρ, u, p) = ({c['left']['rho']:g}, {c['left']['u']:g}, "
                f"{c['left']['p']:g}), right ({c['right']['rho']:g}, {c['right']['u']:g}, "
                f"{c['right']['p']:g}), window {window_text(c)}"
            )
        tag = f" [stand-in: {spec.label}]" if spec.fallback_for else ""
        out.append(
            f"{scheme_label(spec.scheme)}{tag}: `{spec.command()}` — {s['status']}; "
            f"N = {s.get('n_particles')}, N_ngb target {fmt_num(s.get('neighbours_target'))} "
            f"(measured mean {fmt_num(s.get('neighbours_mean'), '.3g')}), t_end "
            f"{fmt_num(s.get('t_end'), 'g')}, γ = {c['gamma']:g}, kernel {c['kernel']}{extra}; "
            f"code {s.get('code_version')}; summary `{summary_relpath(s)}`"
        )
    return out

def window_text(c: dict) -> str:
    lo, hi = c["domain"]
    f = c["analysis"]["window_fraction"]
    return f"[{lo + f * (hi - lo):g}, {hi - f * (hi - lo):g}]"
