"""The verdict of a run: settled, limit cycle, diverging or diverged, decided from the run itself.

The kernel runs in windows of 50 speed periods (`mprc.sim.kernel.WINDOW_SPEED_PERIODS`) and keeps,
for each, the range of the speed error omega - omega_ref over every tick and the fractions of
current-loop ticks and speed samples whose output a limit cut (V_dc/sqrt(3), i_q_max). The
verdict looks at the steady window (by default the second half of the run) split into thirds,
early, middle and late:

- ``diverged``: the plant state stopped being finite;
- ``diverging``: the error's peak-to-peak grows from third to third and ends more than
  ``GROWTH`` times larger than it began (``GROWTH_VARYING`` while the inputs vary);
- ``limit_cycle``: in the middle and the late third a limit cuts the output more than its
  ``SATURATION_SHARE`` of the time (1 % of the speed samples for i_q_max; 10 % of the ticks for
  the voltage, which the steps of the 1 kHz i_q_ref touch briefly even under a settled PI, 0.8 %
  of the time at 1 rad/s and 10000 rpm on the 28 V bus) and the error does not die away (late
  p-p at least half the early one): an oscillation that the limits, not the linear loop, hold
  bounded; or, with a stretch of PI alone before the compensation switches on, the error in the
  late third more than ``GROWTH`` (``GROWTH_VARYING``) times its p-p under PI alone there: an
  oscillation the compensation sustains (with the limits switched off nothing else bounds it);
- ``settled``: anything else.

A run interrupted (Ctrl-C) part-way through its steady window is judged over the part that ran; one
interrupted before its steady window has no verdict (``None``): nothing of the window ran.

A linear loop that is stable settles; one that is unstable grows until the limits bound it
(a limit cycle) or the state overflows (diverged).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["VERDICTS", "GROWTH", "GROWTH_VARYING", "SATURATION_SHARE", "Windows", "Verdict", "assess"]

VERDICTS = ("settled", "limit_cycle", "diverging", "diverged")
#: late / early peak-to-peak error above which a growing error is ``diverging`` (and steady-window
#: / PI-alone error above which the resonators sustain an oscillation), under constant inputs
GROWTH = 2.0
#: the same while the speed reference or the rotor speed vary in the steady window, where the
#: ripple changes with the speeds (a ramp through zero speed doubles it)
GROWTH_VARYING = 10.0
#: share of the time each limit must act, in the middle and late thirds, for a ``limit_cycle``
SATURATION_SHARE = {"current": 0.01, "voltage": 0.10}
#: peak-to-peak errors below this are rounding, never growth [rad/s]
ERROR_FLOOR_RAD_S = 1e-9


@dataclass(frozen=True)
class Windows:
    """Statistics of consecutive stretches of a run, each over every tick.

    Attributes
    ----------
    t_start_s, t_end_s : ndarray
        First and last tick time of each window [s].
    error_min_rad_s, error_max_rad_s : ndarray
        Range of the speed error omega - omega_ref [rad/s].
    voltage_limited : ndarray
        Share of the window's current-loop ticks whose voltage the inverter limit cut [-].
    current_limited : ndarray
        Share of the window's speed samples whose i_q_ref the limit i_q_max cut [-].
    inputs_span : ndarray
        Range of the speed reference plus that of the rotor speed over the window [rad/s]
        (0 where both are constant).
    """

    t_start_s: np.ndarray
    t_end_s: np.ndarray
    error_min_rad_s: np.ndarray
    error_max_rad_s: np.ndarray
    voltage_limited: np.ndarray
    current_limited: np.ndarray
    inputs_span: np.ndarray

    def since(self, t_s: float) -> "Windows":
        """The windows that start at or after ``t_s``."""
        return self.take(self.t_start_s >= t_s - 1e-12)

    def take(self, selection) -> "Windows":
        """The windows a boolean mask or a slice selects."""
        return Windows(*(getattr(self, f)[selection] for f in self.__dataclass_fields__))

    def __len__(self) -> int:
        return self.t_start_s.size


@dataclass(frozen=True)
class Verdict:
    """What a run did, in one word and one line.

    Attributes
    ----------
    verdict : str or None - one of ``VERDICTS``; None for a run interrupted before its steady window
    message : str - what was seen and where, e.g. ``limit cycle 0.35 rad/s p-p from t = 1.2 s``
    error_pp_rad_s : float - peak-to-peak speed error over the steady window [rad/s] (nan: none ran)
    saturated_fraction : dict or None - ``voltage`` (share of current-loop ticks) and ``current``
        (share of speed samples) that a limit cut over the steady window [-] (None: none ran)
    """

    verdict: str | None
    message: str
    error_pp_rad_s: float
    saturated_fraction: dict[str, float] | None

    @property
    def settled(self) -> bool:
        return self.verdict == "settled"


def _pp(w: Windows) -> float:
    return float(np.nanmax(w.error_max_rad_s) - np.nanmin(w.error_min_rad_s)) if len(w) else 0.0


def _share(w: Windows, field: str) -> float:
    return float(np.mean(getattr(w, field))) if len(w) else 0.0


def assess(
    windows: Windows,
    steady_from_s: float,
    completed: bool,
    stopped_at_s: float,
    compensation_on_s: float = math.inf,
    interrupted: bool = False,
) -> Verdict:
    """The verdict of a run from its windows.

    Parameters
    ----------
    windows : Windows
        The run's window statistics.
    steady_from_s : float
        Start of the steady window [s]; the verdict looks at the windows from there on.
    completed : bool
        False when the plant state stopped being finite (a Ctrl-C is not a divergence: pass
        True for an interrupted run and judge what ran).
    stopped_at_s : float
        Time of the last tick run [s].
    compensation_on_s : float
        When the compensation first switches on [s] (inf: never); the windows before it are the
        PI-alone baseline.
    interrupted : bool
        Ctrl-C stopped the run before its end: it is judged over the part of the steady window
        that ran, and has no verdict (``None``) when none of it ran.
    """
    steady = windows.since(steady_from_s)
    if len(steady) == 0 and interrupted:
        return Verdict(
            None,
            f"interrupted at t = {stopped_at_s:.4g} s, before the steady window from "
            f"{steady_from_s:.4g} s: no verdict",
            math.nan,
            None,
        )
    if len(steady) == 0:  # a run stopped before its steady window: judge its last windows
        steady = windows.since(windows.t_start_s[len(windows) // 2]) if len(windows) else windows
    sat = {"voltage": _share(steady, "voltage_limited"), "current": _share(steady, "current_limited")}
    pp = _pp(steady)
    if not completed:
        return Verdict(
            "diverged",
            f"diverged: the plant state stopped being finite at t = {stopped_at_s:.4g} s",
            math.inf,
            sat,
        )
    parts = [_part(steady, i, 3) for i in range(3)] if len(steady) >= 3 else [steady] * 3
    early, middle, late = (_pp(p) for p in parts)
    growth = GROWTH if np.all(steady.inputs_span < 1e-9) else GROWTH_VARYING
    if late > growth * early and late > middle > early and late > ERROR_FLOOR_RAD_S:
        return Verdict(
            "diverging",
            f"diverging: the speed error grew from {early:.3g} to {late:.3g} rad/s p-p "
            f"over t = {steady.t_start_s[0]:.4g}-{stopped_at_s:.4g} s",
            pp,
            sat,
        )
    limits = [
        (name, field)
        for name, field in (("current", "current_limited"), ("voltage", "voltage_limited"))
        if all(_share(p, field) > SATURATION_SHARE[name] for p in parts[1:])
    ]
    if limits and late >= 0.5 * early:
        name, field = max(limits, key=lambda lf: _share(parts[2], lf[1]))
        on = getattr(windows, field) > SATURATION_SHARE[name]
        last = np.flatnonzero(on)[-1]  # the last unbroken run of limited windows ends here
        breaks = np.flatnonzero(~on[: last + 1])
        start = breaks[-1] + 1 if breaks.size else 0
        t_from = windows.t_start_s[start]
        return Verdict(
            "limit_cycle",
            f"limit cycle {max(middle, late):.3g} rad/s "
            f"p-p from t = {t_from:.3g} s, the {name} limit acting {100 * _share(steady, field):.0f}% "
            f"of the time",
            pp,
            sat,
        )
    baseline = windows.take(windows.t_end_s < compensation_on_s)
    if len(baseline) and compensation_on_s < steady_from_s and late > growth * _pp(baseline) > 0:
        return Verdict(
            "limit_cycle",
            f"limit cycle {late:.3g} rad/s p-p from t = {parts[2].t_start_s[0]:.4g} s, "
            f"{late / _pp(baseline):.3g} times the error under PI alone before the resonators "
            f"switched on",
            pp,
            sat,
        )
    varying = "" if growth == GROWTH else " (the speeds vary there: the error includes following them)"
    return Verdict(
        "settled",
        f"settled: speed error {pp:.3g} rad/s p-p over t = {steady.t_start_s[0]:.4g}-"
        f"{stopped_at_s:.4g} s{varying}",
        pp,
        sat,
    )


def _part(w: Windows, i: int, n: int) -> Windows:
    """The i-th of n equal parts of ``w``, by window count."""
    edges = np.linspace(0, len(w), n + 1).round().astype(int)
    return w.take(slice(edges[i], edges[i + 1]))
