"""The largest stable gain of a resonator alone beside PI, and its discrete root locus (eq. 20/30 on the lifted loop)."""

from __future__ import annotations

import numpy as np

from mprc.analysis.resonator_loop import largest_stable_gains, resonator_loop
from mprc.analysis.resonators import gain_field, gain_per_field, resonator_def, resonator_gain
from mprc.config import Config
from mprc.config.schedules import Schedule, paper_schedule

__all__ = ["largest_stable_eps", "root_locus_discrete"]


def _gain_to_field(cfg: Config, name: str, gain):
    """A gain eps as the value of the resonator's configuration field (`gain_field`: eps_Omega = gain / eps_v)."""
    scale = gain_per_field(cfg, name)
    if scale == 0:
        raise ValueError(
            f"the gain per {gain_field(cfg, name)} of {name} is 0: its limit cannot be given as "
            f"{gain_field(cfg, name)}"
        )
    return np.asarray(gain) / scale


def largest_stable_eps(
    cfg: Config, name: str, freqs_rad_s, schedules: dict[str, Schedule] | None = None
) -> np.ndarray:
    """Largest stable gain of resonator ``name`` alone beside PI, at each resonant frequency, in the discrete loop.

    Parameters
    ----------
    cfg : Config
    name : str
        The resonator.
    freqs_rad_s : array_like
        Resonant frequencies [rad/s], positive.
    schedules : dict of str -> Schedule, optional
        Phases (default the paper's (34)-(36)).

    Returns
    -------
    ndarray
        The limit as the value of the resonator's configuration field (`gain_field`: eps_i,
        eps_v, a row's gain, or eps_Omega relative to the configured eps_v) at full fade; 0 where the
        emergence condition fails, inf where no gain up to 1e4 times the configured one
        destabilizes.
    """
    d = resonator_def(cfg, name)
    schedule = (schedules or {}).get(name) or paper_schedule(d, cfg["motor.pole_pairs"])
    w = np.atleast_1d(np.asarray(freqs_rad_s, dtype=float))
    ref = resonator_gain(cfg, name) or (1e4 if d.loop == "current" else 1e3)
    limits = largest_stable_gains(
        [resonator_loop(cfg, name, float(x)) for x in w],
        [float(schedule.theta(x)) for x in w],
        [ref] * w.size,
    )
    return np.asarray(_gain_to_field(cfg, name, limits)).reshape(np.shape(freqs_rad_s))


def root_locus_discrete(cfg: Config, name: str, w0_rad_s: float, theta_rad: float, eps) -> np.ndarray:
    """Eigenvalues of the lifted loop with resonator ``name`` at ``w0``, for each gain (the discrete eq. 20/30).

    ``eps`` is in the resonator's configuration field (`gain_field`: eps_Omega relative to eps_v),
    the gain g = eps `gain_per_field`. Returns the z-plane eigenvalues, shape ``(len(eps), n)``;
    ``log(z) / T_speed`` are the s-plane roots. The root starting at ``exp(j w0 T)`` leaves along
    ``-(g/2) e^{j theta} G'`` (eqs. 22, 32). Checked against `DiscreteLoop`'s closed-loop poles
    and that direction in tests/test_gain_limits.py.
    """
    gains = np.atleast_1d(np.asarray(eps, dtype=float)) * gain_per_field(cfg, name)
    return resonator_loop(cfg, name, float(w0_rad_s)).eigenvalues(gains, theta_rad)
