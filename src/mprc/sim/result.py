"""The result of a simulation: named arrays with units, metadata, harmonics, summary, export, plot."""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mprc.plotting import save_png, subplots
from mprc.sim.binding import CHANNELS, FAULTS
from mprc.config import Config
from mprc.errors import InputError, optional_import
from mprc.sim.recording import write_series
from mprc.harmonics import Harmonic, fit_angle_harmonics, fit_harmonics
from mprc.sim.verdict import Verdict, Windows, assess

__all__ = ["Result", "UNITS"]

#: channel name -> unit
UNITS = {name: unit for name, unit, _ in CHANNELS}
_FAULTS = {
    bit: text for bit, (_, text) in FAULTS.items()
}  # declared in mprc.sim.binding, checked against C at load


@dataclass
class Result:
    """Time series of one run and what was run.

    Attributes
    ----------
    signals : dict of str -> ndarray
        One array per channel of ``mprc.sim.binding.CHANNELS`` (``t_s``, ``omega_rad_s``, ``i_q_A``...),
        the unit in the name; sampled every ``record_every`` current-loop ticks.
    metadata : dict
        The configuration (flat dict), the scenario, the precision and the run status.
    steady_window_s : (float, float)
        Default window of summaries [s].
    windows : Windows, optional
        The kernel's statistics of every tick, window by window (`mprc.sim.verdict`), from which
        `verdict` is decided whatever ``record_every`` was.
    """

    signals: dict[str, np.ndarray]
    metadata: dict[str, Any] = field(default_factory=dict)
    steady_window_s: tuple[float, float] = (0.0, math.inf)
    windows: Windows | None = None

    def __repr__(self) -> str:
        """One line: what ran and how it ended (not the arrays)."""
        md, sc = self.metadata, self.metadata.get("scenario", {})
        on = min(sc.get("current_compensation_on_s", math.inf), sc.get("speed_compensation_on_s", math.inf))
        controller = "PI" if on == math.inf else f"MPRC+PI from {on:g} s"
        ticks = md.get("ticks_run", self.t_s.size)
        a = self.assessment
        ended = a.message if a else ("completed" if self.completed else "stopped early")
        return (
            f"<Result {ticks / md['config']['sampling.f_current_Hz']:g} s ({ticks} ticks, "
            f"{self.t_s.size} recorded), {controller}, {md.get('precision', 'double')}: {ended}>"
            if "config" in md
            else f"<Result {self.t_s.size} samples of {len(self.signals)} signals>"
        )

    def _repr_html_(self) -> str:
        """For notebooks: the one-line summary and the verdict's numbers as a small table."""
        import html

        rows = [("run", repr(self)[1:-1])]
        a = self.assessment
        if a is not None and a.saturated_fraction is not None:
            rows += [
                ("verdict", a.verdict),
                ("speed error p-p [rad/s]", f"{a.error_pp_rad_s:.3g}"),
                ("voltage limit acting", f"{100 * a.saturated_fraction['voltage']:.2g} % of the ticks"),
                (
                    "current limit acting",
                    f"{100 * a.saturated_fraction['current']:.2g} % of the speed samples",
                ),
            ]
        body = "".join(
            f"<tr><th style='text-align:left'>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>"
            for k, v in rows
        )
        return f"<table>{body}</table>"

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.signals:
            raise KeyError(f"no signal {name!r}: expected one of {', '.join(self.signals)}")
        return self.signals[name]

    @property
    def t_s(self) -> np.ndarray:
        return self.signals["t_s"]

    @property
    def completed(self) -> bool:
        """False when the run stopped early: the plant state stopped being finite, or Ctrl-C."""
        return self.metadata.get("ticks_run") == self.metadata.get("ticks_asked")

    @property
    def interrupted(self) -> bool:
        """True when Ctrl-C stopped the run (the records are kept up to there)."""
        return bool(self.metadata.get("interrupted", False))

    @functools.cached_property
    def assessment(self) -> Verdict | None:
        """The verdict with its message and saturated fractions (None without ``windows``)."""
        return self.assessment_from(self.steady_window_s[0])

    def assessment_from(self, steady_from_s: float) -> Verdict | None:
        """The verdict (`mprc.sim.verdict.assess`) of the run judged over ``steady_from_s`` [s] to its
        end instead of its steady window (None without ``windows``)."""
        if self.windows is None:
            return None
        stopped = float(self.windows.t_end_s[-1]) if len(self.windows) else 0.0
        sc = self.metadata.get("scenario", {})
        on = min(sc.get("current_compensation_on_s", math.inf), sc.get("speed_compensation_on_s", math.inf))
        return assess(
            self.windows,
            steady_from_s,
            self.completed or self.interrupted,
            stopped,
            on,
            interrupted=self.interrupted and not self.completed,
        )

    @property
    def stopped_at_s(self) -> float | None:
        """The time the run reached [s]: its duration when it completed (None without the run's
        configuration in ``metadata``)."""
        config = self.metadata.get("config")
        if config is None or "ticks_run" not in self.metadata:
            return None
        return self.metadata["ticks_run"] / config["sampling.f_current_Hz"]

    @property
    def verdict(self) -> str | None:
        """``settled``, ``limit_cycle``, ``diverging`` or ``diverged`` (`mprc.sim.verdict`); None
        without ``windows`` or for a run interrupted before its steady window."""
        a = self.assessment
        return a.verdict if a else None

    @property
    def saturated_fraction(self) -> dict[str, float] | None:
        """Shares of the steady window that the limits cut: ``voltage`` (current-loop ticks at
        V_dc/sqrt(3)) and ``current`` (speed samples at i_q_max); None where none of it ran."""
        a = self.assessment
        return a.saturated_fraction if a else None

    @property
    def faults(self) -> list[str]:
        """The controller's fault flags, in words."""
        bits = self.metadata.get("fault", 0)
        return [text for bit, text in _FAULTS.items() if bits & bit]

    def window(self, window_s: tuple[float, float] | None = None) -> tuple[float, float]:
        return tuple(window_s) if window_s is not None else self.steady_window_s

    def harmonics(self, signal: str, freqs_rad_s, window_s=None) -> list[Harmonic]:
        """Amplitude and phase of ``signal`` at ``freqs_rad_s`` over ``window_s`` (default steady state)."""
        return fit_harmonics(self.t_s, self[signal], freqs_rad_s, window=self.window(window_s))

    def orders(self, signal: str = "omega_rad_s", window_s=None) -> list[dict[str, Any]]:
        """Components of ``signal`` periodic in 6p theta, 12p theta and the rotor angle (the
        resonators' orders) and in the further orders of the configured disturbances
        (`Config.disturbance_orders`: ``"72 theta"``, ``"2 rotor angle"``), by order tracking: right when
        the speeds vary or reverse, as in case 4 or a sweep; tracks that cover less than a period
        in the window are left out."""
        t0, t1 = self.window(window_s)
        m = (self.t_s >= t0) & (self.t_s <= t1)
        config = self.metadata["config"]
        p = config["motor.pole_pairs"]
        tracks = {
            "6p theta": 6 * p * self["theta_rad"],
            "12p theta": 12 * p * self["theta_rad"],
            "rotor angle": self["rotor_angle_rad"],
        }
        # a configuration of the version before the disturbance tables gives no further orders
        theta_orders, rotor_orders = Config(config).disturbance_orders() if "cogging" in config else ([], [])
        tracks |= {f"{k} theta": k * self["theta_rad"] for k in theta_orders if k not in (6 * p, 12 * p)}
        tracks |= {f"{k} rotor angle": k * self["rotor_angle_rad"] for k in rotor_orders if k != 1}
        tracks = {k: v for k, v in tracks.items() if m.sum() > 1 and np.ptp(v[m]) >= 2 * np.pi}
        if not tracks:
            return []
        fit = fit_angle_harmonics(self.t_s, self[signal], list(tracks.values()), (t0, t1))
        unit = UNITS[signal].replace("/", "_").replace(" ", "")
        return [
            {"order": name, "mean_frequency_rad_s": abs(h.frequency_rad_s), f"amplitude_{unit}": h.amplitude}
            for name, h in zip(tracks, fit)
        ]

    def _status(self) -> dict[str, Any]:
        a = self.assessment
        status = {"completed": self.completed, "interrupted": self.interrupted, "faults": self.faults}
        if a is not None:
            status.update(
                verdict=a.verdict, verdict_message=a.message, saturated_fraction=a.saturated_fraction
            )
        return status

    def summary(self, freqs_rad_s, window_s=None) -> dict[str, Any]:
        """The JSON summary: the verdict, mean speed, speed range and the speed and current harmonics.
        A run that stopped early (Ctrl-C, or a plant state no longer finite) gives ``stopped_at_s``,
        the time it reached, and ``window_s`` the part of the steady window that ran (None where
        none of it did: no means, no harmonics, and for Ctrl-C no verdict)."""
        out = self.speed_summary(freqs_rad_s, window_s)
        if out["mean_speed_rad_s"] is None:
            return out | {"id_harmonics": [], "iq_harmonics": []}
        freqs = list(freqs_rad_s)
        for key, signal, unit in (("id_harmonics", "i_d_A", "A"), ("iq_harmonics", "i_q_A", "A")):
            out[key] = (
                [h.as_dict(unit) for h in self.harmonics(signal, freqs, tuple(out["window_s"]))]
                if freqs
                else []
            )
        return out

    def speed_summary(self, freqs_rad_s, window_s=None) -> dict[str, Any]:
        """The part of `summary` that reads the speed only (``t_s``, ``omega_rad_s``,
        ``omega_ref_rad_s``): the verdict, mean speed, speed range, largest tracking error and
        the speed harmonics (a sweep's metrics)."""
        t0, t1 = self.window(window_s)
        mask = (self.t_s >= t0) & (self.t_s <= t1)
        omega = self["omega_rad_s"][mask]
        freqs = list(freqs_rad_s)
        if omega.size < 2:
            if self.completed:
                raise InputError(
                    f"window {t0:g}-{t1:g} s holds {omega.size} recorded sample(s): record more "
                    f"often (record_every) or widen the window"
                )
            return {
                "window_s": None,
                **self._status(),
                "stopped_at_s": self.stopped_at_s,
                "mean_speed_rad_s": None,
                "speed_range_rad_s": None,
                "max_tracking_error_rad_s": None,
                "speed_harmonics": [],
            }
        t1 = min(t1, float(self.t_s[-1]))
        return {
            "window_s": [t0, t1],
            **self._status(),
            **({} if self.completed else {"stopped_at_s": self.stopped_at_s}),
            "mean_speed_rad_s": float(omega.mean()),
            "speed_range_rad_s": [float(omega.min()), float(omega.max())],
            "max_tracking_error_rad_s": float(np.max(np.abs(omega - self["omega_ref_rad_s"][mask]))),
            "speed_harmonics": [h.as_dict("rad_s") for h in self.harmonics("omega_rad_s", freqs, (t0, t1))]
            if freqs
            else [],
        }

    def to_csv(self, path: str | Path) -> Path:
        """Write every signal as a column, the unit in its name."""
        return write_series(path, self.signals, self.metadata, "csv")

    def to_npz(self, path: str | Path) -> Path:
        """Write every signal and the metadata (as JSON, key ``metadata``) into a NumPy archive."""
        return write_series(path, self.signals, self.metadata, "npz")

    def to_parquet(self, path: str | Path) -> Path:
        """Write every signal as a Parquet column, with the units and the metadata (as JSON) in
        the file's key-value metadata, keys ``units`` and ``metadata``
        (``pyarrow.parquet.read_metadata(path).metadata``)."""
        return write_series(path, self.signals, self.metadata, "parquet")

    def to_pandas(self):
        """The signals as a pandas DataFrame: indexed by time ``t_s`` [s], one column per other
        channel named with its unit (``omega_rad_s``), the metadata and the units in ``attrs``
        (``attrs["units"]``: column -> unit). Needs pandas (``pip install 'mprc[notebook]'``)."""
        pd = optional_import("pandas", "notebook")
        frame = pd.DataFrame(
            {k: v for k, v in self.signals.items() if k != "t_s"}, index=pd.Index(self.t_s, name="t_s")
        )
        frame.attrs = {"metadata": self.metadata, "units": {k: UNITS.get(k, "") for k in self.signals}}
        return frame

    def to_xarray(self):
        """The signals as an xarray Dataset over the coordinate ``t_s`` [s], each variable with
        its ``units`` and ``description`` attributes; the run's metadata (as JSON) in the
        Dataset's ``attrs["metadata"]``. Needs xarray (``pip install 'mprc[notebook]'``)."""
        xr = optional_import("xarray", "notebook")
        meaning = {name: doc for name, _, doc in CHANNELS}
        data = {
            k: ("t_s", v, {"units": UNITS.get(k, ""), "description": meaning.get(k, "")})
            for k, v in self.signals.items()
            if k != "t_s"
        }
        return xr.Dataset(
            data,
            coords={"t_s": ("t_s", self.t_s, {"units": "s", "description": meaning["t_s"]})},
            attrs={"metadata": json.dumps(self.metadata, default=str)},
        )

    def plot(self, path: str | Path | None = None, title: str = ""):
        """Speed (true, measured, reference), the speed error and the currents, with the resonators'
        switch-on marked; written as a PNG file to ``path`` when it is given (110 dpi).

        Returns the `matplotlib.figure.Figure`, with or without ``path``. It is drawn on its own
        canvas (`mprc.plotting.subplots`): matplotlib's backend is left as it is and pyplot does
        not hold the figure, so in a notebook it is shown once, as the cell's value (``r.plot()``
        last in the cell), and ``plt.show()`` does not show it (``fig.savefig`` writes it)."""
        fig, (ax_w, ax_e, ax_i) = subplots(
            3, 1, figsize=(9, 7.5), sharex=True, gridspec_kw={"height_ratios": [3, 2, 3]}
        )
        t = self.t_s
        ax_w.plot(t, self["omega_rad_s"], lw=0.8, label="omega (true)")
        ax_w.plot(t, self["omega_meas_rad_s"], lw=0.6, alpha=0.7, label="omega (measured)")
        ax_w.plot(t, self["omega_ref_rad_s"], "k--", lw=0.8, label="omega_ref")
        ax_w.set_ylabel("speed [rad/s]")
        ax_e.plot(t, self["omega_rad_s"] - self["omega_ref_rad_s"], lw=0.6, color="tab:red")
        ax_e.set_ylabel("omega - omega_ref\n[rad/s]")
        ax_i.plot(t, self["i_q_A"], lw=0.8, label="i_q")
        ax_i.plot(t, self["i_q_ref_A"], lw=0.6, alpha=0.8, label="i_q_ref")
        ax_i.plot(t, self["i_d_A"], lw=0.8, label="i_d")
        ax_i.set_ylabel("current [A]")
        ax_i.set_xlabel("t [s]")
        scenario = self.metadata.get("scenario", {})
        on = min(
            scenario.get("current_compensation_on_s", math.inf),
            scenario.get("speed_compensation_on_s", math.inf),
        )
        for ax in (ax_w, ax_e, ax_i):
            ax.grid(alpha=0.3)
            if t.size and on <= t[-1]:
                ax.axvline(on, color="0.4", lw=0.8, ls=":", label="MPRC on" if ax is not ax_e else None)
        ax_w.legend(loc="upper right", fontsize=8)
        ax_i.legend(loc="upper right", fontsize=8)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        if path is not None:
            save_png(fig, path, 110)
        return fig
