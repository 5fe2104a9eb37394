"""Piecewise-constant phase schedules (the paper's style): minimax breakpoints, or the nearest of given levels."""

from __future__ import annotations

import numpy as np

from mprc.config.capacities import SCHEDULE_MAX
from mprc.analysis.phases import check_model, wrap_angle
from mprc.analysis.schedule_tables import schedule_groups, table_phases, table_points
from mprc.config.bank import bank, by_name
from mprc.config import Config
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S, Schedule

__all__ = ["piecewise_schedules"]


def _min_spread_partition(phase: np.ndarray, segments: int) -> list[tuple[int, int]]:
    """Split ``phase`` into at most ``segments`` runs minimizing the largest (max - min) of a run."""

    def greedy(limit):
        runs, start, lo, hi = [], 0, phase[0], phase[0]
        for i in range(1, len(phase)):
            lo2, hi2 = min(lo, phase[i]), max(hi, phase[i])
            if hi2 - lo2 > limit:
                runs.append((start, i - 1))
                start, lo, hi = i, phase[i], phase[i]
            else:
                lo, hi = lo2, hi2
        return runs + [(start, len(phase) - 1)]

    lo, hi = 0.0, float(np.ptp(phase))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if len(greedy(mid)) <= segments else (mid, hi)
    return greedy(hi)


def piecewise_schedules(
    cfg: Config,
    segments: int,
    model: str = "discrete",
    *,
    levels=None,
    omega_range_rad_s=GIMBAL_RANGE_RAD_S,
    rotor_range_rad_s=ROTOR_RANGE_RAD_S,
    dense: int = 400,
) -> dict[str, Schedule]:
    """The best piecewise-constant schedules with ``segments`` pieces (the paper's style).

    Minimax: the breakpoints minimize the largest ``|arg G' + theta|`` over the range. A piece
    over which arg G' spans ``D`` is best served by ``theta = -(max + min) / 2``, with margin
    ``90 - D/2`` degrees; the partition minimizing the largest span is found by bisection on
    the span with a greedy split (optimal for this bottleneck problem). With ``levels`` (e.g.
    the paper's ``(-pi/2, 0, pi/2)``) theta is instead restricted to those values, the nearest
    to ``-arg G'`` at each frequency, and ``segments`` is ignored: the breakpoints are where
    the best level changes (for the paper's levels, where arg G' crosses +-45 degrees).

    The two speed resonators share one schedule over the union of their ranges, as in
    `auto_schedules` (the paper's (35) and (36) agree on their overlap too: -pi/2).
    arg G' is computed on the `auto_schedules` table points and interpolated linearly to
    ``dense`` frequencies for the partition; breakpoints lie halfway between dense frequencies.

    Returns
    -------
    dict of str -> Schedule
        Piecewise constant (``interpolate=False``).
    """
    check_model(model)
    if levels is None and not (isinstance(segments, (int, np.integer)) and 1 <= segments <= SCHEDULE_MAX):
        raise ValueError(f"segments = {segments!r} is invalid: expected an integer in [1, {SCHEDULE_MAX}]")
    ranges = {"omega_range_rad_s": omega_range_rad_s, "rotor_range_rad_s": rotor_range_rad_s}
    out = {}
    for group in schedule_groups(cfg, ranges):
        coarse, owners = table_points(cfg, group, SCHEDULE_MAX, ranges)
        phase_coarse = table_phases(cfg, coarse, owners, model)
        linear = coarse[0] <= 0 or any(by_name(cfg)[n].external for n in group)
        w = (
            np.linspace(coarse[0], coarse[-1], dense)
            if linear
            else np.geomspace(coarse[0], coarse[-1], dense)
        )
        w = np.union1d(w, coarse)
        phase = np.interp(w, coarse, phase_coarse)
        if levels is not None:
            lv = np.asarray(levels, dtype=float)
            pick = np.argmin(np.abs(wrap_angle(lv[None, :] + phase[:, None])), axis=1)
            starts = [0] + [i for i in range(1, len(w)) if pick[i] != pick[i - 1]]
            thetas = [float(lv[pick[i]]) for i in starts]
        else:
            runs = _min_spread_partition(phase, int(segments))
            starts = [a for a, _ in runs]
            thetas = [-0.5 * float(phase[a : b + 1].max() + phase[a : b + 1].min()) for a, b in runs]
        breaks = [float(w[0])] + [0.5 * float(w[i - 1] + w[i]) for i in starts[1:]]
        if len(breaks) > SCHEDULE_MAX:
            raise ValueError(
                f"the schedule of {', '.join(group)} needs {len(breaks)} pieces: "
                f"expected at most {SCHEDULE_MAX}"
            )
        schedule = Schedule(tuple(breaks), tuple(thetas), interpolate=False)
        out |= {name: schedule for name in group}
    return {d.name: out[d.name] for d in bank(cfg)}
