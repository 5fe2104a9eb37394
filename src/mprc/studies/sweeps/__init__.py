"""Sweeps and Monte Carlo over configuration and scenario fields: ``mprc.sweep(spec)`` and ``mprc sweep``.

    import mprc
    result = mprc.sweep("robust.toml", workers=2, out="mprc-out/sweep")   # or a dict, or a Spec
    result.table                  # one row per run: the varied values, the metrics, the seed
    result.summary                # fraction settled, suppression percentiles, the worst points

The spec (`mprc.studies.sweeps.spec`) names a base configuration and scenario, the varied fields, the
plan (`mprc.studies.sweeps.sampling`) and the metrics (`mprc.studies.sweeps.metrics`); the runs go in chunks to
this process, a local process pool or a Dask cluster (`mprc.studies.sweeps.execute`), and each finished
chunk is written at once (`mprc.studies.sweeps.store`), so an interrupted sweep resumes.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mprc.errors import InputError
from mprc.studies.sweeps.spec import Spec, load_spec, parse_spec
from mprc.studies.sweeps.studies import STUDIES, study

__all__ = ["sweep", "SweepResult", "Spec", "load_spec", "parse_spec", "study", "STUDIES", "OUTPUTS"]

#: the files a sweep writes beside its chunks, together at its end
OUTPUTS = (
    "results.parquet",
    "summary.json",
    "report.html",
    "suppression_hist.png",
    "verdict_map.png",
    "suppression_map.png",
)


@dataclass
class SweepResult:
    """The rows of a sweep and what they say.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per point: ``point`` (its index in the plan), ``seed``, ``chunk``, one column
        per varied field (named by its key), ``status`` (``ok`` or ``failed``, with ``error``),
        the metrics (``verdict``, ``error_pp_rad_s``, ``speed_pp_rad_s``,
        ``max_tracking_error_rad_s``, ``saturated_voltage``, ``saturated_current``,
        ``amplitude_rad_s_NAME``), the same of the PI reference with ``pi_`` in front, and
        ``suppression_dB_NAME`` = 20 log10(PI / MPRC amplitude).
    summary : dict
        `mprc.studies.sweeps.metrics.summarize`: fraction settled, suppression percentiles, worst points.
    spec : Spec
    files : dict of str -> Path
        What was written (empty without ``out``).
    """

    table: Any
    summary: dict
    spec: Spec
    files: dict = field(default_factory=dict)

    def to_pandas(self):
        """The results table (a pandas DataFrame)."""
        return self.table

    def __repr__(self) -> str:
        s = self.summary
        supp = ", ".join(f"{k} p5 {v['p5']:.1f} dB" for k, v in s["suppression_dB"].items())
        settled = f"{100 * s['fraction_settled']:.1f} % settled" if s["ran"] else "nothing ran"
        return (
            f"<SweepResult {s['ran']} of {s['points']} points ({self.spec.sampling_method}), {settled}"
            f"{', ' + supp if supp else ''}{', ' + str(s['failed']) + ' failed' if s['failed'] else ''}>"
        )

    def _repr_html_(self) -> str:
        """For notebooks: the summary tables and the first rows of the table."""
        from mprc.studies.sweeps.report import summary_tables

        head = self.table.head(10)._repr_html_() if hasattr(self.table, "_repr_html_") else ""
        return "".join(t.html() for t in summary_tables(self.summary, self.spec, self.spec.goal_dB)) + head


def _as_spec(spec) -> Spec:
    if isinstance(spec, Spec):
        return spec
    if isinstance(spec, dict):
        return parse_spec(json.loads(json.dumps(spec)))
    if isinstance(spec, (str, Path)):
        if str(spec) in STUDIES:
            return study(str(spec))
        return load_spec(spec)
    raise InputError(
        f"spec = {spec!r} is invalid: expected a Spec, a dict of spec tables, a TOML file or a study name"
    )


def sweep(
    spec,
    workers: int | None = None,
    dask: str | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool | None = None,
    yes: bool = False,
) -> SweepResult:
    """Run a sweep.

    Parameters
    ----------
    spec : Spec, dict, path or str
        The specification: a `Spec`, the tables of a spec file as a dict, a TOML file, or the
        name of a built-in study (``"robustness"``).
    workers : int, optional
        Processes; default all cores. 1 runs in this process.
    dask : str, optional
        ``"local"``: a new `distributed.LocalCluster` of ``workers`` processes; else the address
        of a running scheduler (``tcp://HOST:PORT``). Needs ``pip install 'mprc[dask]'``.
    out : path, optional
        Results folder: each finished chunk at once as ``chunks/chunk-NNNNN.parquet``, and at the
        end (together) ``results.parquet``, ``summary.json``, the figures and ``report.html``.
        None: nothing is written.
    resume : bool
        Continue the sweep in ``out``: run only the chunks it lacks (the spec must be the same).
    force : bool
        Start again in an ``out`` that holds another sweep's results (they go).
    progress : bool, optional
        A progress bar (runs per second, time left) on stderr; default when stderr is a terminal.
    yes : bool
        Run even when the plan takes more than ``plan.max_runs`` simulations.

    Returns
    -------
    SweepResult
        The rows and the summary. ``summary["completed"]`` is False when Ctrl-C (inside a
        command) or a lost worker left points out; ``--resume`` runs them.
    """
    from mprc.studies.sweeps.sampling import check_plan_size, check_size, plan_points, run_count

    spec = _as_spec(spec)
    check_plan_size(spec, yes)  # from the spec's numbers: before any point is built or pandas loads
    from mprc.interrupts import active_interrupt_flag
    from mprc.errors import optional_import
    from mprc.studies.sweeps.execute import check_points, chunk_tasks, connect, execute
    from mprc.workers import workers_count
    from mprc.studies.sweeps.metrics import harmonic_name, summarize
    from mprc.studies.sweeps.store import Store

    pd = optional_import("pandas", "sweep")
    points = plan_points(spec)
    check_size(spec, points, yes)
    check_points(spec, points)
    tasks = chunk_tasks(spec, points)
    store = Store(out, spec, len(tasks), resume, force) if out is not None else None
    workers = workers_count(workers)
    client = connect(dask, workers) if dask else None  # an unreachable scheduler stops here
    try:
        done = set()
        if store is not None:
            store.open()
            done = store.done()
        todo = [t for t in tasks if t.chunk not in done]
        runs = {t.chunk: run_count(spec, [p for _, p in t.points]) for t in tasks}
        bar = _bar(sum(runs.values()), sum(runs[c] for c in done), progress)
        rows, lost = [], []
        try:
            for task, got in execute(todo, workers, client):
                if isinstance(got, BaseException):
                    lost.append(f"chunk {task.chunk}: {type(got).__name__}: {got}")
                    continue
                if store is not None:
                    store.write(task.chunk, got)
                else:
                    rows += got
                if bar:
                    bar.update(runs[task.chunk])
        finally:
            if bar:
                bar.close()
    finally:
        if client is not None:
            client[0].close()
            if client[1] is not None:
                client[1].close()
    table = (
        store.read()
        if store is not None
        else (
            pd.DataFrame(rows).sort_values("point").reset_index(drop=True)
            if rows
            else pd.DataFrame({"point": [], "status": []})
        )
    )
    names = [harmonic_name(h) for h in spec.harmonics]
    summary = summarize(table, spec, names, len(points))
    flag = active_interrupt_flag()
    summary |= {"interrupted": bool(flag), "lost_chunks": lost, "fingerprint": spec.fingerprint()}
    result = SweepResult(table, summary, spec)
    if out is not None:
        result.files = _write_outputs(result, Path(out), names)
    return result


def _write_outputs(result: SweepResult, out: Path, names) -> dict[str, Path]:
    from mprc.outputs import Staging
    from mprc.studies.sweeps.report import figures, report_html

    goal = result.spec.goal_dB
    with Staging(out, OUTPUTS) as stage:
        result.table.to_parquet(stage.path / "results.parquet", index=False)
        (stage.path / "summary.json").write_text(
            json.dumps(_finite(result.summary), indent=1, default=_json_default)
        )
        figs = figures(result.table, result.spec, names, stage.path)
        (stage.path / "report.html").write_text(report_html(result.summary, result.spec, figs, goal))
        files = stage.commit()
    return {p.stem: p for p in files}


def _finite(data):
    """``data`` with NaN as None (JSON has no NaN)."""
    if isinstance(data, dict):
        return {k: _finite(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_finite(v) for v in data]
    if isinstance(data, float) and math.isnan(data):
        return None
    return data


def _json_default(v):
    if hasattr(v, "item"):
        return v.item()
    if isinstance(v, float) and math.isnan(v):
        return None
    return str(v)


def _bar(total: int, initial: int, progress: bool | None):
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", desc="sweep", file=sys.stderr, smoothing=0.1)
