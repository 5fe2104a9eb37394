"""mprc: model, design, simulate and deploy gimbal servo speed control with MPRC beside PI."""

from mprc.config import Config, ConfigError, load_config, preset
from mprc.errors import InputError
from mprc.scenario import Profile, Scenario

__all__ = ["Config", "ConfigError", "InputError", "Profile", "Scenario", "load_config", "preset",
           "simulate", "Plant"]
__version__ = "0.1.0"


def __getattr__(name):
    # the compiled core loads on first use, so that `mprc --help` and config work without it
    if name == "simulate":
        from mprc.simulate import simulate

        return simulate
    if name == "Plant":
        from mprc.plant import Plant

        return Plant
    raise AttributeError(f"module 'mprc' has no attribute {name!r}")
