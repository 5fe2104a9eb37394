"""The tables a schedule design fills: which resonators share one, its breakpoints and the resonator
that owns each, and arg G' along it (for `mprc.analysis.auto_schedule` and `mprc.analysis.piecewise_schedule`)."""

from __future__ import annotations

import numpy as np

from mprc.analysis.phases import resonator_phases
from mprc.analysis.resonators import frequency_range, table_frequencies
from mprc.config.bank import bank, by_name
from mprc.config import Config

__all__ = ["schedule_groups", "table_points", "table_phases"]


def schedule_groups(cfg: Config, ranges: dict) -> list[tuple[str, ...]]:
    """Resonators that get one schedule together: those of one loop that can meet at one frequency at
    one time inside the envelope, i.e. a gimbal-angle and an external-angle one whose frequency ranges
    overlap (two gimbal-angle ones, or two external ones, of different multiples never meet), joined
    transitively; every other resonator alone. In bank order."""
    defs = bank(cfg)
    parent = list(range(len(defs)))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    spans = [frequency_range(cfg, d.name, **ranges) for d in defs]
    for i, a in enumerate(defs):
        for j, b in enumerate(defs[:i]):
            if (
                a.loop == b.loop
                and a.external != b.external
                and spans[i][0] <= spans[j][1]
                and spans[j][0] <= spans[i][1]
            ):
                parent[root(i)] = root(j)
    groups: dict[int, list[str]] = {}
    for i, d in enumerate(defs):
        groups.setdefault(root(i), []).append(d.name)
    return [tuple(g) for g in groups.values()]


def table_points(
    cfg: Config, group: tuple[str, ...], points: int, ranges: dict
) -> tuple[np.ndarray, tuple[str, ...]]:
    """Breakpoints of one table and the resonator that owns each.

    One resonator: `table_frequencies`. A shared table (gimbal-angle and external-angle resonators
    of one loop, `schedule_groups`): a third of the points geometric over the gimbal-angle resonators'
    frequency range (owned by the first of them), the rest linear over the rest of the external
    ones' range (owned by the first external one), and that range's lower end if below.
    """
    if len(group) == 1:
        f = table_frequencies(cfg, group[0], points, **ranges)
        return f, (group[0],) * len(f)
    defs = by_name(cfg)
    gimbal = [n for n in group if not defs[n].external]
    external = [n for n in group if defs[n].external]
    lo_g = min(frequency_range(cfg, n, **ranges)[0] for n in gimbal)
    hi_g = max(frequency_range(cfg, n, **ranges)[1] for n in gimbal)
    lo = min(frequency_range(cfg, n, **ranges)[0] for n in external)
    hi = max(frequency_range(cfg, n, **ranges)[1] for n in external)
    below = [lo] if lo < lo_g else []
    n_g = max(2, points // 3)
    n_rest = points - n_g - len(below)
    above = list(np.linspace(hi_g, hi, n_rest + 1)[1:]) if hi > hi_g and n_rest > 0 else []
    f = np.array(below + list(np.geomspace(lo_g, hi_g, n_g)) + above)
    owners = (external[0],) * len(below) + (gimbal[0],) * n_g + (external[0],) * len(above)
    return f, owners


def table_phases(cfg: Config, freqs: np.ndarray, owners: tuple[str, ...], model: str) -> np.ndarray:
    """arg G' at each breakpoint, in its owner's loop and operating point, unwrapped along the table."""
    out = np.zeros(len(freqs))
    owners_arr = np.array(owners)
    for name in dict.fromkeys(owners):
        mask = owners_arr == name
        out[mask] = np.atleast_1d(resonator_phases(cfg, name, freqs[mask], model))
    return np.unwrap(out)
