"""The controller's parameters as the C core takes them: each dataclass mirrors one struct of
core/control/include/mprc (units there), the bank as `ResonatorDef` rows with their schedules by name."""

from __future__ import annotations

from dataclasses import dataclass, field

from mprc.config.bank import ResonatorDef
from mprc.config.schedules import Schedule

__all__ = ["EsoParams", "RcDef", "FfDef", "ServoParams"]


@dataclass(frozen=True)
class EsoParams:
    """Mirror of ``mprc_eso_params`` (core/control/include/mprc/eso.h): ``on`` (a C bool), the bandwidth w_o
    [rad/s], b0 = K_T / J [rad/s^2 per A] of the controller's model, the ADRC gain k_c = w_c / b0
    [A s/rad] (0: the ESO beside the PI), the harmonics as (angle, order) pairs (angle: ``electrical``,
    ``mechanical`` or ``external``), their bandwidth w_h and w_min [rad/s]."""

    on: int = 0
    bandwidth_rad_s: float = 0.0
    b0_rad_s2_per_A: float = 0.0
    gain_As_per_rad: float = 0.0
    harmonics: tuple[tuple[str, int], ...] = ()
    harmonic_bandwidth_rad_s: float = 0.0
    harmonic_min_rad_s: float = 0.0


@dataclass(frozen=True)
class RcDef:
    """Mirror of ``mprc_rc_def`` (core/control/include/mprc/rc.h): the table's angle (``mechanical`` or
    ``external``), its order, N bins, k_r, q and the lead m [speed samples]."""

    angle: str
    order: int
    n_bins: int
    gain: float
    q: float
    lead_samples: float


@dataclass(frozen=True)
class FfDef:
    """Mirror of ``mprc_ff_def`` (core/control/include/mprc/ff.h): the feedforward table [A] over one period
    of ``order`` theta_m (its length N, a power of two; empty: none)."""

    order: int = 1
    table_A: tuple[float, ...] = ()


@dataclass
class ServoParams:
    """Mirror of ``mprc_servo_params`` (units in core/control/include/mprc/servo.h); the bank as
    `ResonatorDef` rows with their schedules by name."""

    ts_current_s: float
    ts_speed_s: float
    kp_current_V_per_A: float
    ki_current_V_per_As: float
    kp_speed_As_per_rad: float
    ki_speed_A_per_rad: float
    v_max_V: float
    iq_max_A: float
    pole_pairs: float
    hold_decay_s: float
    resonators: tuple[ResonatorDef, ...] = ()
    schedules: dict[str, Schedule] = field(default_factory=dict)
    current_form: str = "backward"  # one of PI_FORMS (mprc_pi_form in C)
    speed_form: str = "backward"
    eso: EsoParams = EsoParams()
    rc: tuple[RcDef, ...] = ()  # the C n_rc and rc[]
    ff: FfDef = FfDef()
