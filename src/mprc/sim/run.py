"""``mprc.simulate``: one closed-loop run of the gimbal servo, entirely in the C kernel."""

from __future__ import annotations

import dataclasses

from mprc.sim.binding import CHANNELS
from mprc.config import DEFAULT_PRESET, Config, preset
from mprc.sim.kernel import KernelRun, resolve_schedules, run_kernel
from mprc.sim.result import Result
from mprc.sim.scenario import Scenario

__all__ = ["simulate", "run_metadata"]


def simulate(config: Config | str = DEFAULT_PRESET, scenario: Scenario | None = None, schedules=None,
             precision: str = "double", progress: bool | None = None, controller: Config | None = None) -> Result:
    """Simulate ``scenario`` on the servo of ``config``.

    Parameters
    ----------
    config : Config or str
        The configuration, or the name of a preset (default ``"corrected"``, the paper's servo
        with the gain that keeps the whole envelope stable; ``"paper"`` has the paper's own).
    scenario : Scenario, optional
        Inputs of the run; default: 1 s at 1 rad/s, rotor at rest, PI only.
    schedules : dict of str -> Schedule, optional
        Phase schedule by resonator name (``current_elec_6``, ...); a resonator without one runs its
        row's (``paper``: eqs. 34-36; ``auto``; or a table of this dict named by the row): see
        `mprc.sim.kernel.resolve_schedules`.
    precision : {"double", "float"}
        Scalar type of the controllers (the plant always integrates in double).
    progress : bool, optional
        Show a progress bar on stderr once the run has taken 2 s; default: when stderr is a
        terminal.
    controller : Config, optional
        The configuration the controller is designed from, when it is not ``config`` (a plant
        mismatch: ``config`` is the plant simulated).

    Returns
    -------
    Result
        The recorded signals and the metadata of the run. ``Result.verdict`` says whether it
        settled; ``Result.completed`` is False when the plant state stopped being finite or the
        run was interrupted (Ctrl-C), and the run is kept up to there.
    """
    cfg = preset(config) if isinstance(config, str) else config
    scenario = scenario or Scenario()
    # every row's, once: the run and its metadata alike; on the controller's configuration (the
    # paper's schedules follow its pole pairs, an auto row is designed on it)
    schedules = resolve_schedules(controller or cfg, schedules)
    run = run_kernel(cfg, scenario, schedules, precision, progress, controller=controller)
    signals = {name: run.data[i] for i, (name, _, _) in enumerate(CHANNELS)}
    return Result(signals, run_metadata(cfg, scenario, schedules, precision, run, controller),
                  scenario.steady_window_s, run.windows)


def run_metadata(cfg: Config, scenario: Scenario, schedules, precision: str, run: KernelRun,
                 controller: Config | None = None) -> dict:
    """What was run and how it ended, for `Result.metadata` and the files' metadata: ``config`` the
    simulated plant's configuration, and ``controller_config`` the one the controller was designed
    from where that differs (a plant mismatch)."""
    return {
        "config": cfg.as_dict(),
        **({"controller_config": controller.as_dict()} if controller is not None and controller is not cfg else {}),
        "scenario": dataclasses.asdict(scenario),
        "schedules": {k: dataclasses.asdict(v) for k, v in (schedules or {}).items()} or "paper",
        "precision": precision,
        "ticks_run": run.ticks_run,
        "ticks_asked": run.ticks_asked,
        "fault": run.fault,
        "record_every": scenario.record_every,
        "interrupted": run.interrupted,
    }
