"""Running a sweep's points: chunks of runs, in this process, in a local process pool or on a
Dask cluster; the same function runs every chunk whatever the backend."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from mprc.errors import InputError, optional_import
from mprc.interrupts import active_interrupt_flag
from mprc.controllers.schedule_choice import paper_schedules
from mprc.analysis.schedule_resolution import choose_schedules
from mprc.sim.result import Result
from mprc.config.schedules import load_schedules
from mprc.studies.sweeps.batch import Run, run_batch
from mprc.studies.sweeps.metrics import add_suppression, frequencies, harmonic_name, run_metrics
from mprc.sim.scenario import Scenario
from mprc.studies.sweeps.spec import Spec, is_controller_key
from mprc.workers import forkserver, quiet_worker

__all__ = ["Task", "chunk_tasks", "run_chunk", "run_points", "pi_scenario", "execute"]

#: times a chunk runs again in a new local pool after its worker died
POOL_RETRIES = 2
#: how long to try reaching a Dask scheduler before it is bad input [s]
DASK_CONNECT_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class Task:
    """One chunk of a sweep: the points it runs, ``(index, values)``, with their PI references."""

    chunk: int
    spec: Spec
    points: tuple[tuple[int, dict], ...]


def chunk_tasks(spec: Spec, points: list[dict]) -> list[Task]:
    """The chunks of ``points``: at least ``plan.chunk`` runs each, a point's PI reference in the
    chunk of every point that shares it (so that it runs once: points are grouped by it)."""
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(points):
        groups.setdefault(spec.reference_key(p), []).append(i)
    tasks, current = [], []
    for members in groups.values():
        current += members
        if len(current) >= spec.chunk:
            tasks.append(Task(len(tasks), spec, tuple((i, points[i]) for i in current)))
            current = []
    if current:
        tasks.append(Task(len(tasks), spec, tuple((i, points[i]) for i in current)))
    return tasks


def check_points(spec: Spec, points: list[dict]) -> None:
    """InputError naming the point and the key where a point's configuration or scenario is
    invalid (a normal distribution's tail below a field's range, say), before any simulation."""
    for i, values in enumerate(points):
        try:
            plant = spec.point_config(values)
            spec.controller_config(plant, values)
            frequencies(spec, spec.scenario_at(values))
        except InputError as exc:
            raise InputError(
                f"point {i} ({', '.join(f'{k} = {v!r}' for k, v in values.items())}): {exc}"
            ) from None


_SCHEDULES: dict[str, Any] = {}


def _schedules(spec: Spec, controller):
    """The schedules of ``spec.scenario.schedule`` for the controller's configuration (``auto``:
    designed on it, once per configuration in each process; left out: the ``[base] config``
    file's ``[schedules.*]`` tables and each other row's own, as `mprc simulate --config FILE`
    without --schedule runs them)."""
    choice = spec.scenario["schedule"]
    if choice is None and spec.base_file is not None:
        choice = spec.base_file
    # the paper's depend on the pole pairs and the bank only (built once: a Python object per resonator)
    key = json.dumps(
        ["paper", controller["motor.pole_pairs"], controller["resonator"]]
        if choice == "paper"
        else [choice, controller.as_dict()],
        sort_keys=True,
        default=str,
    )
    if key not in _SCHEDULES:
        if choice == "paper":
            _SCHEDULES[key] = paper_schedules(controller)
        elif choice == "auto":
            from mprc.analysis.auto_schedule import auto_schedules

            _SCHEDULES[key] = auto_schedules(controller)
        else:
            _SCHEDULES[key] = choose_schedules(
                controller, load_schedules(choice, controller) if choice else None
            )
    return _SCHEDULES[key]


def pi_scenario(scenario: Scenario) -> Scenario:
    """A point's scenario run by the PI cascade alone (method ``pi``): its PI reference (the PI cascade's own
    gains, which the ESO's loop replaces by its own, ``eso.controller_bandwidth_rad_s``)."""
    return dataclasses.replace(scenario, method="pi")


def run_points(spec: Spec, jobs: list[tuple[dict, Scenario]]) -> list[Result | Exception]:
    """The runs of ``jobs``, ``(values, scenario)`` each (the point's scenario, or its
    `pi_scenario` for the PI reference), in one call of the C kernel (`mprc.studies.sweeps.batch`): each
    a Result of its steady window at every tick, or the exception that stopped it."""
    runs: list[Run | Exception] = []
    plants, designs, schedules = {}, {}, {}  # built once a call: by the values they depend on (the C batch
    for values, scenario in jobs:  # then builds a design's C parameters once, `run_batch`)
        try:
            key = repr(tuple(values.items()))
            if key not in plants:
                plants[key] = spec.point_config(values)
            plant = plants[key]
            # with mismatch the design depends on the point's controller keys only, else it is the plant
            design_key = (
                repr(tuple((k, v) for k, v in values.items() if is_controller_key(k)))
                if spec.mismatch
                else key
            )
            if design_key not in designs:
                designs[design_key] = spec.controller_config(plant, values)
                schedules[design_key] = _schedules(spec, designs[design_key])
            design = designs[design_key] if spec.mismatch else plant
            runs.append(
                Run(
                    plant,
                    scenario,
                    schedules[design_key],
                    design if design is not plant else None,
                    spec.scenario["schedule"] == "paper",
                )
            )
        except Exception as exc:
            runs.append(exc)
    ready = [r for r in runs if isinstance(r, Run)]
    done = iter(run_batch(ready, spec.scenario["precision"]))
    return [next(done) if isinstance(r, Run) else r for r in runs]


def run_chunk(task: Task) -> list[dict]:
    """The rows of a chunk: one per point, its varied values, its metrics, its PI reference's
    (``pi_`` columns) and the suppression; a point that raises is a ``failed`` row with its error.
    Every run of the chunk goes to the C kernel in one call."""
    spec = task.spec
    names = [harmonic_name(h) for h in spec.harmonics]
    with_reference = (
        spec.with_reference
    )  # every compensation against its PI reference (unless plan.reference = false)
    jobs, references, rows, points = [], {}, [], []
    for index, values in task.points:
        row = {
            "point": index,
            "seed": spec.seed,
            "chunk": task.chunk,
            **values,
            "status": "ok",
            "error": None,
        }
        try:
            scenario = spec.scenario_at(values)
            freqs = frequencies(spec, scenario)
        except Exception as exc:
            points.append((row, values, exc, None))
            continue
        if with_reference and spec.reference_key(values) not in references:
            references[spec.reference_key(values)] = len(jobs)
            jobs.append((values, pi_scenario(scenario)))
        points.append((row, values, freqs, len(jobs)))
        jobs.append((values, scenario))
    results = run_points(spec, jobs)
    ran = []  # (row, the point's runs and frequencies) of the points whose runs all ended
    for row, values, freqs, job in points:
        rows.append(row)
        try:
            if job is None:
                raise freqs
            runs = {"pi_": _raised(results[references[spec.reference_key(values)]])} if with_reference else {}
            runs[""] = _raised(results[job])
            ran.append((row, (runs, freqs)))
        except Exception as exc:  # the row records it, and the sweep goes on
            _failed(row, exc)
    for (row, _), metrics in zip(ran, run_metrics([point for _, point in ran], names)):
        if isinstance(metrics, Exception):
            _failed(row, metrics)
            continue
        row |= metrics
        if with_reference:
            add_suppression(row, names)
    return rows


def _failed(row: dict, exc: BaseException) -> None:
    row.update(status="failed", error=f"{type(exc).__name__}: {exc}")


def _raised(result):
    if isinstance(result, Exception):
        raise result
    return result


def execute(
    tasks: list[Task], workers: int = 1, dask: str | None = None
) -> Iterator[tuple[Task, list[dict] | BaseException]]:
    """Run ``tasks``, yielding each with its rows (or the exception that lost it: a killed
    worker) as it finishes. ``workers`` 1 without ``dask``: in this process; more: a local process
    pool; ``dask``: ``"local"`` (a LocalCluster of ``workers`` processes) or a scheduler address.
    Ctrl-C (inside `mprc.interrupts.deferred_interrupt`) stops submitting: the running chunks finish."""
    if dask:
        yield from _on_dask(tasks, workers, dask)
    elif workers <= 1:
        flag = active_interrupt_flag()
        for task in tasks:
            if flag:
                return
            yield task, run_chunk(task)  # (one call of C: Ctrl-C is read after it)
    else:
        yield from _on_pool(tasks, workers)


def _on_pool(tasks: list[Task], workers: int):
    """The local process pool. A worker that dies (killed, out of memory) breaks the pool and
    every chunk in it: a new pool runs them again, each at most ``POOL_RETRIES`` times."""
    from concurrent.futures.process import BrokenProcessPool

    context = forkserver(["mprc.studies.sweeps.execute"])
    flag = active_interrupt_flag()
    tries = {t.chunk: 0 for t in tasks}
    queue = list(tasks)
    while queue and not flag:
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=quiet_worker
        )  # the running chunks finish on Ctrl-C
        try:
            pending = {pool.submit(run_chunk, t): t for t in queue}
            queue = []
            while pending:
                done, _ = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for future in done:
                    task = pending.pop(future)
                    exc = None if future.cancelled() else future.exception()
                    if future.cancelled():
                        continue
                    if isinstance(exc, BrokenProcessPool) and tries[task.chunk] < POOL_RETRIES and not flag:
                        tries[task.chunk] += 1
                        queue.append(task)
                    else:
                        yield task, exc if exc is not None else future.result()
                if flag:
                    for future in list(pending):
                        if future.cancel():
                            pending.pop(future)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def connect(dask: str, workers: int):
    """A Dask client: to a new LocalCluster (``"local"``) or to the scheduler at ``dask``;
    InputError when distributed is missing or the scheduler cannot be reached."""
    distributed = optional_import("distributed", "dask", "--dask")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    import logging

    if dask == "local":
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        return Client(cluster), cluster
    try:
        return Client(dask, timeout=DASK_CONNECT_TIMEOUT_S), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--dask {dask!r}: cannot reach the Dask scheduler ({exc})") from None


def _on_dask(tasks: list[Task], workers: int, dask):
    from distributed import as_completed

    client, cluster = dask if isinstance(dask, tuple) else connect(dask, workers)
    flag = active_interrupt_flag()
    try:
        futures = client.map(run_chunk, tasks, pure=False)
        by_key = {f.key: t for f, t in zip(futures, tasks)}
        for future in as_completed(futures):
            task = by_key[future.key]
            try:
                yield task, future.result()
            except Exception as exc:  # a lost worker, after Dask's retries
                yield task, exc
            if flag:
                for f in futures:
                    if not f.done():
                        f.cancel()
                break
    finally:
        if not isinstance(dask, tuple):
            client.close()
            if cluster is not None:
                cluster.close()


__all__ += ["connect", "check_points"]
