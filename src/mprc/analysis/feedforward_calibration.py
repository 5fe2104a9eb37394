"""``mprc calibrate``: the anticogging feedforward table from a calibration move.

A move at constant speed in both directions under PI alone (simulated, or a measured log with the
angle and the current command): the current command needed to hold the speed, as a function of the
angle phi = order theta_m (one period of the cogging, order Nco by default), is fitted in each
direction either by K harmonic pairs of phi (the table is then the fitted series at the N bins
phi_i = 2 pi i / N) or, with K = 0, as the table's N entries themselves: the least-squares fit of
the table as the servo reads it, linear between the bins (each sample x = phi N / 2 pi weighs
T[floor x] by 1 - f and T[floor x + 1] by f, f = x - floor x). The two directions are averaged, which
cancels friction (its sign follows the direction); the mean is left to the PI's integrator. The table
is the feedforward ``--controller ff`` adds to iq_ref (`mprc_ff_def`, core/control/include/mprc/servo.h).

The torque the current holds, T = i_q (K_T + F(theta)), has a part that scales with the current:
the flux harmonics' F(theta) = 1.5 p sum (k psi_q,k + psi_d,k) cos(k p theta) [N m/A] of the
configuration's ``[[flux]]`` rows (`flux_torque_per_A`), whose orders k p theta can be multiples of
the cogging order. The cogging, which does not depend on the current, is identified from the
harmonic fit of i_q (K_T + F(theta)), not of K_T i_q (`FeedforwardCalibration.torque_Nm`); the table stays the
current the move needed, which is what cancels the cogging through the same F.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mprc.config import BY_NAME, Config
from mprc.config.capacities import FF_BINS_MAX
from mprc.errors import InputError
from mprc.sim.scenario import Profile, Scenario

__all__ = [
    "FeedforwardCalibration",
    "calibrate",
    "check_fit",
    "fit_table",
    "flux_torque_per_A",
    "simulated_move",
]


@dataclass(frozen=True)
class FeedforwardCalibration:
    """A fitted feedforward table.

    Attributes
    ----------
    order : int - periods of phi per mechanical turn
    table_A : tuple of float - the table [A], N entries at phi_i = 2 pi i / N
    harmonics : tuple of (k, amplitude [A], phase [rad]) - the averaged fit, i_q = A sin(k phi + phase)
        (K = 0: the first four orders below N / 2 of the table's discrete Fourier series)
    torque_Nm : tuple of float - the identified cogging torque at each k * order theta [N m]: the amplitudes
        of the fit of i_q (K_T + F(theta)), the current-dependent flux torque i_q F(theta) taken out
    periods : float - the periods of phi each direction covered
    load_dependent : tuple of (m, F [N m/A]) - the current-dependent part taken out of the fit: the flux
        torque F cos(m theta) per ampere of i_q at each mechanical order m (`flux_torque_per_A`)
    load_current_A : float - the mean current of the move, half the difference of the two directions'
        means [A] (the friction's): the load at which the flux torque was separated
    """

    order: int
    table_A: tuple[float, ...]
    harmonics: tuple[tuple[int, float, float], ...]
    torque_Nm: tuple[float, ...]
    periods: float
    load_dependent: tuple[tuple[int, float], ...] = ()
    load_current_A: float = 0.0

    def config(self, cfg: Config) -> Config:
        """``cfg`` with this table as ``ff.order`` and ``ff.table_A``."""
        return cfg.replace({"ff.order": self.order, "ff.table_A": list(self.table_A)})


def _interpolation_fit(phi, iq, bins: int):
    """The N entries T that fit ``iq`` at the angles ``phi`` [rad] best (least squares) as the servo reads
    the table: T[i] (1 - f) + T[i + 1] f at x = phi N / 2 pi, i = floor x, f = x - i, indices mod N."""
    x = np.mod(phi, 2 * np.pi) * bins / (2 * np.pi)
    i = np.floor(x).astype(int) % bins
    f = x - np.floor(x)
    j = (i + 1) % bins
    normal = np.zeros((bins, bins))
    for a, wa in ((i, 1.0 - f), (j, f)):
        for b, wb in ((i, 1.0 - f), (j, f)):
            np.add.at(normal, (a, b), wa * wb)
    rhs = np.bincount(i, (1.0 - f) * iq, bins) + np.bincount(j, f * iq, bins)
    return np.linalg.lstsq(normal, rhs, rcond=None)[0]


def flux_torque_per_A(cfg: Config) -> tuple[tuple[int, float], ...]:
    """The flux harmonics' torque per ampere of i_q, T = i_q sum F cos(m theta) (i_d = 0), as
    (mechanical order m = k p, F = 1.5 p (k psi_q,k + psi_d,k) [N m/A]) per ``[[flux]]`` row of
    electrical order k with a non-zero F; none with ``disturbance.flux`` off (the plant's T_e,
    core/sim/src/plant.c)."""
    if not cfg["disturbance.flux"]:
        return ()
    p = cfg["motor.pole_pairs"]
    rows = (
        (row["order"] * p, 1.5 * p * (row["order"] * row["psi_q_Wb"] + row["psi_d_Wb"]))
        for row in cfg["flux"]
    )
    return tuple((m, F) for m, F in rows if F)


def _harmonic_fit(phi, y, pairs: int):
    """Least squares of ``y`` by c_0 + sum c_s,k sin(k phi) + c_c,k cos(k phi), k = 1..``pairs``:
    [c_0, c_s,1, c_c,1, ...]."""
    cols = [np.ones(phi.size)] + [f(k * phi) for k in range(1, pairs + 1) for f in (np.sin, np.cos)]
    return np.linalg.lstsq(np.column_stack(cols), y, rcond=None)[0]


def check_fit(order: int, bins: int, pairs: int) -> None:
    """InputError unless the order is one of ``ff.order`` (0 for the cogging order Nco), N = ``bins`` a
    power of two in [4, `FF_BINS_MAX`] and 0 <= K = ``pairs`` < N / 2."""
    field = BY_NAME["ff.order"]
    if isinstance(order, bool) or not isinstance(order, int) or not field.lo <= order <= field.hi:
        raise InputError(
            f"--order = {order!r} is invalid: expected an integer in [{field.lo}, {field.hi}] "
            f"(0: the cogging order Nco)"
        )
    if bins < 4 or bins > FF_BINS_MAX or bins & (bins - 1):
        raise InputError(f"--bins = {bins} is invalid: expected a power of two in [4, {FF_BINS_MAX}]")
    if not 0 <= pairs < bins // 2:
        raise InputError(
            f"--pairs = {pairs} is invalid: expected 0 (the {bins} entries fitted directly) or an "
            f"integer in [1, {bins // 2 - 1}] (below N / 2)"
        )


def fit_table(
    theta_rad, iq_A, direction, order: int, bins: int, pairs: int, K_T_Nm_per_A: float, flux_Nm_per_A=()
) -> FeedforwardCalibration:
    """Fit the table from samples of the mechanical angle, the current command and the direction (+1, -1):
    K = ``pairs`` harmonic pairs of order theta, or with ``pairs`` 0 the N = ``bins`` entries themselves;
    and the cogging torque from i_q (K_T + F(theta)), F the current-dependent torque per ampere
    ``flux_Nm_per_A`` ((m, F) pairs of F cos(m theta): `flux_torque_per_A`).

    InputError when a direction is missing or covers less than one period of phi, or when the order, the
    bins or the pairs are out of range (`check_fit`).
    """
    check_fit(order, bins, pairs)
    theta, iq, sign = (np.asarray(v, dtype=float) for v in (theta_rad, iq_A, direction))
    # the first 4 orders below N / 2 of a direct fit (above it its series repeats them: aliases)
    pairs_reported = pairs or min(4, bins // 2 - 1)
    coef, cogging, means, periods = [], [], [], math.inf
    for d in (1.0, -1.0):
        keep = sign == d
        span = (np.ptp(theta[keep]) * order / (2 * math.pi)) if keep.any() else 0.0
        if span < 1.0:
            raise InputError(
                f"the calibration move {'forward' if d > 0 else 'backward'} covers {span:.3g} periods of "
                f"{order} theta: expected at least one (a longer move)"
            )
        periods = min(periods, span)
        phi = order * theta[keep]
        torque = iq[keep] * (K_T_Nm_per_A + sum(F * np.cos(m * theta[keep]) for m, F in flux_Nm_per_A))
        cogging.append(_harmonic_fit(phi, torque, pairs_reported))
        means.append(np.mean(iq[keep]))
        coef.append(
            _interpolation_fit(phi, iq[keep], bins) if pairs == 0 else _harmonic_fit(phi, iq[keep], pairs)
        )
    c = 0.5 * (coef[0] + coef[1])  # friction's sign follows the direction: it averages out
    t = 0.5 * (cogging[0] + cogging[1])
    grid = 2 * np.pi * np.arange(bins) / bins
    if pairs == 0:
        table = c - np.mean(c)  # the mean is the PI's
        # the table's discrete Fourier series: i_q = c_s sin(k phi) + c_c cos(k phi) at the bins
        c = np.concatenate(
            [
                [0.0],
                *[
                    (2 * np.mean(table * np.sin(k * grid)), 2 * np.mean(table * np.cos(k * grid)))
                    for k in range(1, pairs_reported + 1)
                ],
            ]
        )
    else:
        table = sum(
            c[2 * k - 1] * np.sin(k * grid) + c[2 * k] * np.cos(k * grid) for k in range(1, pairs + 1)
        )
    harm = tuple(
        (k, float(math.hypot(c[2 * k - 1], c[2 * k])), float(math.atan2(c[2 * k], c[2 * k - 1])))
        for k in range(1, pairs_reported + 1)
    )
    torque_Nm = tuple(float(math.hypot(t[2 * k - 1], t[2 * k])) for k in range(1, pairs_reported + 1))
    return FeedforwardCalibration(
        order,
        tuple(float(v) for v in table),
        harm,
        torque_Nm,
        periods,
        tuple((int(m), float(F)) for m, F in flux_Nm_per_A),
        float(0.5 * (means[0] - means[1])),
    )


def simulated_move(cfg: Config, speed_rad_s: float = 0.5, turns: float = 2.0, settle_s: float = 0.5):
    """The calibration move on the simulated plant under PI (rotor at rest): ``turns`` mechanical turns
    at +speed, then at -speed; returns (theta_m [rad], i_q_ref [A], direction) at the speed samples
    after each run's first ``settle_s``."""
    from mprc.analysis.schedule_resolution import choose_schedules
    from mprc.sim.run import run_scenario

    if not (0 < speed_rad_s <= 5) or not (0 < turns <= 20):
        raise InputError(
            f"--speed {speed_rad_s:g} / --turns {turns:g} are invalid: expected a speed in (0, 5] rad/s "
            f"and turns in (0, 20]"
        )
    out, schedules = [], choose_schedules(cfg)
    for d in (1.0, -1.0):
        duration = settle_s + turns * 2 * math.pi / speed_rad_s
        r = run_scenario(
            cfg,
            Scenario(
                duration_s=duration,
                speed_ref=Profile.constant(d * speed_rad_s),
                record_every=cfg.speed_divider,
            ),
            schedules,
        )
        keep = r.t_s >= settle_s
        out.append((r["theta_rad"][keep], r["i_q_ref_A"][keep], np.full(int(keep.sum()), d)))
    return tuple(np.concatenate(parts) for parts in zip(*out))


def calibrate(
    cfg: Config,
    speed_rad_s: float = 0.5,
    turns: float = 2.0,
    bins: int = 256,
    pairs: int = 4,
    order: int = 0,
    log: Path | None = None,
    columns=("theta_rad", "i_q_ref_A", "omega_ref_rad_s"),
) -> FeedforwardCalibration:
    """The feedforward table of ``cfg``'s plant from a simulated move (or from ``log``: any log
    `mprc.logs.read_log` reads, with the columns ``columns``: mechanical angle [rad], current command [A], and
    the speed (its sign gives the direction)). ``order`` 0: the cogging order Nco. The cogging torque is
    separated from the flux harmonics' current-dependent torque of ``cfg``'s ``[[flux]]`` rows."""
    check_fit(order, bins, pairs)  # before the move
    order = order or int(cfg.n_cogging)
    if log is None:
        theta, iq, sign = simulated_move(cfg, speed_rad_s, turns)
    else:
        from mprc.logs import read_log

        # any format mprc.logs reads, units converted to SI; the fit is over the angle, so any uniform
        # time base serves
        data = read_log(Path(log), list(columns), rate_hz=1.0).channels
        theta, iq, sign = data[columns[0]], data[columns[1]], np.sign(data[columns[2]])
    return fit_table(theta, iq, sign, order, bins, pairs, cfg["motor.K_T_Nm_per_A"], flux_torque_per_A(cfg))
