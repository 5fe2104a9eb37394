"""A bank's resonator as the analysis sees it: its definition by name, its gain and the configuration
field that sets it, the resonant frequencies it covers, its table breakpoints and its operating point.

Operating points: the gimbal-angle resonators are evaluated at the gimbal speed that puts them
at w0 (``omega = w0 / multiple``, e.g. ``w0 / (6 p)``), the external-angle ones at a nominal gimbal speed
(1 rad/s; its G' changes by less than 0.1 degree between 0.1 and 2 rad/s, since the gimbal speed
only enters through the back-EMF cross-coupling and the friction slope).
"""

from __future__ import annotations

import math

import numpy as np

from mprc.config.capacities import SCHEDULE_MAX
from mprc.config.bank import ResonatorDef, bank, by_name, default_gain
from mprc.config import Config
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S

__all__ = [
    "NOMINAL_OMEGA_RAD_S",
    "resonator_def",
    "gain_field",
    "gain_per_field",
    "resonator_gain",
    "frequency_range",
    "table_frequencies",
    "operating_speed",
]

#: gimbal speed at which the rotor resonator's G' is evaluated [rad/s]
NOMINAL_OMEGA_RAD_S = 1.0


def resonator_def(cfg: Config, name: str) -> ResonatorDef:
    """The definition of the bank's resonator ``name``; ValueError naming the bank's if there is none."""
    defs = by_name(cfg)
    if name not in defs:
        raise ValueError(f"resonator {name!r} is unknown: expected one of {', '.join(defs)}")
    return defs[name]


def _gain_fields(cfg: Config, name: str) -> tuple[str, ...]:
    """The configuration fields whose product is resonator ``name``'s gain: its row's ``resonator[i].gain``,
    or for a row without one `mprc.config.bank.default_gain`'s."""
    d = resonator_def(cfg, name)
    i = [e.name for e in bank(cfg)].index(name)
    if cfg["resonator"][i]["gain"] is not None:
        return (f"resonator[{i + 1}].gain",)
    return default_gain(cfg, d.loop, d.angle)[0]


def gain_field(cfg: Config, name: str) -> str:
    """The configuration field that sets resonator ``name``'s gain: its row's ``resonator[i].gain``, or
    for a row without one ``mprc.eps_i``, ``mprc.eps_v`` or (external angle, speed loop, eq. 24)
    ``mprc.eps_Omega``, relative to eps_v (the last of `mprc.config.bank.default_gain`'s fields)."""
    return _gain_fields(cfg, name)[-1]


def gain_per_field(cfg: Config, name: str) -> float:
    """The resonator's gain per unit of its `gain_field`: the product of the other fields of its gain
    (``mprc.eps_v`` [A/rad] for ``mprc.eps_Omega``), else 1."""
    return math.prod(cfg[f] for f in _gain_fields(cfg, name)[:-1])


def resonator_gain(cfg: Config, name: str) -> float:
    """The resonator's gain eps at full fade [A/rad for speed, V/(A s) for current]."""
    return resonator_def(cfg, name).gain


def frequency_range(
    cfg: Config, name: str, omega_range_rad_s=GIMBAL_RANGE_RAD_S, rotor_range_rad_s=ROTOR_RANGE_RAD_S
) -> tuple[float, float]:
    """Resonant frequencies [rad/s] the resonator ``name`` covers over the operating ranges.

    Its multiple (`mprc.config.bank.ResonatorDef.multiple`) of the gimbal speed range, or of the rotor's.
    """
    d = resonator_def(cfg, name)
    k = d.multiple(cfg["motor.pole_pairs"])
    lo, hi = rotor_range_rad_s if d.external else omega_range_rad_s
    return k * float(lo), k * float(hi)


def table_frequencies(cfg: Config, name: str, points: int = SCHEDULE_MAX, **ranges) -> np.ndarray:
    """Table breakpoints over the resonator's range: geometric for the gimbal resonators, linear for the rotor's."""
    if not 2 <= points <= SCHEDULE_MAX:
        raise ValueError(f"points = {points!r} is invalid: expected an integer in [2, {SCHEDULE_MAX}]")
    lo, hi = frequency_range(cfg, name, **ranges)
    return (
        np.linspace(lo, hi, points)
        if resonator_def(cfg, name).external or lo <= 0
        else np.geomspace(lo, hi, points)
    )


def operating_speed(cfg: Config, name: str, w0_rad_s, nominal_omega_rad_s: float = NOMINAL_OMEGA_RAD_S):
    """Gimbal speed [rad/s] at which resonator ``name`` runs at ``w0_rad_s`` (nominal on the external angle)."""
    d = resonator_def(cfg, name)
    w = np.asarray(w0_rad_s, dtype=float)
    if d.external:
        return np.full(w.shape, float(nominal_omega_rad_s))
    return w / d.multiple(cfg["motor.pole_pairs"])
