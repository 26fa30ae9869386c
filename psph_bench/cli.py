"""The ``psph`` command line (cli.md): list, exact, run, sweep, report, score.

Bad input raises :class:`~psph_bench.config.ConfigError` anywhere below;
:func:`_guard` turns it into one line on stderr and exit code 2, before any
run directory exists. Anything unclassified propagates (exit 1: a bug).
"""

from __future__ import annotations

import json
import sys
from functools import wraps
from pathlib import Path

import typer

from psph_bench.config import CONFIG_DIR, ConfigError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="psph-bench: SPH schemes (MPM, GSPH, P-SPH) against exact solutions.")

EXIT_BAD_INPUT = 2


def _guard(fn):
    @wraps(fn)
    def inner(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ConfigError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None
    return inner


def _echo_err(msg: str, quiet: bool) -> None:
    if not quiet:
        typer.echo(msg, err=True)


@app.command("list")
def list_cmd() -> None:
    """The schemes, cases and configs the suite knows."""
    from psph_bench.cases import CASES
    from psph_bench.schemes import SCHEMES

    typer.echo("schemes:")
    for name, s in SCHEMES.items():
        typer.echo(f"  {name:6s} {s.LABEL:6s} {s.PAPER}")
    typer.echo("cases:")
    for name, c in CASES.items():
        typer.echo(f"  {name:9s} {c.DESCRIPTION}")
    typer.echo("configs:")
    for p in sorted(CONFIG_DIR.glob("*.yaml")):
        if p.name == "paper_values.yaml":  # data for the report, not a case
            continue
        typer.echo(f"  {p.relative_to(CONFIG_DIR.parent)}")
    sweeps = sorted((CONFIG_DIR / "sweeps").glob("*.yaml"))
    for p in sweeps:
        typer.echo(f"  {p.relative_to(CONFIG_DIR.parent)}")


@app.command()
@_guard
def exact(config: Path = typer.Argument(..., help="a riemann-case config"),
          points: int = typer.Option(11, "--points", help="profile points over the domain"),
          json_out: bool = typer.Option(False, "--json", help="print one JSON object"),
          set_: list[str] = typer.Option([], "--set", help="override KEY=VALUE"),
          plot: Path = typer.Option(None, "--plot",
                                    help="also draw ρ, u, P, e to this file (.png, .pdf, .svg)"),
          ) -> None:
    """The exact solution of a Riemann-problem case at t_end."""
    from psph_bench import config as config_mod
    from psph_bench.errors import Infeasible
    from psph_bench.riemann import exact_json

    cfg = config_mod.load(config, set_)
    if cfg["case"] != "riemann":
        raise ConfigError(str(config), "case", "psph exact needs a riemann case")
    if points < 2:
        raise ConfigError("--points", None, "needs at least 2 points")
    from psph_bench.cases import riemann

    try:
        sol = riemann.exact(cfg)
    except Infeasible as exc:
        raise ConfigError(str(config), "left/right", exc.reason) from None
    out = exact_json(sol, cfg["t_end"], cfg["x0"], cfg["domain"], points)
    if plot is not None:
        _plot_exact(sol, cfg, plot)
    if json_out:
        typer.echo(json.dumps(out))
        return
    typer.echo(f"gamma = {out['gamma']}, t = {out['t']}")
    typer.echo(f"p* = {out['p_star']:.6g}  u* = {out['u_star']:.6g}  "
               f"rho*L = {out['rho_star_left']:.6g}  rho*R = {out['rho_star_right']:.6g}")
    for w in out["waves"]:
        typer.echo(f"  {w['kind']:12s} x_head = {w['x_head']:.6g}  x_tail = {w['x_tail']:.6g}")
    typer.echo(f"{'x':>10s} {'rho':>10s} {'u':>10s} {'p':>10s}")
    for row in zip(out["x"], out["rho"], out["u"], out["p"], strict=True):
        typer.echo(" ".join(f"{v:10.5g}" for v in row))


PLOT_FORMATS = ("png", "pdf", "svg")


def _check_figure_path(path: Path, option: str) -> None:
    """A figure file name the suite can write (ConfigError before any work otherwise)."""
    if path.suffix.lower().lstrip(".") not in PLOT_FORMATS:
        raise ConfigError(option, None, f"'{path}': the file name must end in "
                          + ", ".join("." + f for f in PLOT_FORMATS))
    if not path.parent.is_dir():
        raise ConfigError(option, None, f"'{path}': directory '{path.parent}' does not exist")


def _write_figure(fig, path: Path, option: str) -> None:
    """Render and write a figure whole or not at all (atomic rename)."""
    from psph_bench import figures, io

    try:
        io.atomic_write_bytes(path, figures.png_bytes(fig, path.suffix.lower().lstrip(".")))
    except OSError as exc:
        raise ConfigError(option, None, f"cannot write '{path}': {exc.strerror}") from None


def _plot_exact(sol, cfg: dict, path: Path) -> None:
    """Draw the exact solution to ``path``."""
    from psph_bench import figures
    from psph_bench.cases import riemann

    _check_figure_path(path, "--plot")
    fig = figures.fig_exact(sol, cfg["t_end"], cfg["x0"], cfg["domain"], riemann.window(cfg),
                            cfg["_name"])
    _write_figure(fig, path, "--plot")


@app.command()
@_guard
def plot(runs: list[Path] = typer.Argument(..., help="completed run directories"),
         out: Path = typer.Option(Path("psph_plot.png"), "--out",
                                  help="figure file (.png, .pdf, .svg)")) -> None:
    """Draw finished runs: a riemann run against its exact solution, a settling
    run's start and settled state; several runs of one problem side by side."""
    from psph_bench import plot as plot_mod

    _check_figure_path(out, "--out")
    fig = plot_mod.figure([plot_mod.load(p) for p in runs])
    _write_figure(fig, out, "--out")
    typer.echo(f"wrote {out}")


def _schemes_for(cfg: dict, names: list[str], source: str) -> list[str]:
    from psph_bench.schemes import SCHEMES

    if not names:
        return list(cfg["schemes"])
    for n in names:
        if n not in SCHEMES:
            raise ConfigError("--scheme", None, f"unknown scheme '{n}' (known: {', '.join(SCHEMES)})")
        if n not in cfg["neighbours"]:
            raise ConfigError(source, "neighbours", f"no target neighbour count for '{n}'")
    return names


def _format_summary(s: dict) -> str:
    head = (f"{s['config']}/{s['scheme']}: {s['status']} ({s['status_reason']}); "
            f"N={s['n_particles']}, {s['steps']} steps, loop {s['wall_s']:.3g} s, "
            f"compile {s['compile_s']:.3g} s")
    m = s.get("metrics")
    if m:
        head += (f"\n    L1 rho {m['l1_rho']:.4g}  L1 u {m['l1_u']:.4g}  "
                 f"r2 rho {m['r2_rho']:.4f}  r2 u {m['r2_u']:.4f}")
    op = s.get("order_parameter")
    if op:
        head += (f"\n    order parameter {op['initial']:.2f} -> {op['final']:.2f} % "
                 f"(floor {op['floor']:.2f} %)")
    if s.get("run_dir"):
        head += f"\n    run directory {s['run_dir']} (psph plot draws it)"
    if s.get("reused"):
        head += "\n    (already done: reused; --force reruns)"
    return head


@app.command()
@_guard
def run(config: Path = typer.Argument(..., help="case config YAML"),
        scheme: list[str] = typer.Option([], "--scheme", help="run only these schemes"),
        set_: list[str] = typer.Option([], "--set", help="override KEY=VALUE (YAML value)"),
        results: Path = typer.Option(None, "--results", help="results root (default results/)"),
        force: bool = typer.Option(False, "--force", help="rerun even if DONE"),
        json_out: bool = typer.Option(False, "--json", help="one JSON object per run on stdout"),
        quiet: bool = typer.Option(False, "--quiet", help="no progress output")) -> None:
    """Run the case for each scheme it lists (or those named)."""
    from psph_bench import config as config_mod
    from psph_bench.progress import Progress
    from psph_bench.runner import results_root, run_one

    cfg = config_mod.load(config, set_)
    names = _schemes_for(cfg, scheme, str(config))
    root = results_root(results)
    for name in names:
        with Progress(f"{cfg['_name']}/{name}", quiet=quiet) as bar:
            summary = run_one(cfg, name, root, force=force, progress=bar.update)
        if json_out:
            typer.echo(json.dumps(summary))
        else:
            typer.echo(_format_summary(summary))


@app.command()
@_guard
def sweep(config: Path = typer.Argument(None, help="a sweep YAML (configs/sweeps/) or a case config"),
          neighbours: str = typer.Option(None, "--neighbours", help="A..B[:STEP] neighbour counts"),
          scheme: list[str] = typer.Option([], "--scheme", help="only these schemes"),
          set_: list[str] = typer.Option([], "--set", help="override KEY=VALUE"),
          workers: int = typer.Option(None, "--workers", help="local worker processes (default: cores)"),
          scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler address"),
          results: Path = typer.Option(None, "--results", help="results root"),
          json_out: bool = typer.Option(False, "--json", help="print one JSON object at the end"),
          quiet: bool = typer.Option(False, "--quiet", help="no progress output")) -> None:
    """Expand a grid into runs, run those not done, write the sweep index."""
    from psph_bench.runner import results_root
    from psph_bench.sweep import run_sweep

    if config is None and neighbours is None:
        raise ConfigError("psph sweep", None, "give a sweep CONFIG or --neighbours A..B")
    root = results_root(results)
    try:
        out = run_sweep(config, neighbours=neighbours, schemes=scheme, overrides=set_,
                        workers=workers, scheduler=scheduler, root=root, quiet=quiet)
    except KeyboardInterrupt:
        typer.echo("interrupted: finished runs are kept; rerun the same command to finish "
                   "the rest", err=True)
        raise typer.Exit(130) from None
    if json_out:
        typer.echo(json.dumps(out))
    else:
        state = "complete" if out.get("complete", True) else "INCOMPLETE"
        typer.echo(f"sweep {out['name']} ({state}): {out['runs']} runs, {out['ran']} ran, "
                   f"{out['skipped']} already done, {out['failed']} failed -> {out['index']}")
    if out["failed"]:
        raise typer.Exit(1)


@app.command()
@_guard
def report(results: Path = typer.Option(None, "--results", help="results root"),
           run_missing: bool = typer.Option(False, "--run-missing", help="run what is missing first"),
           full: bool = typer.Option(False, "--full", help="include the fine sweeps and studies"),
           workers: int = typer.Option(None, "--workers", help="local worker processes"),
           quiet: bool = typer.Option(False, "--quiet", help="no progress output")) -> None:
    """Regenerate Tables 1-6, the figures and REPORT.md from runs on disk."""
    from psph_bench.report import build_report
    from psph_bench.runner import results_root

    root = results_root(results)
    missing = build_report(root, run_missing=run_missing, full=full, workers=workers, quiet=quiet)
    if missing:
        typer.echo("error: runs the report needs are missing (nothing was overwritten); "
                   "rerun with --run-missing:", err=True)
        for m in missing:
            typer.echo(f"  {m}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    typer.echo(f"report written to {root / 'REPORT.md'}")


@app.command()
@_guard
def score(files: list[Path] = typer.Argument(..., help="snapshots: the suite's, SWIFT's, PySPH's (hdf5, npz)"),
          case: Path = typer.Option(..., "--case", help="the case config to score against"),
          set_: list[str] = typer.Option([], "--set", help="override KEY=VALUE of the case"),
          json_out: bool = typer.Option(False, "--json", help="one JSON object per file")) -> None:
    """Score other codes' snapshots with the suite's metrics, against the case's
    exact solution at each snapshot's time, in the case's window."""
    from psph_bench.peers import score as score_mod

    results = score_mod.score_files(files, case, set_)
    typer.echo(score_mod.format_json(results) if json_out else score_mod.format_table(results))

def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
