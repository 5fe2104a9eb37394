"""Figures of the paper's section 4 (Figures 9-12) and of the realistic-sensor run, as PNG files.

Figures 9-11 show what the adjacent tables measure: the amplitude spectrum of the tables' signal
over the tables' steady window, PI-only run against the run with the resonators on, with the
tables' fitted amplitudes marked. The spectrum is computed independently of the fit (a Hann
window, no model of which frequencies are present), so the figure checks the table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mprc.plotting import save_png, subplots
from mprc.studies.reproduction.cases import CaseRun

__all__ = [
    "SpectrumPanel",
    "PlottedFigure",
    "amplitude_spectrum",
    "amplitude_at",
    "fig9_case1",
    "fig_speed_cases",
    "fig12_case4",
    "fig_realistic",
]

DPI = 100
#: the two runs of a case by the paper's labels (the keys of `CaseRun.harmonics` and `CaseRun.extra`)
CASE_RUNS = ("PI", "MPRC+PI")
ZERO_PAD = 8
"""Zero padding of the plotted spectrum (points per FFT bin), so its peaks are drawn at their height."""


@dataclass
class SpectrumPanel:
    """What one spectrum panel plots, beside the table entries it illustrates.

    Attributes
    ----------
    label : str - the panel's signal and run
    signal : str - the result column the spectrum is taken of (``i_q_error_A`` is i_q_ref - i_q)
    window_s : (float, float) - the steady window of the spectrum and of the table [s]
    freqs_rad_s : list of float - the table's frequencies marked on the panel [rad/s]
    plotted : dict of str -> list of float - the spectrum at ``freqs_rad_s``, by method
    table : dict of str -> list of float - the table's fitted amplitudes there, by method
    """

    label: str
    signal: str
    window_s: tuple[float, float]
    freqs_rad_s: list[float]
    plotted: dict[str, list[float]]
    table: dict[str, list[float]]

    def as_dict(self) -> dict:
        """The fields as a JSON-ready dict (the window as a list)."""
        return {
            "label": self.label,
            "signal": self.signal,
            "window_s": list(self.window_s),
            "frequency_rad_s": self.freqs_rad_s,
            "plotted": self.plotted,
            "table": self.table,
        }


@dataclass
class PlottedFigure:
    """A written figure and the spectrum panels it plots (empty for the time-domain figures).

    Attributes
    ----------
    path : Path - the PNG file
    panels : list of SpectrumPanel - what the figure shows beside the tables' numbers
    """

    path: Path
    panels: list[SpectrumPanel]

    def as_dict(self) -> dict:
        """The path and the panels as a JSON-ready dict."""
        return {"path": str(self.path), "panels": [p.as_dict() for p in self.panels]}


def _windowed(
    t_s: np.ndarray, x: np.ndarray, window_s: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples in ``window_s`` with their linear trend removed, and the Hann window over them."""
    m = (t_s >= window_s[0]) & (t_s <= window_s[1])
    t, x = t_s[m], x[m]
    x = x - np.polyval(np.polyfit(t - t[0], x, 1), t - t[0])
    return t, x, np.hanning(t.size)


def amplitude_spectrum(
    t_s: np.ndarray, x: np.ndarray, window_s: tuple[float, float], max_rad_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed amplitude spectrum of uniformly sampled ``x`` over ``window_s``.

    Parameters
    ----------
    t_s : ndarray - sample times [s], uniformly spaced
    x : ndarray - samples, any unit
    window_s : (float, float) - the window [s]; the linear trend in it is removed first
    max_rad_s : float - highest frequency returned [rad/s]

    Returns
    -------
    freqs_rad_s : ndarray - frequencies [rad/s], ``ZERO_PAD`` points per FFT bin
    amplitude : ndarray - peak amplitude, in the unit of ``x``: a sinusoid of amplitude A on a
        frequency of the grid reads A
    """
    t, x, h = _windowed(t_s, x, window_s)
    n = ZERO_PAD * t.size
    w = 2 * math.pi * np.fft.rfftfreq(n, float(t[1] - t[0]))
    keep = w <= max_rad_s
    return w[keep], 2 * np.abs(np.fft.rfft(h * x, n))[keep] / h.sum()


def amplitude_at(t_s: np.ndarray, x: np.ndarray, window_s: tuple[float, float], freqs_rad_s) -> list[float]:
    """The Hann-windowed amplitude spectrum of ``x`` over ``window_s`` at given frequencies.

    Parameters
    ----------
    t_s : ndarray - sample times [s]
    x : ndarray - samples, any unit
    window_s : (float, float) - the window [s]; the linear trend in it is removed first
    freqs_rad_s : sequence of float - where to evaluate the spectrum [rad/s]

    Returns
    -------
    list of float - the curve ``amplitude_spectrum`` draws, evaluated exactly at ``freqs_rad_s``
        (off its grid) [unit of x]
    """
    t, x, h = _windowed(t_s, x, window_s)
    return [float(2 * abs(np.sum(h * x * np.exp(-1j * w * t))) / h.sum()) for w in freqs_rad_s]


def _peak_hold(
    w: np.ndarray, a: np.ndarray, lo_rad_s: float, cells: int = 600
) -> tuple[np.ndarray, np.ndarray]:
    """The largest amplitude in each of ``cells`` log-spaced frequency cells from ``lo_rad_s`` up
    (a spectrum analyser's peak detector: on a log axis the sidelobes would fill the plot)."""
    edges = np.unique(np.searchsorted(w, np.geomspace(lo_rad_s, w[-1], cells + 1)))
    edges = edges[edges < w.size]
    return w[edges], np.maximum.reduceat(a, edges)


def _signal(r, signal: str) -> np.ndarray:
    """Column ``signal`` of result ``r``; ``i_q_error_A`` is the q tracking error i_q_ref - i_q."""
    return r["i_q_ref_A"] - r["i_q_A"] if signal == "i_q_error_A" else r[signal]


def _spectrum_panel(
    ax,
    run: CaseRun,
    signal: str,
    label: str,
    freqs: list[float],
    table: dict[str, list[float]],
    xlim_rad_s: tuple[float, float],
    unit: str,
    log_x: bool = False,
) -> SpectrumPanel:
    """Draw the PI and MPRC+PI spectra of ``signal`` over the run's steady window, the table's
    amplitudes at ``freqs`` as markers, and the change in dB by the spectrum and by the table;
    over ``xlim_rad_s``, with ``log_x`` on a log frequency axis drawn by peak hold."""
    window = run.mprc.steady_window_s
    plotted = {}
    for method, color in zip(CASE_RUNS, ("0.55", "C3")):
        r = run.pi if method == "PI" else run.mprc
        x = _signal(r, signal)
        w, a = amplitude_spectrum(r.t_s, x, window, xlim_rad_s[1])
        w, a = _peak_hold(w, a, xlim_rad_s[0]) if log_x else (w[w >= xlim_rad_s[0]], a[w >= xlim_rad_s[0]])
        ax.semilogy(w, a, lw=0.7, color=color, label=f"{method} (spectrum)")
        plotted[method] = amplitude_at(r.t_s, x, window, freqs)
        ax.plot(
            freqs,
            table[method],
            "o" if method == "PI" else "x",
            color="k" if method == "PI" else "C3",
            ms=6,
            mfc="none",
            label=f"{method} (table: fitted)",
        )
    for i, w0 in enumerate(freqs):
        by_spectrum = 20 * math.log10(plotted["MPRC+PI"][i] / plotted["PI"][i])
        by_table = 20 * math.log10(table["MPRC+PI"][i] / table["PI"][i])
        ax.annotate(
            f"{w0:.4g} rad/s\ntable {by_table:+.1f} dB\nspectrum {by_spectrum:+.1f} dB",
            (w0, table["PI"][i]),
            xytext=(-70 if log_x else 6, -34),
            textcoords="offset points",
            fontsize=7,
        )
    if log_x:
        ax.set_xscale("log")
    ax.set_xlim(*xlim_rad_s)
    ax.set_ylim(bottom=0.03 * min(min(v) for v in (*plotted.values(), *table.values())))
    ax.set_ylabel(f"amplitude [{unit}]")
    ax.set_title(f"{label}, {window[0]:g}-{window[1]:g} s", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    return SpectrumPanel(
        label, signal, tuple(window), list(freqs), plotted, {k: list(v) for k, v in table.items()}
    )


def _switch(ax, t_on: float) -> None:
    ax.axvline(t_on, color="k", lw=0.8, ls=":")
    ax.annotate(
        "MPRC on",
        (t_on, 1.0),
        xycoords=("data", "axes fraction"),
        xytext=(3, -12),
        textcoords="offset points",
        fontsize=8,
    )


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    return save_png(fig, path, DPI)


def fig9_case1(run: CaseRun, path: Path) -> PlottedFigure:
    """Figure 9: the spectra of i_d and of the q tracking error i_q_ref - i_q that case 1's table
    fits, current PI against current MPRC+PI, over the table's steady window.

    Parameters
    ----------
    run : CaseRun - case 1 (``mprc.studies.reproduction.cases.run_case1``)
    path : Path - the PNG to write

    Returns
    -------
    PlottedFigure - the file and the spectra at 6p omega and 12p omega beside the table's values
    """
    fig, axes = subplots(2, 1, figsize=(8, 7), sharex=True)
    panels = []
    for ax, (signal, key, label) in zip(
        axes, (("i_d_A", "id_A", "i_d"), ("i_q_error_A", "iq_error_A", "i_q_ref - i_q"))
    ):
        table = {m: run.extra[m][key] for m in CASE_RUNS}
        panels.append(_spectrum_panel(ax, run, signal, label, run.freqs_rad_s, table, (0.0, 400.0), "A"))
    axes[-1].set_xlabel("frequency [rad/s]")
    fig.suptitle("Case 1: 1 rad/s, rotor at rest; current PI against current MPRC+PI")
    return PlottedFigure(_save(fig, path), panels)


def fig_speed_cases(
    runs: list[CaseRun], path: Path, title: str, min_rad_s: float, zoom_rad_s: float | None = None
) -> PlottedFigure:
    """Figures 10 and 11: the spectrum of the true speed at each rotor speed, PI against
    MPRC+PI, over the steady window of Tables 3 and 4, the tables' harmonics marked.

    Parameters
    ----------
    runs : list of CaseRun - case 2 or case 3 runs (``mprc.studies.reproduction.cases.run_steady_case``)
    path : Path - the PNG to write
    title : str - the figure's title
    min_rad_s : float - lowest plotted frequency [rad/s] (case 3's 0.6 rad/s, 1.1 periods in the
        window, is below the spectrum's resolution); the tables' harmonics outside the plotted
        range are listed in the panel's title with their fitted values, not drawn
    zoom_rad_s : float, optional - draw only +-zoom_rad_s around the highest harmonic (the rotor
        frequency), on a linear axis [rad/s]; default: a log axis from ``min_rad_s`` on

    Returns
    -------
    PlottedFigure - the file and the spectra at the drawn harmonics beside the tables' values
    """
    fig, axes = subplots(len(runs), 1, figsize=(8, 3.5 * len(runs)), squeeze=False)
    panels = []
    for ax, run in zip(axes[:, 0], runs):
        top = max(run.freqs_rad_s)
        xlim = (top - zoom_rad_s, top + zoom_rad_s) if zoom_rad_s else (min_rad_s, 1.5 * top)
        drawn = [i for i, w in enumerate(run.freqs_rad_s) if xlim[0] <= w <= xlim[1]]
        table = {m: [run.harmonics[m][i] for i in drawn] for m in CASE_RUNS}
        label = f"true speed, rotor {run.extra['rotor_rpm']:g} rpm"
        panels.append(
            _spectrum_panel(
                ax,
                run,
                "omega_rad_s",
                label,
                [run.freqs_rad_s[i] for i in drawn],
                table,
                xlim,
                "rad/s",
                log_x=not zoom_rad_s,
            )
        )
        below = [i for i in range(len(run.freqs_rad_s)) if i not in drawn]
        if below:
            ax.set_title(
                ax.get_title()
                + "; fitted, not drawn: "
                + ", ".join(
                    f"{run.freqs_rad_s[i]:.4g} rad/s PI {run.harmonics['PI'][i]:.2e}, MPRC+PI {run.harmonics['MPRC+PI'][i]:.2e}"
                    for i in below
                ),
                fontsize=8,
            )
        ax.set_xlabel("frequency [rad/s]")
    fig.suptitle(title)
    return PlottedFigure(_save(fig, path), panels)


def fig12_case4(run: CaseRun, path: Path, t_on: float = 0.5) -> Path:
    """Figure 12: the 3 Hz reference and the speed, and the tracking error, MPRC+PI from t_on."""
    r = run.mprc
    fig, (a, b) = subplots(2, 1, figsize=(8, 6), sharex=True)
    a.plot(r.t_s, r["omega_ref_rad_s"], "k--", lw=0.8, label="omega_ref")
    a.plot(r.t_s, r["omega_rad_s"], lw=0.7, label="omega (true)")
    a.set_ylabel("speed [rad/s]")
    a.legend(fontsize=8, loc="upper right")
    b.plot(run.pi.t_s, run.pi["omega_rad_s"] - run.pi["omega_ref_rad_s"], lw=0.6, alpha=0.6, label="PI only")
    b.plot(r.t_s, r["omega_rad_s"] - r["omega_ref_rad_s"], lw=0.7, label="MPRC+PI from 0.5 s")
    b.set_ylabel("error [rad/s]")
    b.set_xlabel("t [s]")
    b.legend(fontsize=8, loc="upper right")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        _switch(ax, t_on)
    fig.suptitle("Case 4: omega_ref = sin(2 pi 3 t) rad/s, rotor 10000 rpm")
    return _save(fig, path)


def fig_realistic(
    ideal: CaseRun, realistic: CaseRun, path: Path, t_on: float = 0.25, span_s: float = 1.0
) -> Path:
    """The case 2 run at 10000 rpm with ideal and with realistic sensors."""
    fig, axes = subplots(2, 1, figsize=(8, 6), sharex=True, sharey=True)
    for ax, run, label in zip(axes, (ideal, realistic), ("ideal sensors", "realistic sensors")):
        r = run.mprc
        m = r.t_s <= span_s
        ax.plot(r.t_s[m], r["omega_rad_s"][m], lw=0.7, label="omega (true)")
        ax.plot(r.t_s[m], r["omega_meas_rad_s"][m], lw=0.5, alpha=0.6, label="omega (measured)")
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("speed [rad/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
        _switch(ax, t_on)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Case 2 at 10000 rpm: what the experiment's sensors see")
    return _save(fig, path)
