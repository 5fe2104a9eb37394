"""The built-in studies of `mprc sweep --study NAME`, as spec tables."""

from __future__ import annotations

import json

from mprc.config import DEFAULT_PRESET
from mprc.errors import InputError
from mprc.studies.sweeps.spec import Spec, parse_spec

__all__ = ["STUDIES", "ROBUSTNESS_GOAL_DB", "study"]

#: goal of the robustness study: every run settled, and at least this suppression at the 5th percentile [dB]
ROBUSTNESS_GOAL_DB = 30.0
#: the built-in studies (`mprc sweep --study NAME`), as spec tables
STUDIES: dict[str, dict] = {
    # does the default design hold on the hardware: the plant known to +-10 % (J), +-5 % (K_T),
    # +-20 % (L, R_s), +-50 % (disturbance amplitudes), one 50 us tick of extra delay in the speed
    # path or not, the rotor anywhere from 6000 to 10000 rpm; the controller designed on the nominal plant
    "robustness": {
        "base": {"preset": DEFAULT_PRESET},
        "scenario": {
            "controller": "mprc",
            "speed": 1.0,
            "rotor_rpm": 10000,
            "duration_s": 2.0,
            "compensation_on_s": 0.25,
        },
        "vary": {
            "gimbal.J_kgm2": {"uniform_pct": 10},
            "motor.K_T_Nm_per_A": {"uniform_pct": 5},
            "motor.L_d_H": {"uniform_pct": 20},
            "motor.L_q_H": {"uniform_pct": 20},
            "motor.R_s_ohm": {"uniform_pct": 20},
            "cogging[1].T_Nm": {"uniform_pct": 50},
            "flux[1].psi_d_Wb": {"uniform_pct": 50},
            "flux[1].psi_q_Wb": {"uniform_pct": 50},
            "flux[2].psi_d_Wb": {"uniform_pct": 50},
            "flux[2].psi_q_Wb": {"uniform_pct": 50},
            "sampling.speed_delay_ticks": {"values": [0, 1]},
            "scenario.rotor_rpm": {"range": [6000, 10000]},
        },
        "plan": {"method": "sobol", "n": 1000, "seed": 1, "mismatch": True},
        "metrics": {
            "harmonics_rad_s": [60, "rotor"],
            "goal_dB": ROBUSTNESS_GOAL_DB,
            "map": ["scenario.rotor_rpm", "gimbal.J_kgm2"],
        },
    },
}


def study(name: str) -> Spec:
    """The built-in study ``name`` (one of STUDIES) as a Spec."""
    if name not in STUDIES:
        raise InputError(f"--study {name!r} is invalid: expected one of {', '.join(STUDIES)}")
    return parse_spec(json.loads(json.dumps(STUDIES[name])))
