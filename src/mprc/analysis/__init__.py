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
from mprc.analysis.envelope import CompleteLoop, StabilityScan, stability_scan
from mprc.analysis.prediction import HarmonicPrediction, predict_harmonics, time_constants
from mprc.analysis.auto_schedule import auto_schedules
from mprc.analysis.gain_limits import largest_stable_eps, root_locus_discrete
from mprc.analysis.phases import resonator_phases
from mprc.analysis.piecewise_schedule import piecewise_schedules
from mprc.analysis.resonator_loop import ResonatorLoop

# The design report: ``from mprc.analysis.design import design, DesignResult`` (not re-exported
# here, so that ``mprc.analysis.design`` stays the module).

__all__ = [
    "CURRENT_MODELS",
    "CompleteLoop",
    "CurrentLoop",
    "DiscreteLoop",
    "FrozenResonator",
    "HarmonicPrediction",
    "ResonatorLoop",
    "SpeedLoop",
    "StabilityScan",
    "auto_schedule_continuous",
    "auto_schedules",
    "current_loop",
    "emergence_angle",
    "frozen_resonators",
    "largest_stable_eps",
    "largest_stable_gain",
    "phase_shift_resonator",
    "piecewise_schedules",
    "predict_harmonics",
    "resonator_phases",
    "root_locus",
    "root_locus_discrete",
    "speed_loop",
    "stability_margin",
    "stability_scan",
    "time_constants",
]
