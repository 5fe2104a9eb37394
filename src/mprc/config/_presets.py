"""The built-in configurations (`PRESETS`) and the one every command uses when none is named."""

from __future__ import annotations

from typing import Any

from mprc.config._field import ConfigError
from mprc.config._values import Config

PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    # the paper's gains made safe for the 1 kHz discrete speed loop: eps_Omega = 0.6 is
    # marginal at 10000 rpm (twice it diverges) and unstable with schedule (36) for Omega from
    # 910 to about 955 rad/s; 0.2 keeps the whole envelope stable, with a gain margin of about 4
    "corrected": {"mprc.eps_Omega": 0.2},
    "ideal": {
        "disturbance.friction": False,
    },
    # the paper's sensors (16-bit ADC, 20-bit resolver) and a resolver-to-digital tracking
    # observer: at 6000 rad/s it leaves a 15 degree speed-loop margin and differentiates the
    # resolver's 6 urad steps into a few mrad/s of speed noise (faster: more noise, slower: less
    # margin). A 48 V bus: the experiment's 60 omega ripple (Table 3) takes about 2.1 N m of
    # cogging, whose cancelling current needs about 14 V of R i alone; a 28 V bus (16.2 V in dq)
    # would saturate the inverter 14% of the time, which the paper's waveforms do not show.
    "realistic": {
        "inverter.V_dc_V": 48.0,
        "mprc.eps_Omega": 0.2,
        "sensors.current_quantization": True,
        "sensors.resolver_quantization": True,
        "sensors.speed_chain": "tracking_observer",
        "sensors.observer_bandwidth_rad_s": 6000.0,
    },
    # a second built-in servo: a 10-pole, 12-slot direct-drive gimbal motor (p = 5, Nco = lcm(10, 12) = 60),
    # its electrical values assumed (a motor of the paper's size and torque constant), the paper's
    # gimbal and rotor; cogging at 60 omega, flux harmonics at the 6th and 12th electrical orders (30 and
    # 60 omega), and a bank for them: speed resonators at 30 and 60 omega and at Omega, current
    # resonators at the 6th and 12th electrical orders, every phase from the automatic synthesis
    "gimbal-12s10p": {
        "motor.pole_pairs": 5,
        "motor.slots": 12,
        "mprc.eps_Omega": 0.2,
        "resonator": [
            {"loop": "current", "angle": "electrical", "order": 6, "schedule": "auto"},
            {"loop": "current", "angle": "electrical", "order": 12, "schedule": "auto"},
            {"loop": "speed", "angle": "mechanical", "order": 30, "schedule": "auto"},
            {"loop": "speed", "angle": "mechanical", "order": 60, "schedule": "auto"},
            {"loop": "speed", "angle": "external", "order": 1, "schedule": "auto"},
        ],
    },
}


#: the preset every command and API uses when none is named: the paper's servo with the gain
#: that `mprc design` finds stable over the whole envelope (tests/test_presets.py checks it)
DEFAULT_PRESET = "corrected"


def preset(name: str) -> Config:
    """The built-in configuration ``name`` (one of PRESETS)."""
    if name not in PRESETS:
        raise ConfigError(f"preset = {name!r} is invalid: expected one of {', '.join(PRESETS)}")
    return Config(PRESETS[name])
