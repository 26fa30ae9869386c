"""The numbers the settling, shock-tube and scene figures draw, read from the
picked runs' snapshots (``io.read_snapshot``) and recorded series."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from psph_bench import io
from psph_bench.cases import CASES
from psph_bench.cases import shock_tube as riemann_case
from psph_bench.report.gathering import Gathered, Pick, Source, pick, schemes_in
from psph_bench.report.model import fmt_num, scheme_label


def _snap(src: Source, which: int) -> dict | None:
    names = src.summary.get("snapshots") or []
    if not names:
        return None
    p = src.run_dir / names[which]
    if not p.exists():
        return None
    return io.read_snapshot(p)

def _panel_title(p: Pick) -> tuple[str, str]:
    lab = scheme_label(p.scheme)
    if p.used is None:
        return lab, ""
    if p.substituted:
        return f"{lab} [{p.used.label}]", (
            f"stands in for N_ngb "
            f"{fmt_num(p.primary.cfg['neighbours'][p.scheme])}: "
            f"{p.primary.status}"
        )
    return lab, ""

def settling_panels(g: Gathered, role: str = "settling") -> list[dict]:
    out = []
    for s in schemes_in(g, role):
        p = pick(g, role, s)
        title, sub = _panel_title(p)
        c = p.primary.cfg
        d: dict[str, Any] = {
            "scheme": s,
            "title": title,
            "subtitle": sub,
            "box": tuple(float(b) for b in c["box"]),
            "status": p.primary.status,
            "reason": (p.primary.summary or {}).get("status_reason", ""),
        }
        if p.used is not None:
            first, last = _snap(p.used, 0), _snap(p.used, -1)
            op = p.used.summary.get("order_parameter") or {}
            st = p.used.summary.get("settling") or {}
            d.update(
                {
                    "x0": None if first is None else first["x"],
                    "x1": None if last is None else last["x"],
                    "sig0": op.get("initial"),
                    "sig1": op.get("final"),
                    "used_status": p.used.status,
                    "n_ngb": p.used.summary.get("neighbours_target"),
                    "gr": st.get("gr"),
                    "n": p.used.summary.get("n_particles"),
                }
            )
        out.append(d)
    return out

def shock_panels(g: Gathered, role: str) -> tuple[list[dict], dict]:
    schemes = schemes_in(g, role)
    cfg = g.entries[f"{role}/{schemes[0]}"].cfg
    sol = riemann_case.exact(cfg)
    info = {
        "sol": sol,
        "t": float(cfg["t_end"]),
        "x0": float(cfg["x0"]),
        "domain": tuple(cfg["domain"]),
        "window": riemann_case.window(cfg),
        "gamma": cfg["gamma"],
        "name": cfg["_name"],
    }
    panels = []
    for s in schemes:
        p = pick(g, role, s)
        title, sub = _panel_title(p)
        d: dict[str, Any] = {
            "scheme": s,
            "title": title,
            "subtitle": sub,
            "status": p.primary.status,
            "reason": (p.primary.summary or {}).get("status_reason", ""),
        }
        if p.used is not None:
            last = _snap(p.used, -1)
            if last is not None:
                d.update(
                    {
                        "x": last["x"][:, 0],
                        "rho": last["rho"],
                        "u": last["v"][:, 0],
                        "time": last["time"],
                    }
                )
            d["metrics"] = p.used.summary.get("metrics") or {}
            d["used_status"] = p.used.status
        panels.append(d)
    return panels, info


def scene_panel(summary: dict, run_dir, cfg: dict, title: str, subtitle: str = "",
                snapshots: bool = True) -> dict:
    """What a scene figure draws of one run: its last snapshot's particles (x, v,
    rho, P in the box's first two axes), its metrics, and its recorded series
    (the case's ``RECORD_FILE`` where the run directory has it, else the
    series its summary keeps). ``snapshots`` False: the summary alone (a
    committed copy, whose run directory is not here)."""
    run_dir = Path(run_dir)
    metrics = summary.get("metrics") or {}
    d: dict[str, Any] = {"scheme": summary.get("scheme"), "title": title, "subtitle": subtitle,
                         "status": summary.get("status"),
                         "reason": summary.get("status_reason", ""), "metrics": metrics,
                         "n": summary.get("n_particles")}
    names = summary.get("snapshots") or []
    p = run_dir / names[-1] if names and snapshots else None
    if p is not None and p.exists():
        snap = io.read_snapshot(p)
        d.update(x=np.asarray(snap["x"])[:, :2], v=np.asarray(snap["v"])[:, :2],
                 rho=np.asarray(snap["rho"]), P=snap.get("P"), time=float(snap["time"]))
    rec = getattr(CASES.get(cfg["case"]), "RECORD_FILE", None)
    csv = run_dir / rec if rec and snapshots else None
    if csv is not None and csv.exists():
        df = pd.read_csv(csv)
        d["series"] = {k: df[k].to_numpy(float) for k in df.columns}
    elif "mode_amplitude_t" in metrics:
        d["series"] = {"t": np.asarray(metrics["mode_amplitude_t"], float),
                       "mode_amplitude": np.asarray(metrics["mode_amplitude"], float)}
    elif "amplitude_t" in metrics:  # the Taylor-Green vortex's amplitude A(t)
        d["series"] = {"t": np.asarray(metrics["amplitude_t"], float),
                       "amplitude": np.asarray(metrics["amplitude"], float)}
    return d
