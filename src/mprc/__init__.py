"""mprc: model, design, simulate and deploy gimbal servo speed control with MPRC beside PI."""

from mprc.config import DEFAULT_PRESET, Config, ConfigError, load_config, preset
from mprc.errors import InputError
from mprc.sim.plant import Plant
from mprc.sim.result import Result
from mprc.sim.run import run_scenario
from mprc.sim.scenario import Profile, Scenario
from mprc.studies.sweeps import SweepResult, sweep
from mprc.units import RPM
from mprc.version import __version__

__all__ = [
    "Config",
    "ConfigError",
    "InputError",
    "Plant",
    "Profile",
    "RPM",
    "Result",
    "Scenario",
    "load_config",
    "preset",
    "simulate",
    "design",
    "sweep",
    "SweepResult",
    "__version__",
]


def simulate(
    config: Config | str = DEFAULT_PRESET,
    scenario: Scenario | None = None,
    schedules=None,
    precision: str = "double",
    progress: bool | None = None,
    controller: Config | None = None,
) -> Result:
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
        `mprc.analysis.schedule_resolution.choose_schedules`.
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
    from mprc.analysis.schedule_resolution import choose_schedules  # the analysis: only when a command runs

    cfg = preset(config) if isinstance(config, str) else config
    # every row's, once, on the controller's configuration (an auto row is designed on it)
    return run_scenario(
        cfg, scenario, choose_schedules(controller or cfg, schedules), precision, progress, controller
    )


def design(config: Config | str = DEFAULT_PRESET, **options):
    """The design report of a configuration's loop (`mprc.analysis.design.design`; `mprc design`):
    every resonator's plant phase, schedules, margins and gain limits, the envelope scan, the
    saturation prediction, harmonics and time constants; about 10 s for the paper's bank.

    Parameters
    ----------
    config : Config or str
        The configuration, or a preset's name (default: `mprc.config.DEFAULT_PRESET`).
    **options
        As `mprc.analysis.design.design`: ``model``, ``segments``, ``scan_grid``,
        ``omega_range_rad_s``, ``rotor_range_rad_s``, ``progress``.

    Returns
    -------
    mprc.analysis.design.DesignResult
        ``.summary()`` is `mprc design`'s JSON, ``.to_pandas()`` a table by resonator, ``.figures(dir)``
        the PNGs; in a notebook it shows as a table.
    """
    from mprc.analysis.design import (
        design as _design,
    )  # the loop models import python-control: only when asked

    return _design(preset(config) if isinstance(config, str) else config, **options)
