"""The verdict of an envelope scan: stable, marginal or unstable, and where the slowest mode sits.

A scan (`mprc.analysis.envelope.StabilityScan`) is ``unstable`` when a point has a spectral radius
of at least 1, ``marginal`` when every point is below 1 but the slowest mode's time constant
tau = -T_speed / ln(rho) at the worst point exceeds ``mprc.marginal_time_constant_s`` (it decays so
slowly that the resonators which meet there hardly converge), and ``stable`` otherwise. The
resonators that meet there are the bank's rows whose frequency at the worst point lies within
`MEET` of the mode's frequency (in the loop of the mode's largest participant, when that is a
resonator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mprc.config import Config
from mprc.config.bank import bank

__all__ = ["VERDICTS", "MEET", "EnvelopeVerdict", "envelope_verdict"]

VERDICTS = ("stable", "marginal", "unstable")
#: relative distance |w0 - w_mode| / w_mode within which a resonator counts as meeting at the mode
MEET = 0.1


@dataclass(frozen=True)
class EnvelopeVerdict:
    """The verdict of one envelope scan.

    Attributes
    ----------
    verdict : str
        One of `VERDICTS`.
    time_constant_s : float
        The slowest mode's -T/ln(rho) at the worst point [s] (inf at rho = 1; negative when unstable).
    limit_s : float
        ``mprc.marginal_time_constant_s`` [s].
    frequency_rad_s : float
        The slowest mode's frequency [rad/s].
    omega_rad_s, Omega_rad_s : float
        The worst point [rad/s].
    meeting : tuple of (str, float)
        The resonators (name, frequency at the worst point [rad/s]) near the mode's frequency.
    """

    verdict: str
    time_constant_s: float
    limit_s: float
    frequency_rad_s: float
    omega_rad_s: float
    Omega_rad_s: float
    meeting: tuple[tuple[str, float], ...]

    def as_dict(self) -> dict:
        tau = self.time_constant_s
        return {
            "verdict": self.verdict,
            "time_constant_s": tau if math.isfinite(tau) else None,
            "time_constant_limit_s": self.limit_s,
            "frequency_rad_s": self.frequency_rad_s,
            "omega_rad_s": self.omega_rad_s,
            "Omega_rad_s": self.Omega_rad_s,
            "meeting": [{"resonator": name, "frequency_rad_s": w} for name, w in self.meeting],
            "message": self.sentence(),
        }

    def sentence(self) -> str:
        """The marginal verdict in words (empty unless marginal)."""
        return f"MARGINAL: {self.detail()}" if self.verdict == "marginal" else ""

    def detail(self) -> str:
        """The slowest mode: where, its frequency and time constant against the limit, which resonators meet there."""
        meet = (
            " and ".join(f"{name} ({w:.4g} rad/s)" for name, w in self.meeting) + " meet there"
            if self.meeting
            else "no resonator runs near it"
        )
        return (
            f"the slowest mode, at {self.frequency_rad_s:.4g} rad/s (omega {self.omega_rad_s:.3g} rad/s, "
            f"Omega {self.Omega_rad_s:.4g} rad/s), has a time constant of {self.time_constant_s:.3g} s, "
            f"{'above' if self.time_constant_s > self.limit_s else 'within'} mprc.marginal_time_constant_s = "
            f"{self.limit_s:g} s; {meet}"
        )


def envelope_verdict(cfg: Config, scan) -> EnvelopeVerdict:
    """The verdict of ``scan`` (a `StabilityScan` of ``cfg``) against ``mprc.marginal_time_constant_s``."""
    w = scan.worst
    limit = cfg["mprc.marginal_time_constant_s"]
    tau = w["time_constant_s"]
    verdict = "unstable" if not scan.stable else ("marginal" if tau > limit else "stable")
    return EnvelopeVerdict(
        verdict, tau, limit, w["frequency_rad_s"], w["omega_rad_s"], w["Omega_rad_s"], _meeting(cfg, w)
    )


def _meeting(cfg: Config, worst: dict) -> tuple[tuple[str, float], ...]:
    """The rows within `MEET` of the worst mode's frequency at the worst point, nearest first."""
    defs = bank(cfg)
    p = cfg["motor.pole_pairs"]
    loops = {d.loop for d in defs if d.name == worst["mode"]} or {d.loop for d in defs}
    wm = worst["frequency_rad_s"]
    near = [
        (d.name, float(d.frequency_rad_s(p, worst["omega_rad_s"], worst["Omega_rad_s"])))
        for d in defs
        if d.loop in loops
    ]
    near = [(name, w0) for name, w0 in near if abs(w0 - wm) <= MEET * wm]
    return tuple(sorted(near, key=lambda item: abs(item[1] - wm)))
