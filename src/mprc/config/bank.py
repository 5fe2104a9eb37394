"""The resonator bank: every resonant controller of the servo as a row of data, declared once.

A row of the configuration's ``[[resonator]]`` table becomes a `ResonatorDef`: its loop, the angle
whose harmonic it follows, the order, the gain, the phase schedule, the current-loop axes and what
it does at low gimbal speed. Its name is derived from the definition (``speed_mech_60``,
``current_elec_6``, ``speed_ext_1``) and names it everywhere: schedules, the design's JSON, the
exported C. The C struct is ``mprc_resonator_def`` (core/control/include/mprc/servo.h); the enums below are
in the order of its C enums (checked against the C tables when the core loads).

Resonant frequency of a row, from the measured gimbal speed omega and external speed Omega:
``electrical`` order p |omega|, ``mechanical`` order |omega|, ``external`` order |Omega|.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mprc.config.capacities import CAPACITIES

__all__ = [
    "LOOPS",
    "ANGLES",
    "LOW_SPEED",
    "AXES",
    "RES_MAX",
    "ResonatorDef",
    "PAPER_BANK",
    "bank",
    "parse_name",
    "names",
    "by_name",
    "default_low_speed",
    "default_gain",
]

#: the C enums mprc_loop, mprc_angle and mprc_low_speed (mprc/enums.h), in their order
LOOPS = ("current", "speed")
ANGLES = ("electrical", "mechanical", "external")
LOW_SPEED = ("none", "fade", "hold")
#: current-loop axes as the C bits MPRC_AXIS_D = 1, MPRC_AXIS_Q = 2
AXES = {"d": 1, "q": 2, "dq": 3}
#: resonators a bank holds, in any split between the loops (MPRC_RES_MAX, as the library was built)
RES_MAX = CAPACITIES["MPRC_RES_MAX"]

_SHORT = {"electrical": "elec", "mechanical": "mech", "external": "ext"}

#: the paper's four resonators (eqs. 14 and 24): current loop at the 6th and 12th electrical
#: orders on both axes, speed loop at 60 omega (the cogging order Nco = 60 of its 20-pole, 60-slot
#: motor, also the 6th electrical) and at the rotor speed Omega (gain eps_v eps_Omega)
PAPER_BANK = (
    {"loop": "current", "angle": "electrical", "order": 6},
    {"loop": "current", "angle": "electrical", "order": 12},
    {"loop": "speed", "angle": "mechanical", "order": 60},
    {"loop": "speed", "angle": "external", "order": 1},
)


def default_low_speed(loop: str, angle: str) -> str:
    """What a row does at low gimbal speed unless it says: the current loop fades (the paper's
    rule below 0.1 rad/s), the speed loop hands over (holds its phasor in the angle), an external
    angle's resonator runs at every gimbal speed."""
    if angle == "external":
        return "none"
    return "fade" if loop == "current" else "hold"


def default_gain(cfg, loop: str, angle: str) -> tuple[tuple[str, ...], float]:
    """The gain of a row without one: the configuration fields whose product it is, and its value.

    The current loop's ``mprc.eps_i`` [V/(A s)]; the speed loop's ``mprc.eps_v`` [A/rad], times
    ``mprc.eps_Omega`` (dimensionless) on the external angle (eq. 24: eps_v eps_Omega). The last
    field is the one that sets this row's gain alone (eps_Omega relative to eps_v).
    """
    if loop == "current":
        fields = ("mprc.eps_i",)
    elif angle == "external":
        fields = ("mprc.eps_v", "mprc.eps_Omega")
    else:
        fields = ("mprc.eps_v",)
    return fields, math.prod(cfg[f] for f in fields)


@dataclass(frozen=True)
class ResonatorDef:
    """One resonator of the bank, with every default resolved.

    Attributes
    ----------
    loop : ``current`` or ``speed``
    angle : ``electrical``, ``mechanical`` or ``external``
    order : int - harmonic of that angle, >= 1
    gain : float - eps [V/(A s)] in the current loop, [A/rad] in the speed loop
    schedule : str - ``paper``, ``auto`` or the name of a schedule table
    axes : ``d``, ``q`` or ``dq`` - current loop only (the speed loop has one input)
    low_speed : ``none``, ``fade`` or ``hold`` (core/control/include/mprc/servo.h)
    fade_low_rad_s, fade_high_rad_s : float - its fade band in |omega| [rad/s]
    """

    loop: str
    angle: str
    order: int
    gain: float
    schedule: str = "paper"
    axes: str = "dq"
    low_speed: str = "fade"
    fade_low_rad_s: float = 0.08
    fade_high_rad_s: float = 0.1

    @property
    def name(self) -> str:
        """``<loop>_<elec|mech|ext>_<order>``: unique in a bank."""
        return f"{self.loop}_{_SHORT[self.angle]}_{self.order}"

    @property
    def external(self) -> bool:
        """It follows the external (rotor) angle, not the gimbal's."""
        return self.angle == "external"

    def multiple(self, pole_pairs: int) -> int:
        """Its resonant frequency over the speed of its angle source: order p (electrical), or order."""
        return self.order * pole_pairs if self.angle == "electrical" else self.order

    def frequency_rad_s(self, pole_pairs: int, omega_rad_s, rotor_speed_rad_s):
        """Resonant frequency w0 at gimbal speed omega and external speed Omega [rad/s] (arrays work)."""
        return self.multiple(pole_pairs) * abs(rotor_speed_rad_s if self.external else omega_rad_s)

    @property
    def sites(self) -> tuple[str, ...]:
        """Where it sits in the loop model (`mprc.analysis.discrete`): ``current_d``/``current_q`` or ``speed``."""
        if self.loop == "speed":
            return ("speed",)
        return tuple(f"current_{axis}" for axis in ("q", "d") if axis in self.axes)

    def fade(self, omega_abs_rad_s: float) -> float:
        """The low-speed weight f at |omega| (1 for ``none``)."""
        if self.low_speed == "none":
            return 1.0
        f = (omega_abs_rad_s - self.fade_low_rad_s) / (self.fade_high_rad_s - self.fade_low_rad_s)
        return min(1.0, max(0.0, f))

    def effective_gain(self, omega_abs_rad_s: float) -> float:
        """Its gain into the loop at |omega|: eps f^2 when it fades (input and output), eps f when it
        hands over (input only), eps otherwise."""
        f = self.fade(omega_abs_rad_s)
        return self.gain * (f * f if self.low_speed == "fade" else f)


def bank(cfg) -> tuple[ResonatorDef, ...]:
    """The configuration's resonators, every default resolved: a row without ``gain`` takes
    `default_gain`, without fade band the ``mprc.fade_*`` one, without ``low_speed`` `default_low_speed`.
    Computed once per configuration (a Config does not change)."""
    cached = getattr(cfg, "_bank", None)
    if cached is not None:
        return cached
    out = []
    for row in cfg["resonator"]:
        loop, angle = row["loop"], row["angle"]
        gain = row["gain"] if row["gain"] is not None else default_gain(cfg, loop, angle)[1]
        low = row["low_speed"] if row["low_speed"] != "auto" else default_low_speed(loop, angle)
        lo = row["fade_low_rad_s"] if row["fade_low_rad_s"] is not None else cfg["mprc.fade_low_rad_s"]
        hi = row["fade_high_rad_s"] if row["fade_high_rad_s"] is not None else cfg["mprc.fade_high_rad_s"]
        out.append(
            ResonatorDef(loop, angle, row["order"], float(gain), row["schedule"], row["axes"], low, lo, hi)
        )
    cfg._bank = tuple(out)
    return cfg._bank


def names(cfg) -> tuple[str, ...]:
    """The names of the configuration's resonators, in bank order."""
    return tuple(d.name for d in bank(cfg))


def by_name(cfg) -> dict[str, ResonatorDef]:
    """The configuration's resonators by name."""
    return {d.name: d for d in bank(cfg)}


def parse_name(name: str) -> tuple[str, str, int] | None:
    """(loop, angle, order) of a derived name such as ``speed_mech_60``; None if it is not one."""
    parts = name.split("_")
    long = {v: k for k, v in _SHORT.items()}
    if (
        len(parts) != 3
        or parts[0] not in LOOPS
        or parts[1] not in long
        or not parts[2].isdigit()
        or int(parts[2]) < 1
    ):
        return None
    return parts[0], long[parts[1]], int(parts[2])
