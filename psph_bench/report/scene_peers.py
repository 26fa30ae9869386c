"""A scene study's comparison with PySPH run here (``make peers``).

PySPH 1.0b2's own example of a scene (or, for Gresho and the square, which
it does not ship, its schemes on the suite's start) is run by ``make peers``
and scored by ``psph score`` with the case's analysis. Here those runs become
rows of the scene's table (:func:`peer_rows`, not judged), lines that set
each measured value beside the quoted anchor it repeats, and verdicts on the
suite's runs against the measured values (:func:`peer_verdict_lines`, a tally
of their own, apart from the quoted anchors').
"""

from __future__ import annotations

from psph_bench import peers
from psph_bench.report.gathering import Gathered, path_under
from psph_bench.report.model import extra_fmt
from psph_bench.report.plan import NO_RESULT
from psph_bench.report.scene_model import (
    VERDICT_WORDS,
    Scene,
    exact_of,
    judge,
    lattice_label,
    metrics_of,
    scene_specs,
    value_of,
    verdict_text,
)


def peer_results(root) -> dict[str, dict]:
    """PySPH's ``make peers`` runs under the results root, by case/setting
    (read once per scene study, which hands it to its rows, verdicts and ladder)."""
    return {f"{r['case']}/{r['setting']}": r for r in peers.results(root)
            if r["code"] == "pysph"}


def peer_rows(sc: Scene, done: dict, root) -> tuple[list[dict], list[str]]:
    """The rows of PySPH's own example run by ``make peers`` (scored by
    ``psph score`` with the case's analysis), and a line per anchor that such
    a run repeats: its measured values beside the quoted, then a line per
    other row with what its score noted. ``done``: :func:`peer_results` of
    the results ``root``."""
    recs, lines, row_notes = [], [], []
    anchored = {a.peer for a in sc.anchors}
    for row in sc.peers:
        r = done.get(row.run)
        if r is None:
            continue
        m = r.get("metrics") or {}
        # A failed run has no count; "—" keeps the column integral (a None
        # would make pandas print every count as a float).
        rec = {"setting": row.label, "N": r.get("n_particles") or "—",
               "status": "peer run" if r["status"] == "done" else f"peer run {r['status']}"}
        for mt in sc.metrics:
            rec[mt.label] = value_of(m.get(mt.key))
        rec["wall s"] = r.get("wall_s")
        rec["PySPH anchor (quoted)"] = None
        rec["verdict"] = ("PySPH 1.0b2, run here (not judged)" if r["status"] == "done" else
                          f"PySPH failed here: {r.get('reason') or 'see its log.txt'}")
        rec["summary"] = path_under(r["score_file"], root)
        recs.append(rec)
        notes = _score_notes(r)
        # An anchor's run says its notes in the anchor's line; another row's
        # notes follow those lines: why a cell of it may be empty (a vortex lost).
        if notes and row.run not in anchored:
            row_notes.append(f"{row.label} ({path_under(r['score_file'], root)}): the score "
                             "notes: " + "; ".join(notes) + ".")
    for a in sc.anchors:
        r = done.get(a.peer) if a.peer else None
        if r is None or r["status"] != "done":
            continue
        m = r.get("metrics") or {}
        pairs = [f"{mt.label} {extra_fmt(value_of(m.get(mt.key)))} (quoted "
                 f"{extra_fmt(a.values[mt.key])})" for mt in sc.metrics if mt.key in a.values]
        notes = _score_notes(r)
        as_run = f" as {a.peer_setting}" if a.peer_setting else ""
        lines.append(f"{a.setting}, run here{as_run} by `make peers` and scored by "
                     f"`psph score` ({path_under(r['score_file'], root)}): " + "; ".join(pairs)
                     + ". The verdicts above are against the quoted values, as issue #15 "
                     "states them." + (" The score notes: " + "; ".join(notes) + "."
                                       if notes else ""))
    return recs, lines + row_notes


#: psph score's notes that say nothing about the comparison (every PySPH file
#: states no box; the square's order rule is the study's own premise).
_ROUTINE_NOTES = ("the file states no box", "dense particles taken by their order")


def _score_notes(r: dict) -> list[str]:
    """What ``psph score`` noted about a peer run's file, less the routine."""
    return [n for n in r.get("notes") or [] if not n.startswith(_ROUTINE_NOTES)]


def peer_verdict_lines(sc: Scene, g: Gathered, done: dict) -> tuple[list[str], dict]:
    """The suite's runs at an anchor's count judged against the values PySPH
    gave when run here (``make peers``), metric by metric, as the quoted
    anchors judge them, then those of a counterpart's variants and count
    against its run (``Scene.counterparts``), and their own tally (apart
    from the quoted one's)."""
    lines = []
    tally = dict.fromkeys(VERDICT_WORDS, 0)
    # (peer run, the suite's variants, their count, the metrics judged, whose
    # values they are, and the run's name in the line)
    against = [(a.peer, a.variants, a.n, tuple(a.values), "the measured PySPH", "PySPH")
               for a in sc.anchors if a.peer]
    for c in sc.counterparts:
        name = f"PySPH's {c.scheme}"
        against.append((c.peer, c.variants, c.n, c.metrics, name, name))
    for peer, variants, n, keys, whose, name in against:
        r = done.get(peer)
        if r is None or r["status"] != "done":
            continue
        pm = r.get("metrics") or {}
        for spec in scene_specs(sc, g):
            side = spec.side
            if side.n != n or side.variant not in variants:
                continue
            s = g.entries[spec.id].summary
            if s is None or s["status"] in NO_RESULT:
                continue
            m = metrics_of(g.entries[spec.id])
            judged = [mt for mt in sc.metrics
                      if mt.key in keys and value_of(pm.get(mt.key)) is not None]
            said = [verdict_text(mt, value_of(m.get(mt.key)), value_of(pm.get(mt.key)),
                                 exact_of(mt, m), whose) for mt in judged]
            for mt in judged:
                w = judge(mt, value_of(m.get(mt.key)), value_of(pm.get(mt.key)), exact_of(mt, m))
                if w in tally:
                    tally[w] += 1
            if said:
                lines.append(f"{spec.label} at {lattice_label(s.get('n_particles') or side.n)} "
                             f"against {name} as run here: " + "; ".join(said) + ".")
    return lines, tally
