"""Design and stability analysis of the PI baseline loops and the phase-shift resonators."""

from mprc.analysis.continuous import (
    CURRENT_MODELS,
    CurrentLoop,
    SpeedLoop,
    auto_schedule_continuous,
    current_loop,
    emergence_angle,
    largest_stable_gain,
    phase_shift_resonator,
    root_locus,
    speed_loop,
    stability_margin,
)
from mprc.analysis.discrete import DiscreteLoop, FrozenResonator, frozen_resonators

__all__ = [
    "CURRENT_MODELS",
    "CurrentLoop",
    "DiscreteLoop",
    "FrozenResonator",
    "SpeedLoop",
    "auto_schedule_continuous",
    "current_loop",
    "emergence_angle",
    "frozen_resonators",
    "largest_stable_gain",
    "phase_shift_resonator",
    "root_locus",
    "speed_loop",
    "stability_margin",
]
