"""Sweeps: a grid of runs, executed where not done, indexed in one table (docs/outputs.md, "Sweeps").

A sweep is described by a sweep YAML (``configs/sweeps/*.yaml``) or built
from the command line (``psph sweep --neighbours A..B`` sweeps the settling
case over every scheme, P-SPH in both ``psph.eps_unit`` readings; ``psph
sweep CASE.yaml --neighbours A..B`` sweeps that case). The modules, in the
order of the work:

* :mod:`.ranges`     range syntax (``A..B``, ``A..B:STEP``, ``A..B/N``; :data:`RANGE_HELP`)
* :mod:`.schema`     the sweep file's keys (one table that checks and documents), :func:`load_sweep`
* :mod:`.expand`     every point resolved with config.load before anything runs
* :mod:`.stability`  :func:`stable_range` and the refinement of its edges
* :mod:`.index`      ``index.csv`` and ``sweep.json``
* :mod:`.execute`    one executor (local pool, Dask, this process) for sweeps and the report
* :mod:`.progress`   one progress display for many runs
* :mod:`.driver`     :func:`run_sweep` and :func:`collect`

No module of this package imports numba at module level, and none is part
of the run hash (``psph_bench.PRESENTATION``).
"""

from __future__ import annotations

from psph_bench.sweeps.driver import collect, run_sweep
from psph_bench.sweeps.execute import Executor, RunResult, RunTask, run_task, run_tasks
from psph_bench.sweeps.expand import Point, expand
from psph_bench.sweeps.index import index_path
from psph_bench.sweeps.progress import RunsProgress
from psph_bench.sweeps.ranges import RANGE_FORMS, RANGE_HELP, parse_range
from psph_bench.sweeps.schema import KEYS, Sweep, load_sweep, schema_text
from psph_bench.sweeps.stability import refinement_candidates, stable_range

__all__ = [
    "KEYS",
    "RANGE_FORMS",
    "RANGE_HELP",
    "Executor",
    "Point",
    "RunResult",
    "RunTask",
    "RunsProgress",
    "Sweep",
    "collect",
    "expand",
    "index_path",
    "load_sweep",
    "parse_range",
    "refinement_candidates",
    "run_sweep",
    "run_task",
    "run_tasks",
    "schema_text",
    "stable_range",
]
