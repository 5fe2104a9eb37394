"""Many runs in one call of the C kernel (``mprc_sim_batch``): a sweep's chunk with no Python per
window, each run's verdict windows and steady-window speed as `mprc.sim.kernel.run_kernel` gives them."""

from __future__ import annotations

import ctypes as C
from dataclasses import dataclass

import numpy as np

from mprc.sim.binding import N_CH, WINDOW_STATS, PlantState, core
from mprc.config import Config
from mprc.sim.kernel import WINDOW_SPEED_PERIODS, KernelRun, rejected, sim_config, start_state
from mprc.sim.result import Result
from mprc.sim.scenario import Scenario
from mprc.sim.run import run_metadata
from mprc.sim.verdict import Windows

__all__ = ["Run", "run_batch"]


@dataclass(frozen=True)
class Run:
    """One run of a batch: the simulated plant, the scenario, the schedules and the configuration
    the controller is designed from (None: the plant's); ``paper``: the schedules are the paper's
    (the metadata says so instead of listing them)."""

    plant: Config
    scenario: Scenario
    schedules: dict | None = None
    controller: Config | None = None
    paper: bool = False


def _sampled(profile, n: int, ts_s: float, cache: dict) -> np.ndarray:
    """``profile`` at the ticks 0..n-1 (as `mprc.sim.kernel.run_kernel` samples it), shared by the runs
    of a batch that have it (the inputs are read only)."""
    key = (profile, n, ts_s)
    if key not in cache:
        if profile.is_constant:  # (as Profile gives it, without the times)
            cache[key] = np.full(n, profile.points[0][1])
        else:
            t = np.arange(n, dtype=np.float64)
            t *= ts_s  # the tick times k Ts, as run_kernel's (an integer k times Ts)
            cache[key] = np.ascontiguousarray(profile(t), dtype=np.float64)
    return cache[key]


def run_batch(runs: list[Run], precision: str = "double") -> list[Result | Exception]:
    """Each run's Result over its steady window, at every tick, of ``t_s``, ``omega_rad_s`` and
    ``omega_ref_rad_s``, with its verdict windows (the same numbers, bit for bit, as
    `mprc.sim.kernel.run_kernel` with a `mprc.sim.recording.Recorder` of those channels); or the
    exception that stopped a run before it started (bad input, a controller that rejects its
    parameters). All the runs go through the C kernel in one call."""
    k = core(precision)
    out: list[Result | Exception | None] = [None] * len(runs)
    ready, configs, states, preload, inputs, shared = [], [], [], [], [], {}
    servos = {}  # the controller's C parameters by its design, schedules and method (the same objects: built once)
    for i, run in enumerate(runs):
        try:
            plant = run.plant
            n, ss, x0 = start_state(plant, run.scenario)
            design = (id(run.controller or plant), id(run.schedules), run.scenario.method)
            config = sim_config(
                plant, run.scenario, run.schedules, precision, run.controller, servos.get(design)
            )
            servos.setdefault(design, config.servo)
        except Exception as exc:  # the row records it
            out[i] = exc
            continue
        ts = plant.T_current_s
        window = WINDOW_SPEED_PERIODS * plant.speed_divider
        t_from = run.scenario.steady_window_s[0] - 0.5 * plant.T_current_s
        capacity = n - int(t_from / plant.T_current_s)
        inputs.append(
            (
                _sampled(run.scenario.speed_ref, n, ts, shared),
                _sampled(run.scenario.rotor_speed, n + 1, ts, shared),
                np.empty(((n + window - 1) // window, len(WINDOW_STATS))),
                np.empty((3, capacity)),
                n,
                window,
                t_from,
                capacity,
            )
        )
        ready.append(i)
        configs.append(config)
        states.append(x0)
        preload += [ss.i_q_A, ss.u_d_V, ss.u_q_V]
    if not ready:
        return out
    m = len(ready)
    windows = {w for *_, w, _, _ in inputs}
    if len(windows) != 1:  # (one workspace: the runs of a sweep share their sampling rates)
        raise ValueError("run_batch needs one window length (speed divider) for all its runs")
    window = windows.pop()
    cfg_arr = (k.SimConfig * m)(*configs)
    x0_arr = (PlantState * m)(*states)
    pre = np.array(preload, dtype=np.float64)
    longs = lambda values: np.array(values, dtype=f"i{C.sizeof(C.c_long)}")  # noqa: E731 (C long)
    pointers = lambda arrays: (C.c_void_p * m)(*[a.ctypes.data for a in arrays])  # noqa: E731
    n_ticks = longs([x[4] for x in inputs])
    record_from = np.array([x[6] for x in inputs], dtype=np.float64)
    capacity = longs([x[7] for x in inputs])
    status = np.zeros(m, dtype=np.int32)
    ticks_run, windows_run, recorded = longs([0] * m), longs([0] * m), longs([0] * m)
    fault = np.zeros(m, dtype=np.uint32)
    block = np.empty((N_CH, window))
    k.lib.mprc_sim_batch(
        k.new_sim(),
        m,
        C.addressof(cfg_arr),
        C.addressof(x0_arr),
        pre.ctypes.data,
        n_ticks.ctypes.data,
        pointers([x[0] for x in inputs]),
        pointers([x[1] for x in inputs]),
        window,
        block.ctypes.data,
        pointers([x[2] for x in inputs]),
        record_from.ctypes.data,
        capacity.ctypes.data,
        pointers([x[3] for x in inputs]),
        status.ctypes.data,
        ticks_run.ctypes.data,
        windows_run.ctypes.data,
        recorded.ctypes.data,
        fault.ctypes.data,
    )
    for j, i in enumerate(ready):
        if status[j]:
            out[i] = rejected(int(status[j]))
            continue
        run, (_, _, stats, record, n, *_) = runs[i], inputs[j]
        w = Windows(*np.ascontiguousarray(stats[: windows_run[j]].T))
        kernel = KernelRun(np.empty((N_CH, 0)), int(ticks_run[j]), n, int(fault[j]), w, False)
        r = int(recorded[j])
        signals = {"t_s": record[0, :r], "omega_rad_s": record[1, :r], "omega_ref_rad_s": record[2, :r]}
        out[i] = Result(
            signals,
            run_metadata(run.plant, run.scenario, None if run.paper else run.schedules, precision, kernel),
            run.scenario.steady_window_s,
            w,
        )
    return out
