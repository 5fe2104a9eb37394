"""The paper's gains under each PI discretization: their verdict and the largest stable eps_Omega.

The paper does not say how its DSP discretized the PIs ``C(s) = Kp + Ki/s`` (``current.form``,
``speed.form``: backward Euler, forward Euler or Tustin, core/control/include/mprc/pi.h), and the verdict
on its eps_Omega = 0.6 depends on it. `pi_form_table` computes, for each form (both PIs in it),
on the discrete loop the simulator runs (`DiscreteLoop`):

- the speed PI's phase margin at 1 kHz (the PI loop alone);
- at the paper's rotor speeds (6000 and 10000 rpm) and gimbal speed 1 rad/s, with every
  resonator on and the paper's schedules: the spectral radius with the paper's gains, and the
  largest stable eps_Omega of that complete loop (the first crossing from 0, by
  `ResonatorLoop.largest_stable_gain` with the other resonators in the loop), and that of the
  rotor resonator alone beside PI (`largest_stable_eps`, as in the design report);
- the frozen-frequency envelope scan with the paper's gains (`stability_scan`).
"""

from __future__ import annotations

from collections.abc import Sequence

import control as ct
import numpy as np

from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.envelope import stability_scan
from mprc.analysis.gain_limits import largest_stable_eps
from mprc.analysis.resonator_loop import ResonatorLoop
from mprc.config import Config, preset
from mprc.controllers.schedule_choice import paper_schedules
from mprc.units import RPM
from mprc.config.bank import bank, names
from mprc.config.capacities import PI_FORMS

__all__ = ["PAPER_ROTOR_SPEEDS_RAD_S", "complete_loop_eps_omega_limit", "pi_form_table"]

#: the paper's rotor speeds, 6000 and 10000 rpm [rad/s]
PAPER_ROTOR_SPEEDS_RAD_S = (6000 * RPM, 10000 * RPM)


def rotor_resonator(cfg: Config) -> str:
    """The name of the bank's rotor-speed resonator of eq. (24) (speed loop, external angle, order 1)."""
    name = next((d.name for d in bank(cfg) if d.loop == "speed" and d.external and d.order == 1), None)
    if name is None:
        raise ValueError(
            "the bank has no rotor-speed resonator (speed loop, external angle, order 1): "
            "eps_Omega has nothing to scale"
        )
    return name


def complete_loop_eps_omega_limit(
    cfg: Config, rotor_speed_rad_s: float, omega_rad_s: float = 1.0, schedules=None
) -> float:
    """Largest stable eps_Omega at rotor speed Omega with every other resonator of ``cfg`` in the loop.

    The rotor resonator at Omega with the paper's phase (or ``schedules``), closed around the
    lifted loop that holds the PIs and the other resonators frozen at ``omega_rad_s``; the first
    crossing of the unit circle from eps_Omega = 0 (`ResonatorLoop.largest_stable_gain`).

    Parameters
    ----------
    cfg : Config
        Gains (``mprc.eps_v`` scales eps_Omega), PI forms, switches and rates.
    rotor_speed_rad_s : float
        Omega [rad/s], below the speed loop's Nyquist frequency.
    omega_rad_s : float
        Gimbal speed [rad/s].
    schedules : dict of str -> Schedule, optional
        Phases (default the paper's (34)-(36)).

    Returns
    -------
    float
        The limit as eps_Omega [-]: 0 if unstable at any gain, inf if stable up to 1e4 times
        the configured gain.
    """
    schedules = schedules or paper_schedules(cfg)
    rotor = rotor_resonator(cfg)
    others = [name for name in names(cfg) if name != rotor]
    loop = ResonatorLoop(cfg, rotor, rotor_speed_rad_s, omega_rad_s, others=others, schedules=schedules)
    ref = cfg["mprc.eps_v"] * (cfg["mprc.eps_Omega"] or 1.0)
    theta = float(schedules[rotor].theta(rotor_speed_rad_s))
    return loop.largest_stable_gain(theta, ref) / cfg["mprc.eps_v"]


def pi_form_table(
    cfg: Config | None = None,
    rotor_speeds_rad_s: Sequence[float] = PAPER_ROTOR_SPEEDS_RAD_S,
    omega_rad_s: float = 1.0,
    forms: Sequence[str] = PI_FORMS,
    scan_grid=None,
) -> dict:
    """The paper's gains under each PI form: verdicts and largest stable eps_Omega, computed.

    Parameters
    ----------
    cfg : Config, optional
        The loop (default the ``paper`` preset); each form replaces ``current.form`` and
        ``speed.form``.
    rotor_speeds_rad_s : sequence of float
        Rotor speeds of the point verdicts and limits [rad/s] (default 6000 and 10000 rpm).
    omega_rad_s : float
        Gimbal speed of the points [rad/s] (the paper's cases 2: 1 rad/s).
    forms : sequence of str
        PI forms (`mprc.config.capacities.PI_FORMS`).
    scan_grid : (omegas, rotor_speeds), optional
        Grid of the envelope scan (default `mprc.analysis.envelope.default_grid`).

    Returns
    -------
    dict
        ``eps_Omega``: the configured eps_Omega; ``omega_rad_s``; ``forms``: per form a dict with
        ``speed_pi_phase_margin_deg`` (the speed PI loop alone at 1 kHz, at ``omega``),
        ``points`` (per rotor speed: ``Omega_rad_s``, ``spectral_radius`` of the complete loop
        with the configured gains, ``stable``, ``largest_stable_eps_Omega`` of the complete loop
        and ``largest_stable_eps_Omega_alone``, the rotor resonator alone beside PI),
        ``stable_at_points`` (all points stable), ``envelope_stable`` and ``envelope_worst``
        (`StabilityScan.worst`).
    """
    base = cfg or preset("paper")
    out = {"eps_Omega": base["mprc.eps_Omega"], "omega_rad_s": float(omega_rad_s), "forms": {}}
    for form in forms:
        c = base.replace({"current.form": form, "speed.form": form})
        schedules = paper_schedules(c)
        _, pm_deg, *_ = ct.margin(DiscreteLoop(c, omega_rad_s).speed_open_loop_ss())
        alone = largest_stable_eps(c, rotor_resonator(c), list(rotor_speeds_rad_s), schedules)
        points = []
        for W, lim_alone in zip(rotor_speeds_rad_s, np.atleast_1d(alone)):
            rho = DiscreteLoop(c, omega_rad_s, W, names(c), schedules).spectral_radius()
            points.append(
                {
                    "Omega_rad_s": float(W),
                    "spectral_radius": float(rho),
                    "stable": bool(rho < 1.0),
                    "largest_stable_eps_Omega": float(
                        complete_loop_eps_omega_limit(c, W, omega_rad_s, schedules)
                    ),
                    "largest_stable_eps_Omega_alone": float(lim_alone),
                }
            )
        scan = stability_scan(c, schedules, *(scan_grid or ()))
        out["forms"][form] = {
            "speed_pi_phase_margin_deg": float(pm_deg),
            "points": points,
            "stable_at_points": all(p["stable"] for p in points),
            "envelope_stable": bool(scan.stable),
            "envelope_worst": scan.worst,
        }
    return out
