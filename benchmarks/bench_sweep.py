"""Sweeps: the batch entry point's per-run overhead, and a sweep of case 2 on 1 and 2 workers and on a LocalCluster.

    python benchmarks/bench_sweep.py [--points 1000] [--overhead-runs 40] [--rounds 3] [--no-dask]

1. Overhead: ``--overhead-runs`` runs of case 2 (2 s, MPRC on at 0.25 s): half as many points at
   rotor speeds from 6000 to 10000 rpm, J varied, so that every point has its own plant, each
   its PI reference and its MPRC run, as a sweep's chunk holds them, through
   `mprc.studies.sweeps.batch.run_batch` (one call of ``mprc_sim_batch``, with the Python that builds
   each run's C config and inputs and makes its Result): the whole call, and the time inside
   the C call; their difference per run is the Python, ctypes and setup overhead (goal: at most
   0.3 ms). Beside it the bare kernel: the same prebuilt configs, one ``mprc_sim_init`` and one
   ``mprc_sim_run`` over the whole run recording nothing, timed around the C calls only.
   Alternating rounds, best of each, in CPU time of this process (``time.process_time``: the
   machine is shared, and wall time would count the other work's share of the core). The
   metrics (`mprc.studies.sweeps.metrics.run_metrics`: the verdict and the harmonic fit over the 1 s
   steady window at every tick, a point's PI reference and its MPRC run fitted together with one
   design matrix, as `run_chunk` takes them) are timed apart, and with each run fitted alone.
2. The sweep: ``--points`` Sobol points of case 2 (J +-10 %, rotor 6000-10000 rpm), each an MPRC
   run and its PI reference (2 x points simulations), with 1 worker (in this process), 2 workers
   (a local process pool) and, unless ``--no-dask``, a ``distributed.LocalCluster`` of 2 workers;
   and half as many points on 2 workers. The issue's goal "1000 runs of case 2 (2 s each, MPRC
   on at 0.25 s, PI reference runs included) on 2 cores: under 15 s (stretch 8 s)" is printed
   under both readings: 1000 runs in all, their PI references among them (500 points), and 1000
   points, each with its PI reference (2000 runs). Goals beside it: parallel efficiency 1 -> 2
   workers at least 85 %, the LocalCluster within 20 % of the pool: ``--cluster-rounds`` rounds
   alternate the pool and a new LocalCluster (its start included), the best of each compared, as
   the overhead's rounds are, so that the machine's drift is not charged to one side; each round's
   pair is printed too. The tables are checked to be identical.
"""

from __future__ import annotations

import argparse
import ctypes as C
import os
import time

import numpy as np

import mprc
from mprc.sim.binding import N_CH, core
from mprc.controllers.schedule_choice import paper_schedules
from mprc.sim.kernel import sim_config, start_state
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.studies.sweeps.batch import Run, run_batch


def case2(rotor_rpm: float = 10000.0) -> Scenario:
    return Scenario(
        duration_s=2.0,
        rotor_speed=Profile.constant(rotor_rpm * RPM),
        current_compensation_on_s=0.25,
        speed_compensation_on_s=0.25,
    )


def bare(runs: list[Run]) -> float:
    """Seconds in C alone: init and one mprc_sim_run over the whole run recording nothing (tick 0
    only), the configs and inputs prebuilt."""
    k = core("double")
    prepared = []
    for r in runs:
        n, ss, x0 = start_state(r.plant, r.scenario)
        t = np.arange(n + 1) * r.plant.T_current_s
        prepared.append(
            (
                sim_config(r.plant, r.scenario),
                x0,
                ss,
                n,
                np.ascontiguousarray(r.scenario.speed_ref(t[:n])),
                np.ascontiguousarray(r.scenario.rotor_speed(t)),
                np.empty((N_CH, 1)),
            )
        )
    sim = k.new_sim()
    total = 0.0
    for config, x0, ss, n, w, rot, out in prepared:
        t0 = time.process_time()
        k.lib.mprc_sim_init(sim, C.byref(config), C.byref(x0), ss.i_q_A, ss.u_d_V, ss.u_q_V)
        k.lib.mprc_sim_run(
            sim, n, w.ctypes.data, rot.ctypes.data, out.ctypes.data, 1, n
        )  # records tick 0 only
        total += time.process_time() - t0
    return total


class _TimedLib:
    """The C library with the CPU time spent in mprc_sim_batch counted."""

    def __init__(self, lib):
        self.lib, self.seconds = lib, 0.0

    def __getattr__(self, name):
        return getattr(self.lib, name)

    def mprc_sim_batch(self, *args):
        t0 = time.process_time()
        done = self.lib.mprc_sim_batch(*args)
        self.seconds += time.process_time() - t0
        return done


def overhead(n_runs: int, rounds: int) -> None:
    from mprc.studies.sweeps.execute import pi_scenario
    from mprc.studies.sweeps.metrics import run_metrics

    base = mprc.preset("corrected")
    points = max(1, n_runs // 2)
    rpm = [6000.0 + 4000.0 * i / max(1, points - 1) for i in range(points)]
    runs = []
    for i in range(points):
        plant = base.replace({"gimbal.J_kgm2": 0.024 * (0.9 + 0.2 * i / points)})
        runs += [
            Run(plant, sc, paper_schedules(base), paper=True)
            for sc in (pi_scenario(case2(rpm[i])), case2(rpm[i]))
        ]
    n_runs = len(runs)
    k = core("double")
    t_bare, t_batch, t_c, t_metrics, t_alone = [], [], [], [], []
    names = ["60rad_s", "rotor"]
    for _ in range(rounds):
        t_bare.append(bare(runs))
        k.lib = timed_lib = _TimedLib(k.lib)
        t0 = time.process_time()
        results = run_batch(runs)
        t_batch.append(time.process_time() - t0)
        k.lib = timed_lib.lib
        t_c.append(timed_lib.seconds)
        order = ((True, t_metrics), (False, t_alone))
        for together, times in order if len(t_bare) % 2 else order[::-1]:  # (alternating which goes first)
            t0 = time.process_time()
            # a point: its PI reference and its MPRC run, fitted with one design matrix as run_chunk does
            pairs = [
                ({"pi_": results[i], "": results[i + 1]}, [60.0, rpm[i // 2] * RPM])
                for i in range(0, n_runs, 2)
            ]
            if together:
                run_metrics(pairs, names)
            else:  # (each fit forming its own design matrix)
                for runs, freqs in pairs:
                    for key, r in runs.items():
                        run_metrics([({key: r}, freqs)], names)
            times.append(time.process_time() - t0)
    per = lambda xs: 1e3 * np.array(xs) / n_runs  # noqa: E731 (ms per run, each round)
    python = per(np.array(t_batch) - np.array(t_c))
    b, a, c, m, m1 = (per(x).min() for x in (t_bare, t_batch, t_c, t_metrics, t_alone))
    print(
        f"per run of case 2 (2 s, 40000 ticks), best of {rounds} rounds of {n_runs} runs ({points} points, each its "
        f"PI reference and its MPRC run), CPU time:"
    )
    print(
        f"  bare kernel (init + one mprc_sim_run, nothing recorded)  {b:8.3f} ms   (rounds {_spread(per(t_bare))})"
    )
    print(
        f"  run_batch, the whole call                                {a:8.3f} ms   (rounds {_spread(per(t_batch))})"
    )
    print(
        f"    of which in mprc_sim_batch (C)                         {c:8.3f} ms   (rounds {_spread(per(t_c))})"
    )
    print(
        f"    of which Python, ctypes and setup                      {python.min():8.3f} ms   (rounds "
        f"{_spread(python)})   goal <= 0.3 ms: {'met' if python.min() <= 0.3 else 'NOT met'}"
    )
    print(
        f"  run_batch against the bare kernel: {a - b:+.3f} ms per run, ratio {a / b:.3f} (the C batch records "
        f"every tick for the verdict and the steady window; the bare kernel nothing)"
    )
    print(
        f"  metrics (run_metrics: verdict, harmonic fit over 20000 samples)  {m:8.3f} ms   (rounds "
        f"{_spread(per(t_metrics))}; a point's two runs fitted together); each fit forming its own design matrix "
        f"{m1:.3f} ms (rounds {_spread(per(t_alone))})"
    )
    chunk(points, rounds)


def chunk(points: int, rounds: int) -> None:
    """A worker's whole chunk (`mprc.studies.sweeps.execute.run_chunk`: the points' configurations and
    schedules, the C batch, the metrics, the rows) of ``points`` Sobol points of the sweep below."""
    from mprc.studies.sweeps import parse_spec
    from mprc.studies.sweeps.execute import chunk_tasks, run_chunk
    from mprc.studies.sweeps.sampling import plan_points

    spec = parse_spec(sweep_spec(points, chunk=points))
    (task,) = chunk_tasks(spec, plan_points(spec))
    k = core("double")
    whole, in_c = [], []
    for _ in range(rounds):
        k.lib = timed_lib = _TimedLib(k.lib)
        t0 = time.process_time()
        run_chunk(task)
        whole.append(time.process_time() - t0)
        k.lib = timed_lib.lib
        in_c.append(timed_lib.seconds)
    per = lambda xs: 1e3 * np.array(xs) / (2 * points)  # noqa: E731 (ms per run, each round)
    rest = per(np.array(whole) - np.array(in_c))
    print(
        f"  run_chunk, a worker's chunk of {points} points ({2 * points} runs)        {per(whole).min():8.3f} ms   "
        f"(rounds {_spread(per(whole))}); in C {per(in_c).min():.3f} ms; the rest (configs, metrics, rows) "
        f"{rest.min():.3f} ms (rounds {_spread(rest)})"
    )


def _spread(x) -> str:
    return f"{np.min(x):.3f}-{np.max(x):.3f}"


def sweep_spec(points: int, chunk: int = 100) -> dict:
    """``points`` Sobol points of case 2, ``chunk`` points (twice as many runs) a task."""
    return {
        "base": {"preset": "corrected"},
        "scenario": {
            "controller": "mprc",
            "speed": 1.0,
            "rotor_rpm": 10000,
            "duration_s": 2.0,
            "compensation_on_s": 0.25,
        },
        "vary": {"gimbal.J_kgm2": {"uniform_pct": 10}, "scenario.rotor_rpm": {"range": [6000, 10000]}},
        "plan": {"method": "sobol", "n": points, "seed": 1, "chunk": chunk},
        "metrics": {"harmonics_rad_s": [60, "rotor"]},
    }


def timed(label: str, **kwargs):
    t0, c0 = time.perf_counter(), time.process_time()
    result = mprc.sweep(kwargs.pop("spec"), **kwargs)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    runs = 2 * result.summary["ran"]
    print(
        f"  {label:44s} {seconds:7.2f} s   {runs / seconds:6.1f} runs/s   "
        f"({100 * result.summary['fraction_settled']:.0f} % settled; this process's CPU {cpu:.2f} s)"
    )
    return seconds, result


def goal(label: str, seconds: float) -> str:
    return (
        f"  {label}: {seconds:.1f} s   {'met' if seconds < 15 else 'NOT met'}"
        f"{' (stretch met)' if seconds < 8 else ' (stretch not met)'}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1000, help="Sobol points of the sweep (default 1000)")
    ap.add_argument(
        "--overhead-runs", type=int, default=40, help="runs per round of the overhead (default 40)"
    )
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds of the overhead (default 3)")
    ap.add_argument("--no-dask", action="store_true", help="leave out the LocalCluster")
    ap.add_argument(
        "--cluster-rounds",
        type=int,
        default=3,
        help="alternating rounds of the pool and a new LocalCluster (default 3)",
    )
    args = ap.parse_args()
    print(f"cores: {len(os.sched_getaffinity(0))}, load average before: {os.getloadavg()[0]:.2f}")
    overhead(args.overhead_runs, args.rounds)
    spec = sweep_spec(args.points)
    print(
        f"\nsweep of {args.points} points of case 2 ({2 * args.points} simulations of 2 s with the PI references):"
    )
    t1, serial = timed("1 worker (in this process)", spec=spec, workers=1)
    t2, pooled = timed("2 workers (local process pool)", spec=spec, workers=2)
    print(
        f"  parallel efficiency 1 -> 2 workers: {100 * t1 / (2 * t2):.0f} %   goal >= 85 %: "
        f"{'met' if t1 / (2 * t2) >= 0.85 else 'NOT met'}"
    )
    half = max(1, args.points // 2)
    # (tasks of 50 points, 100 runs: 10 tasks for 500 points, 5 a worker, as 1000 points in tasks of 100)
    th, _ = timed(
        f"{half} points ({2 * half} runs), 2 workers", spec=sweep_spec(half, max(1, half // 10)), workers=2
    )
    scaled = "" if args.points == 1000 else f" (scaled from {args.points} points)"
    print(
        '  goal "1000 runs of case 2 (2 s each, MPRC on at 0.25 s, PI reference runs included) on 2 cores: '
        'under 15 s (stretch 8 s)":'
    )
    print(
        goal(
            f"read as 1000 runs in all, their PI references among them (500 points){scaled}", th * 500 / half
        )
    )
    print(
        goal(f"read as 1000 points, each with its PI reference (2000 runs){scaled}", t2 * 1000 / args.points)
    )
    same = serial.table.equals(pooled.table)
    if not args.no_dask:
        # alternating rounds, as the overhead's: the machine's own speed drifts over a minute (the same
        # pool run took 19.8 to 24.7 s in one session), which a single sequential pair charges to Dask
        pools, clusters = [t2], []
        for r in range(args.cluster_rounds):
            if r:
                pools.append(timed(f"round {r + 1}: 2 workers (local process pool)", spec=spec, workers=2)[0])
            td, dasked = timed(
                f"round {r + 1}: --dask local (LocalCluster, 2 workers)", spec=spec, workers=2, dask="local"
            )
            clusters.append(td)
        pairs = ", ".join(f"{c / q:.2f}" for c, q in zip(clusters, pools))
        best = min(clusters) / min(pools)
        print(
            f"  LocalCluster / pool, the cluster's start included: best of {len(clusters)} rounds {best:.2f}   "
            f"goal <= 1.20: {'met' if best <= 1.2 else 'NOT met'}   (each round's pair: {pairs})"
        )
        from distributed import LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
            start = time.perf_counter() - t0
            tr, running = timed(
                "a running LocalCluster's address", spec=spec, workers=2, dask=cluster.scheduler_address
            )
        print(f"  running cluster / pool: {tr / min(pools):.2f} (its start, {start:.1f} s, apart)")
        same = same and serial.table.equals(dasked.table) and serial.table.equals(running.table)
    print(f"  tables identical across backends: {same}")
    print(
        f"load average after: {os.getloadavg()[0]:.2f} (above 0 + this benchmark's own: other work shared the cores)"
    )


if __name__ == "__main__":
    main()
