"""The ``psph`` command line (docs/cli.md): list, exact, run, sweep, report, plot, score.

Bad input raises :class:`~psph_bench.errors.ConfigError` anywhere below;
:func:`_guard` turns it into one line on stderr and exit code 2, before any
run directory exists. Anything unclassified propagates (exit 1: a bug).

Paths given on the command line are relative to the current directory; the
results root defaults to the repository's ``results/`` inside the repository
and to ``./results`` elsewhere (:func:`psph_bench.runner.default_results_root`).
Every command checks its arguments before it writes anything, and creates
no results folder for a command it refuses.

The commands import the suite's modules inside their functions on purpose:
``psph --help``, ``--version`` and ``list`` then start without importing
numba and the compiled schemes.
"""

# lazy imports: the commands import the suite inside their functions so that `psph --help`,
# `--version` and `list` start without numba and the compiled schemes.
from __future__ import annotations

import json
import math
import sys
from functools import wraps
from pathlib import Path

import typer

from psph_bench import __version__
from psph_bench.errors import ConfigError

EXIT_BAD_INPUT = 2
EXIT_CODES = ("Exit codes: 0 success (every run finished, whatever its status); "
              "1 a crash the suite did not classify (a bug); 2 bad input (one message, "
              "nothing written); 130 interrupted.")


def _epilog(example: str) -> str:
    """Each command's help ends with one example and the exit codes."""
    return f"Example: {example}\n\n{EXIT_CODES}"


app = typer.Typer(add_completion=False, invoke_without_command=True,
                  rich_markup_mode=None, context_settings={"help_option_names": ["-h", "--help"]},
                  help="psph-bench: SPH schemes (MPM, GSPH, P-SPH) against exact solutions.",
                  epilog=_epilog("psph run configs/sod.yaml --scheme mpm"))


def _version(value: bool) -> None:
    if value:
        typer.echo(f"psph-bench {__version__}")
        raise typer.Exit(0)


@app.callback()
def main_callback(ctx: typer.Context,
                  version: bool = typer.Option(False, "--version", callback=_version,
                                               is_eager=True, help="print the version and exit")
                  ) -> None:
    """psph-bench: SPH schemes (MPM, GSPH, P-SPH) against exact solutions."""
    if ctx.invoked_subcommand is None:  # bare `psph`: the help, exit 0
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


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


@app.command("list", epilog=_epilog("psph list --keys"))
def list_cmd(keys: bool = typer.Option(False, "--keys/--no-keys",
                                       help="also every configuration key: default and range")
             ) -> None:
    """The schemes, cases and configs the suite knows."""
    from psph_bench import config as config_mod
    from psph_bench.cases import CASES
    from psph_bench.schemes import SCHEMES

    config_dir = config_mod.CONFIG_DIR
    typer.echo("schemes:")
    for name, s in SCHEMES.items():
        typer.echo(f"  {name:6s} {s.LABEL:6s} {s.PAPER}")
    typer.echo("cases:")
    for name, c in CASES.items():
        typer.echo(f"  {name:9s} {c.DESCRIPTION}")
    typer.echo("configs (psph run CONFIG):")
    for p in sorted(config_dir.glob("*.yaml")):
        if p.name in config_mod.NOT_CASES:  # the schema and the paper's values, not cases
            continue
        typer.echo(f"  {p.relative_to(config_dir.parent)}")
    typer.echo("sweeps (psph sweep CONFIG):")
    for p in sorted((config_dir / "sweeps").glob("*.yaml")):
        typer.echo(f"  {p.relative_to(config_dir.parent)}")
    if keys:
        spec = config_mod.schema()
        typer.echo(f"keys ({config_mod.DEFAULTS_PATH.relative_to(config_dir.parent)}; "
                   "--set KEY=VALUE):")
        for key, default in config_mod.flatten(config_mod.defaults(), ".").items():
            rule = spec.get(key)
            shown = ("one of " + ", ".join(map(str, rule)) if isinstance(rule, tuple)
                     else rule or "")
            typer.echo(f"  {key:28s} {json.dumps(default):24s} {shown}")


#: psph exact's largest profile: far finer than any run's particles, and a
#: few tens of MB of JSON.
MAX_EXACT_POINTS = 1_000_000


@app.command(epilog=_epilog("psph exact configs/sod.yaml --points 5 --json"))
@_guard
def exact(config: Path = typer.Argument(..., metavar="CONFIG", help="a riemann-case config"),
          points: int = typer.Option(11, "--points", metavar="N",
                                     help="profile points over the domain"),
          json_out: bool = typer.Option(False, "--json/--no-json", help="print one JSON object"),
          set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE",
                                         help="override a config key (repeatable)"),
          plot: Path = typer.Option(None, "--plot", metavar="FILE",
                                    help="also draw ρ, u, P, e to this file (.png, .pdf, .svg)"),
          ) -> None:
    """The exact solution of a Riemann-problem case at t_end."""
    from psph_bench import config as config_mod
    from psph_bench.cases import shock_tube
    from psph_bench.errors import Infeasible
    from psph_bench.exact.riemann import exact_json

    if not 2 <= points <= MAX_EXACT_POINTS:  # 1e8 points would print gigabytes of JSON
        raise ConfigError("--points", None, f"must be in [2, {MAX_EXACT_POINTS}], got {points}")
    if plot is not None:
        _check_figure_path(plot, "--plot")
    cfg = config_mod.load(config, set_)
    if cfg["case"] != "riemann":
        raise ConfigError(str(config), "case", "psph exact needs a riemann case")
    try:
        sol = shock_tube.exact(cfg)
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
    if path.is_dir():
        raise ConfigError(option, None, f"'{path}' is a directory (give a file name)")
    if not path.parent.is_dir():
        what = "is a file, not a directory" if path.parent.exists() else "does not exist"
        raise ConfigError(option, None, f"'{path}': directory '{path.parent}' {what}")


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
    from psph_bench.cases import shock_tube

    _check_figure_path(path, "--plot")
    fig = figures.fig_exact(sol, cfg["t_end"], cfg["x0"], cfg["domain"], shock_tube.window(cfg),
                            cfg["_name"])
    _write_figure(fig, path, "--plot")


@app.command(epilog=_epilog("psph plot results/runs/sod/mpm/<hash> --out sod_mpm.png (the run "
                            "directory psph run prints; several runs of one problem are drawn "
                            "side by side)"))
@_guard
def plot(runs: list[Path] = typer.Argument(..., metavar="RUN_DIR...",
                                           help="completed run directories"),
         out: Path = typer.Option(Path("psph_plot.png"), "--out", metavar="FILE",
                                  help="figure file (.png, .pdf, .svg)")) -> None:
    """Draw finished runs: a riemann run against its exact solution, a settling
    run's start and settled state, a scene run against its exact answer (Gresho
    v_phi(r), rho(r), P(r); Sedov rho(r); Noh rho(r); density maps of the
    square and of Kelvin-Helmholtz, with its mode amplitude against linear
    theory; the Taylor-Green amplitude's decay); several runs of one problem
    side by side."""
    from psph_bench import plot as plot_mod

    for p in runs:
        if not p.exists():
            raise ConfigError(str(p), None, "the path does not exist (give a run directory: "
                              "results/runs/<config>/<scheme>/<hash>)")
        if not p.is_dir():
            raise ConfigError(str(p), None, "is not a directory (give a run directory: "
                              "results/runs/<config>/<scheme>/<hash>)")
    _check_figure_path(out, "--out")
    fig = plot_mod.figure([plot_mod.load(p) for p in runs])
    _write_figure(fig, out, "--out")
    typer.echo(f"wrote {out}")


def _schemes_for(cfg: dict, names: list[str], source: str) -> list[str]:
    from psph_bench.schemes import SCHEMES
    from psph_bench.sweeps.schema import check_scheme

    if not names:
        return list(cfg["schemes"])
    for n in names:
        check_scheme(n, set(SCHEMES), "--scheme", None)
        if n not in cfg["neighbours"]:
            raise ConfigError(source, "neighbours", f"no target neighbour count for '{n}'")
    return names


UNDEFINED = "n/a"


def fmt(value, spec: str) -> str:
    """``value`` formatted with ``spec``, or "n/a" where it is undefined (None,
    NaN, inf or missing: r2 of a flat profile, a width with nothing to fit)."""
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return UNDEFINED
    if not math.isfinite(value):
        return UNDEFINED
    return format(value, spec)


def _format_summary(s: dict) -> str:
    head = (f"{s['config']}/{s['scheme']}: {s['status']} ({s['status_reason']}); "
            f"N={s['n_particles']}, {s['steps']} steps, loop {fmt(s.get('wall_s'), '.3g')} s, "
            f"compile {fmt(s.get('compile_s'), '.3g')} s")
    m = s.get("metrics")
    if m and "r2_rho" in m:
        head += (f"\n    L1 rho {fmt(m.get('l1_rho'), '.4g')}  L1 u {fmt(m.get('l1_u'), '.4g')}  "
                 f"r2 rho {fmt(m.get('r2_rho'), '.4f')}  r2 u {fmt(m.get('r2_u'), '.4f')}")
    elif m:  # a scene: its scalar metrics, as named in --json
        head += "\n    " + "  ".join(
            f"{k} {fmt(v, '.4g')}" for k, v in m.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool))
    op = s.get("order_parameter")
    if op:
        head += (f"\n    order parameter {fmt(op.get('initial'), '.2f')} -> "
                 f"{fmt(op.get('final'), '.2f')} % (floor {fmt(op.get('floor'), '.2f')} %)")
    if s.get("run_dir"):
        head += f"\n    run directory {s['run_dir']} (psph plot draws it)"
    if s.get("reused"):
        head += "\n    (already done: reused; --force reruns)"
    return head


RESULTS_HELP = ("results root (default: the repository's results/ inside the repository, "
                "./results elsewhere)")
SCHEME_HELP = "only this scheme (repeatable: --scheme mpm --scheme gsph)"
SET_HELP = "override a config key, YAML value (repeatable: --set particles.n=400)"


def _results_dir(raw: str | None) -> Path | None:
    """``--results`` as a path; an empty one is refused. Read as a Path by the
    option itself, "" became "." and wrote runs into the current directory."""
    if raw is None:
        return None
    if not raw.strip():
        raise ConfigError("--results", None, "is empty (give a directory, or leave the "
                          "option out for the default results root)")
    return Path(raw)


def _strict_json(obj) -> str:
    """JSON with every undefined number as null (never NaN or Infinity)."""
    from psph_bench.runner import jsonable

    return json.dumps(jsonable(obj), allow_nan=False)


@app.command(epilog=_epilog("psph run configs/sod.yaml --scheme mpm --set particles.n=400"))
@_guard
def run(config: Path = typer.Argument(..., metavar="CONFIG", help="case config YAML (relative to the current "
                                      "directory; psph list names the presets)"),
        scheme: list[str] = typer.Option([], "--scheme", metavar="NAME", help=SCHEME_HELP),
        set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE", help=SET_HELP),
        results: str = typer.Option(None, "--results", metavar="DIR", help=RESULTS_HELP),
        force: bool = typer.Option(False, "--force/--no-force", help="rerun even if DONE"),
        json_out: bool = typer.Option(False, "--json/--no-json",
                                      help="one JSON object per run on stdout"),
        quiet: bool = typer.Option(False, "--quiet/--no-quiet", help="no progress output")
        ) -> None:
    """Run the case for each scheme it lists (or those named)."""
    from psph_bench import config as config_mod
    from psph_bench.progress import Progress
    from psph_bench.resources import check_memory, check_tree
    from psph_bench.runner import results_root, run_dir_for, run_one

    cfg = config_mod.load(config, set_, schemes=scheme or None)
    names = _schemes_for(cfg, scheme, str(config))
    # the need follows particles.n and the neighbour counts: name whoever set them
    sized = any(o.split("=", 1)[0].strip().startswith(("particles", "neighbours")) for o in set_)
    check_memory(cfg, names, "--set" if sized else str(config))
    root = results_root(_results_dir(results))
    check_tree(root, dirs=[run_dir_for(cfg, n, root)[0] for n in names])
    finished: list[str] = []
    for name in names:
        try:
            with Progress(f"{cfg['_name']}/{name}", quiet=quiet) as bar:
                summary = run_one(cfg, name, root, force=force, progress=bar.update)
        except KeyboardInterrupt:
            run_dir = run_dir_for(cfg, name, root)[0]
            kept = (f"kept the finished runs: {', '.join(finished)}" if finished
                    else "no run had finished")
            typer.echo(f"interrupted during {cfg['_name']}/{name}: {kept}; {run_dir} has no "
                       "DONE, so it is incomplete and is redone by the same command",
                       err=True)
            raise typer.Exit(130) from None
        finished.append(f"{cfg['_name']}/{name} ({summary['run_dir']})")
        if json_out:
            typer.echo(_strict_json(summary))
        else:
            typer.echo(_format_summary(summary))


NEIGHBOURS_HELP = ("neighbour counts to sweep: A..B (inclusive, about 12 log-spaced counts), "
                   "A..B:STEP (every STEP-th count from A), A..B/N (N log-spaced counts); "
                   "default: none (the sweep file's grid). Without CONFIG it sweeps the "
                   "settling case over every scheme")


@app.command(epilog=_epilog("psph sweep configs/sweeps/neighbours.yaml --workers 2"))
@_guard
def sweep(config: Path = typer.Argument(None, metavar="CONFIG", help="a sweep YAML (configs/sweeps/) or a case config"),
          neighbours: str = typer.Option(None, "--neighbours", metavar="A..B[:STEP|/N]",
                                         help=NEIGHBOURS_HELP),
          scheme: list[str] = typer.Option([], "--scheme", metavar="NAME", help=SCHEME_HELP),
          set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE", help=SET_HELP),
          workers: int = typer.Option(None, "--workers", metavar="N",
                                      help="local worker processes (default: cores)"),
          scheduler: str = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                        help="Dask scheduler address (tcp://host:8786)"),
          results: str = typer.Option(None, "--results", metavar="DIR", help=RESULTS_HELP),
          json_out: bool = typer.Option(False, "--json/--no-json",
                                        help="print one JSON object at the end"),
          quiet: bool = typer.Option(False, "--quiet/--no-quiet", help="no progress output")
          ) -> None:
    """Expand a grid into runs, run those not done, write the sweep index."""
    from psph_bench.sweeps import run_sweep

    if config is None and neighbours is None:
        raise ConfigError("psph sweep", None, "give a sweep CONFIG or --neighbours A..B")
    if config is not None and not config.is_file():
        from psph_bench.config import load_yaml  # lazy: see the module docstring

        load_yaml(config)  # the same message as psph run's (not found, a directory)
    # run_sweep checks --workers/--scheduler and the whole sweep, and creates
    # the results root only once all of it is valid.
    try:
        out = run_sweep(config, neighbours=neighbours, schemes=scheme, overrides=set_,
                        workers=workers, scheduler=scheduler, root=_results_dir(results),
                        quiet=quiet)
    except KeyboardInterrupt:
        typer.echo("interrupted: finished runs are kept; rerun the same command to finish "
                   "the rest", err=True)
        raise typer.Exit(130) from None
    if json_out:
        typer.echo(_strict_json(out))
    else:
        state = "complete" if out.get("complete", True) else "INCOMPLETE"
        if not out.get("complete", True) and out.get("pending"):
            # Say why: a --scheme run of a sweep leaves the other schemes' runs to do.
            mine_done = out["ran"] + out["skipped"] == out["runs"] and not out["failed"]
            why = ", those of the schemes --scheme did not pick" if scheme and mine_done else ""
            state += f": {out['pending']} of its {out['expected']} runs not done{why}"
        typer.echo(f"sweep {out['name']} ({state}): {out['runs']} runs, {out['ran']} ran, "
                   f"{out['skipped']} already done, {out['failed']} failed -> {out['index']}")
    if out["failed"]:
        raise typer.Exit(1)


@app.command(epilog=_epilog("psph report --run-missing --workers 2"))
@_guard
def report(results: str = typer.Option(None, "--results", metavar="DIR", help=RESULTS_HELP),
           run_missing: bool = typer.Option(False, "--run-missing/--no-run-missing",
                                            help="run what is missing first"),
           full: bool = typer.Option(False, "--full/--no-full",
                                     help="include the fine sweeps and studies"),
           workers: int = typer.Option(None, "--workers", metavar="N",
                                       help="local worker processes (default: cores)"),
           quiet: bool = typer.Option(False, "--quiet/--no-quiet", help="no progress output")
           ) -> None:
    """Regenerate Tables 1-6, the figures and REPORT.md from runs on disk."""
    from psph_bench.report import build_report  # lazy: see the module docstring
    from psph_bench.runner import results_root  # lazy: see the module docstring
    from psph_bench.sweeps.execute import check_workers

    check_workers(workers, None)
    root = results_root(_results_dir(results))  # checked writable, created only when written
    try:
        missing = build_report(root, run_missing=run_missing, full=full, workers=workers,
                               quiet=quiet)
    except KeyboardInterrupt:
        typer.echo("interrupted: finished runs are kept (each with its DONE); the report's "
                   "tables, figures and REPORT.md are written only once every run is done; "
                   "rerun the same command to finish the rest", err=True)
        raise typer.Exit(130) from None
    if missing:
        typer.echo("error: runs the report needs are missing (nothing was overwritten); "
                   "rerun with --run-missing:", err=True)
        for m in missing:
            typer.echo(f"  {m}", err=True)  # each command carries the --results it needs
        raise typer.Exit(EXIT_BAD_INPUT)
    typer.echo(f"report written to {root / 'REPORT.md'}")


@app.command(epilog=_epilog("psph score tests/data/pysph_sod_mpm_nl40.hdf5 --case configs/peers/pysph_sod.yaml"))
@_guard
def score(files: list[Path] = typer.Argument(..., metavar="FILE...",
                                             help="snapshots: the suite's, SWIFT's, PySPH's (hdf5, npz), "
                                                  "JAX-SPH's; for kelvin_helmholtz one run's series"),
          case: Path = typer.Option(..., "--case", metavar="CONFIG",
                                    help="the case config to score against"),
          set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE", help=SET_HELP),
          json_out: bool = typer.Option(False, "--json/--no-json",
                                        help="one JSON object per file (per series)")) -> None:
    """Score other codes' snapshots with the suite's metrics, against the case's
    exact solution at each snapshot's time, in the case's window. A
    Kelvin-Helmholtz case scores all its files together, as one run's series
    (the growth rate is a fit over time)."""
    from psph_bench.peers import score as score_mod

    results = score_mod.score_files(files, case, set_)
    typer.echo(score_mod.format_json(results) if json_out else score_mod.format_table(results))


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
