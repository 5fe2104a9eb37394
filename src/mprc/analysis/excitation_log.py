"""An excitation run's log reduced to the speed loop's samples, the disturbances' ripple taken out.

The speed loop's G' (`DiscreteLoop.speed_prime`) relates a current held over each speed period to
the speed measured at the speed instants. A log recorded faster than the speed loop (mprc simulate
records every 20 kHz tick for runs up to 5 s) is reduced to it: the speed at each speed instant
(the instants where the held measurement changes), the excitation and the currents averaged over
the period that starts there. A log at the speed rate of a run whose excitation is generated
faster (``mprc simulate --excite ...,at=current_ref``: every current tick) holds only one
sample of it per period; the excitation is then generated again from the run's metadata
(`mprc.reference.excitation.Generator`, the C generator's twin) and averaged over each period;
without the metadata each logged sample is replaced by the excitation's mean over its ticks, by
band-limited interpolation (`_tick_means`): a sample alone lags that mean by nearly half a period
and would lead G' by it (identify's ``--excitation-hold log-sample`` takes the samples as held).

Only the excitation's window is used: ``start_s`` to ``start_s + duration_s`` of the metadata, or,
in a log without them, from its first non-zero sample to its last.
The ripple periodic in the gimbal angle and in the rotor angle at the configured disturbance
orders (`Config.disturbance_orders`) is fitted (`order_tracking.track_orders`) and subtracted from
each signal: it sits at the resonators' own frequencies and would otherwise bias G' there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mprc.analysis.order_tracking import track_orders
from mprc.config import Config
from mprc.errors import InputError
from mprc.excitation import Excitation

__all__ = ["SpeedSamples", "speed_samples", "excitation_of", "excitation_window"]

#: largest relative difference between the recorded excitation and the one generated again
_REGENERATED_TOLERANCE = 1e-6


@dataclass(frozen=True)
class SpeedSamples:
    """Signals at the speed instants (see the module docstring).

    Attributes
    ----------
    t_s : numpy.ndarray - the speed instants [s]
    rate_hz : float - their rate [Hz]
    signals : dict[str, numpy.ndarray] - the excitation, speed and currents by their log names, ripple out
    angles : dict[str, numpy.ndarray] - the gimbal angle and the rotor angle [rad], where logged
    notes : list[str] - how the log was reduced, one sentence each
    ripple : list[dict] - the speed's ripple fitted at each order: ``angle`` (theta or rotor), ``order``,
        ``frequency_rad_s``, ``amplitude_rad_s``, ``phase_rad`` (of ``amplitude sin(order angle + phase)``)
        and their standard deviations ``amplitude_std_rad_s``, ``phase_std_rad`` (least squares: the
        residual's rms times sqrt(2 / samples))
    """

    t_s: np.ndarray
    rate_hz: float
    signals: dict[str, np.ndarray]
    angles: dict[str, np.ndarray]
    notes: list[str]
    ripple: list[dict]


def excitation_of(metadata) -> Excitation | None:
    """The run's excitation from a log's metadata (mprc simulate's ``excitation``), else None."""
    if not metadata or "excitation" not in metadata:
        return None
    try:
        return Excitation.from_dict(metadata["excitation"])
    except (TypeError, KeyError, InputError) as exc:
        raise InputError(
            f"the log's metadata excitation = {metadata['excitation']!r} is refused ({exc})"
        ) from None


def excitation_window(t_s, r, excitation: Excitation | None) -> np.ndarray:
    """The samples of the excitation's window: ``start_s`` to ``start_s + duration_s`` of its
    definition, else from its first non-zero sample to its last."""
    if excitation is not None:
        t1 = excitation.start_s + excitation.duration_s
        return (t_s >= excitation.start_s - 1e-9) & (t_s < t1 - 1e-9)
    nonzero = np.flatnonzero(np.asarray(r) != 0)
    keep = np.zeros(np.size(t_s), bool)
    if nonzero.size:
        keep[nonzero[0] : nonzero[-1] + 1] = True
    return keep


def speed_samples(
    log,
    cfg: Config,
    excitation: Excitation | None,
    names: dict[str, str],
    angle: str | None,
    rotor_angle: str | None,
    orders: dict[str, list[float]] | None = None,
    every_tick: bool = True,
) -> SpeedSamples:
    """Reduce ``log`` to the speed instants (the module docstring).

    ``names`` maps ``excitation``, ``speed``, ``current`` and ``current_ref`` to the log's channels;
    ``orders`` the ``theta`` and ``rotor`` angles to the orders tracked and subtracted (default: the
    configured disturbance orders); ``every_tick``: the excitation was generated every current tick
    (else held from each logged sample to the next, and taken as it is logged).
    """
    t, ch = log.t_s, log.channels
    notes = []
    keep = excitation_window(t, ch[names["excitation"]], excitation)
    index = np.flatnonzero(keep)
    if excitation is not None:
        t1 = excitation.start_s + excitation.duration_s
        notes.append(f"the excitation's window {excitation.start_s:g} to {t1:g} s of the run is used")
    elif index.size and index.size < t.size:
        notes.append(
            f"the excitation's window {t[index[0]]:g} to {t[index[-1]]:g} s (where it is not zero) is used"
        )
    if index.size < 2:
        raise InputError(f"{log.path}: fewer than 2 samples in the excitation's window")
    dt = float(np.median(np.diff(t[index])))
    divider = int(round(cfg.T_speed_s / dt))
    speed = ch[names["speed"]]
    every = int(round(dt / cfg.T_current_s))
    channels = dict(ch)
    recorded = ch[names["excitation"]][index]
    generated = _generated(excitation, cfg, t[index], recorded) if every >= 2 else None
    if generated is not None or (every >= 2 and every_tick):  # the means over each sample's ticks
        channels[names["excitation"]] = ch[names["excitation"]].astype(float)
        channels[names["excitation"]][index] = (
            _tick_means(recorded, dt, cfg.T_current_s) if generated is None else generated
        )
        notes.append(
            "the excitation generated again from the run's metadata and averaged over each speed period "
            "(the log holds one sample of it per period); the currents are one sample per period, so J, "
            "the delay and the current loop are biased: record every tick (mprc simulate --record-every 1)"
            if generated is not None
            else f"the excitation, logged once every {every} current ticks, taken as generated every tick: "
            f"each sample replaced by its mean over its {every} ticks (band-limited interpolation; "
            f"--excitation-hold log-sample takes it as held)"
        )
    if divider >= 2 and abs(divider * dt - cfg.T_speed_s) < 1e-3 * cfg.T_speed_s:
        changes = np.flatnonzero(np.diff(speed[index]) != 0) + 1
        phase = int(np.bincount(changes % divider, minlength=divider).argmax()) if changes.size else 0
        first, n = index[0] + phase, (index.size - phase) // divider
        ticks = slice(first, first + n * divider, divider)

        def held(x):
            return x[first : first + n * divider].reshape(n, divider).mean(axis=1)

        signals = {k: held(channels[names[k]]) for k in ("excitation", "current", "current_ref")}
        notes.append(
            f"reduced to the speed instants: 1 sample in {divider}, the excitation and currents averaged"
        )
    else:
        ticks = index
        signals = {k: channels[names[k]][index] for k in ("excitation", "current", "current_ref")}
    signals["speed"] = speed[ticks]
    t_speed = t[ticks]
    angles = {k: ch[v][ticks] for k, v in (("theta", angle), ("rotor", rotor_angle)) if v}
    if orders is None:
        theta_orders, rotor_orders = cfg.disturbance_orders()
        orders = {"theta": theta_orders, "rotor": rotor_orders}
    signals, ripple = _without_ripple(t_speed, signals, angles, orders, notes)
    rate = (t_speed.size - 1) / (t_speed[-1] - t_speed[0])
    return SpeedSamples(
        t_speed, float(rate), {names[k]: v for k, v in signals.items()}, angles, notes, ripple
    )


def _generated(excitation: Excitation | None, cfg: Config, t_s, recorded) -> np.ndarray | None:
    """The excitation averaged over each sample's period, generated again at the current rate, when
    the log samples it slower than it is generated and it is what the log recorded; else None."""
    if excitation is None or excitation.at == "speed_ref":
        return None
    from mprc.reference.excitation import Generator
    from mprc.sim.kernel import excitation_params

    ts = cfg.T_current_s
    per = int(round((t_s[1] - t_s[0]) / ts))
    if per < 2:
        return None
    first = int(round((t_s[0] - excitation.start_s) / ts))
    n = t_s.size * per
    values = np.asarray(Generator(excitation_params(cfg, excitation)).samples(first + n))[first:]
    if np.max(np.abs(values[::per] - recorded)) > _REGENERATED_TOLERANCE * max(excitation.amplitude, 1e-300):
        return None
    return values.reshape(-1, per).mean(axis=1)


def _tick_means(x, dt_s: float, T_current_s: float) -> np.ndarray:
    """Samples ``x``, every ``dt_s``, of a signal generated every current tick ``T_current_s``, each
    replaced by the signal's mean over the ticks from it to the next sample: the spectrum times
    ``(1/m) sum_{i<m} exp(j w i T_current_s)``, ``m = dt_s / T_current_s`` (the signal taken
    band-limited below the log's Nyquist frequency). A sample alone lags that mean by
    ``(m - 1) T_current_s / 2``, which would lead G' by that time."""
    m = int(round(dt_s / T_current_s))
    x = np.asarray(x, float)
    w = 2 * math.pi * np.fft.rfftfreq(x.size, dt_s)
    mean = np.exp(1j * np.outer(w, np.arange(m) * T_current_s)).mean(axis=1)
    return np.fft.irfft(np.fft.rfft(x) * mean, x.size)


def _without_ripple(t_s, signals: dict, angles: dict, orders: dict, notes: list) -> tuple[dict, list[dict]]:
    """``signals`` less their fitted ripple at ``orders`` of the angles logged, and the speed's."""
    tracks = [
        (k, angles[k], [o for o in orders.get(k, []) if np.ptp(o * angles[k]) >= 2 * math.pi]) for k in angles
    ]
    tracks = [(k, a, o) for k, a, o in tracks if o]
    if not tracks:
        return signals, []
    out, fitted = {}, []
    for name, x in signals.items():
        x = np.asarray(x, float).copy()
        for track, a, track_orders_ in tracks:
            for c in track_orders(t_s, x, a, track_orders_):
                x -= c.amplitude * np.sin(c.order * a + c.phase_rad)
                if name == "speed":
                    fitted.append((track, c))
        out[name] = x
    std = float(np.std(out["speed"])) * math.sqrt(2 / t_s.size)
    ripple = [
        {
            "angle": track,
            "order": c.order,
            "frequency_rad_s": c.mean_frequency_rad_s,
            "amplitude_rad_s": c.amplitude,
            "amplitude_std_rad_s": std,
            "phase_rad": c.phase_rad,
            "phase_std_rad": std / max(c.amplitude, 1e-300),
        }
        for track, c in fitted
    ]
    notes.append("the ripple at the tracked orders subtracted before the frequency responses")
    return out, ripple
