"""mprc: model, design, simulate and deploy gimbal servo speed control with MPRC beside PI."""

from mprc.config import DEFAULT_PRESET, Config, ConfigError, load_config, preset
from mprc.errors import InputError
from mprc.sim.plant import Plant
from mprc.sim.result import Result
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.sim.run import simulate
from mprc.sweeps import SweepResult, sweep

__all__ = ["Config", "ConfigError", "InputError", "Plant", "Profile", "RPM", "Result", "Scenario", "load_config",
           "preset", "simulate", "design", "sweep", "SweepResult"]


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
    from mprc.analysis.design import design as _design  # the loop models import python-control: only when asked

    return _design(preset(config) if isinstance(config, str) else config, **options)
__version__ = "0.1.0"
