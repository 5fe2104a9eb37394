"""``mprc.simulate``: one closed-loop run of the gimbal servo, entirely in the C kernel."""

from __future__ import annotations

import dataclasses

from mprc._core import CHANNELS
from mprc.config import Config, preset
from mprc.kernel import run_kernel
from mprc.result import Result
from mprc.scenario import Scenario

__all__ = ["simulate"]


def simulate(config: Config | str = "paper", scenario: Scenario | None = None, schedules=None,
             precision: str = "double", progress: bool | None = None) -> Result:
    """Simulate ``scenario`` on the servo of ``config``.

    Parameters
    ----------
    config : Config or str
        The configuration, or the name of a preset (``"paper"``).
    scenario : Scenario, optional
        Inputs of the run; default: 1 s at 1 rad/s, rotor at rest, PI only.
    schedules : dict of str -> Schedule, optional
        Phase schedule of each resonator (``current_6p``, ``current_12p``, ``speed_60``,
        ``speed_rotor``); default: the paper's (34)-(36).
    precision : {"double", "float"}
        Scalar type of the controllers (the plant always integrates in double).
    progress : bool, optional
        Show a progress bar; default: when stdout is a terminal and the run is long.

    Returns
    -------
    Result
        The recorded signals and the metadata of the run. ``Result.completed`` is False when
        the plant state stopped being finite (the run is kept up to there).
    """
    cfg = preset(config) if isinstance(config, str) else config
    scenario = scenario or Scenario()
    run = run_kernel(cfg, scenario, schedules, precision, progress)
    signals = {name: run.data[i] for i, (name, _, _) in enumerate(CHANNELS)}
    metadata = {
        "config": cfg.as_dict(),
        "scenario": dataclasses.asdict(scenario),
        "schedules": {k: dataclasses.asdict(v) for k, v in (schedules or {}).items()} or "paper",
        "precision": precision,
        "ticks_run": run.ticks_run,
        "ticks_asked": run.ticks_asked,
        "fault": run.fault,
        "record_every": scenario.record_every,
    }
    return Result(signals, metadata, scenario.steady_window_s)
