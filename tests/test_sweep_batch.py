"""mprc_sim_batch (the C kernel's many-runs entry point) against run_kernel, run by run."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import mprc
from mprc.sim.kernel import run_kernel
from mprc.sim.recording import Recorder
from mprc.sim.verdict import Windows
from mprc.studies.sweeps.batch import Run, run_batch

#: every statistic of a verdict window
WINDOW_FIELDS = [f.name for f in dataclasses.fields(Windows)]

RPM = mprc.RPM


def _reference(run: Run):
    """run_kernel with a Recorder of the speed channels over the steady window (the sweep's old path)."""
    cfg, sc = run.plant, run.scenario
    t_from = sc.steady_window_s[0] - 0.5 * cfg.T_current_s
    n = int(round(sc.duration_s / cfg.T_current_s))
    rec = Recorder(n, 1, t_from, ("t_s", "omega_rad_s", "omega_ref_rad_s"))
    k = run_kernel(
        cfg, sc, run.schedules, progress=False, sinks=(rec,), keep=False, controller=run.controller
    )
    return k, rec.signals()


def test_batch_runs_are_run_kernel_s_bit_for_bit():
    """Runs of different lengths, inputs and plants in one call: the same windows (every verdict
    statistic), the same steady-window samples, ticks and faults as run_kernel; a run that
    diverges stops where run_kernel's does."""
    base = mprc.preset("corrected")
    on = dict(current_compensation_on_s=0.1, speed_compensation_on_s=0.1)
    runs = [
        Run(base, mprc.Scenario(duration_s=0.4, rotor_speed=mprc.Profile.constant(10000 * RPM), **on)),
        Run(
            base.replace({"gimbal.J_kgm2": 0.03}),
            mprc.Scenario(
                duration_s=0.33,
                speed_ref=mprc.Profile.sinusoid(1.0, 3.0),
                rotor_speed=mprc.Profile.ramps([(0, 6000 * RPM), (0.3, 9000 * RPM)]),
                steady_from_s=0.05,
                **on,
            ),
            controller=base,
        ),
        Run(
            base.replace(
                {"mprc.eps_Omega": 1000.0, "inverter.limit": False, "speed.i_q_max_A": 1e4}
            ),  # overflows
            mprc.Scenario(duration_s=0.5, rotor_speed=mprc.Profile.constant(10000 * RPM), **on),
        ),
    ]
    batch = run_batch(runs)
    diverged = 0
    for run, got in zip(runs, batch):
        k, signals = _reference(run)
        for name, a in signals.items():
            np.testing.assert_array_equal(got[name], a)
        for field in WINDOW_FIELDS:
            np.testing.assert_array_equal(
                getattr(got.windows, field), getattr(k.windows, field), err_msg=field
            )
        assert (got.metadata["ticks_run"], got.metadata["fault"]) == (k.ticks_run, k.fault)
        diverged += k.ticks_run < k.ticks_asked
    assert diverged == 1 and batch[2].verdict == "diverged"
    assert batch[0].verdict == "settled" and batch[1].windows.inputs_span.max() > 0


def test_a_run_that_cannot_start_is_its_error_and_the_others_run():
    base = mprc.preset("corrected")
    sc = mprc.Scenario(duration_s=0.2)
    got = run_batch([Run(base.replace({"speed.i_q_max_A": 0.001}), sc), Run(base, sc)])
    assert isinstance(got[0], mprc.InputError) and "holding omega_ref(0)" in str(got[0])
    assert got[1].verdict == "settled" and not math.isnan(got[1]["omega_rad_s"][-1])


def test_batch_needs_one_window_length():
    base = mprc.preset("corrected")
    sc = mprc.Scenario(duration_s=0.2)
    with pytest.raises(ValueError, match="one window length"):
        run_batch([Run(base, sc), Run(base.replace({"sampling.f_speed_Hz": 2000.0}), sc)])
