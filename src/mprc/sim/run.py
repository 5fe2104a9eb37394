"""One closed-loop run of the gimbal servo, entirely in the C kernel, on the schedules its caller resolved
(`mprc.simulate` resolves them)."""

from __future__ import annotations

import dataclasses

from mprc.config import Config
from mprc.controllers.schedule_choice import resolve_schedules
from mprc.sim.recording import recorded_channels
from mprc.sim.kernel import KernelRun, run_kernel
from mprc.sim.result import Result
from mprc.sim.scenario import Scenario

__all__ = ["run_scenario", "run_metadata"]


def run_scenario(
    cfg: Config,
    scenario: Scenario | None = None,
    schedules=None,
    precision: str = "double",
    progress: bool | None = None,
    controller: Config | None = None,
) -> Result:
    """Simulate ``scenario`` on the servo of ``cfg``, as `mprc.simulate` does (its parameters), with
    ``schedules`` resolved by the caller: a row's ``auto`` schedule must be among them (the analysis
    designs it, `mprc.analysis.schedule_resolution.choose_schedules`); a row's ``paper`` or table one
    is resolved here (`mprc.controllers.schedule_choice.resolve_schedules`)."""
    scenario = scenario or Scenario()
    # every row's, once: the run and its metadata alike; on the controller's configuration (the
    # paper's schedules follow its pole pairs)
    schedules = resolve_schedules(controller or cfg, schedules)
    run = run_kernel(cfg, scenario, schedules, precision, progress, controller=controller)
    names = recorded_channels(scenario.excitation is not None)
    signals = {name: run.data[i] for i, name in enumerate(names)}
    return Result(
        signals,
        run_metadata(cfg, scenario, schedules, precision, run, controller),
        scenario.steady_window_s,
        run.windows,
    )


def run_metadata(
    cfg: Config,
    scenario: Scenario,
    schedules,
    precision: str,
    run: KernelRun,
    controller: Config | None = None,
) -> dict:
    """What was run and how it ended, for `Result.metadata` and the files' metadata: ``config`` the
    simulated plant's configuration, and ``controller_config`` the one the controller was designed
    from where that differs (a plant mismatch)."""
    return {
        "config": cfg.as_dict(),
        **(
            {"controller_config": controller.as_dict()}
            if controller is not None and controller is not cfg
            else {}
        ),
        "scenario": {k: v for k, v in dataclasses.asdict(scenario).items() if k != "excitation"},
        **({"excitation": scenario.excitation.as_dict()} if scenario.excitation is not None else {}),
        "schedules": {k: dataclasses.asdict(v) for k, v in (schedules or {}).items()} or "paper",
        "precision": precision,
        "ticks_run": run.ticks_run,
        "ticks_asked": run.ticks_asked,
        "fault": run.fault,
        "record_every": scenario.record_every,
        "interrupted": run.interrupted,
    }
