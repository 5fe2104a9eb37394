"""The figure of `mprc analyze`: the frequency spectrum of a log with its significant peaks labelled,
its order spectrum, and, against a second log, both overlaid and the suppression per order or
frequency."""

from __future__ import annotations

from pathlib import Path

from mprc.analysis.log_analysis import LabelledPeak, LogAnalysis
from mprc.analysis.log_comparison import Suppression
from mprc.plotting import save_png, subplots

__all__ = ["FIGSIZE_IN", "DPI", "LABELLED_PEAKS", "write_log_figure"]

#: the figure's size [in] per panel row, and its resolution [dots per inch]
FIGSIZE_IN = (10.0, 3.2)
DPI = 100
#: the largest peaks labelled in each spectrum
LABELLED_PEAKS = 5


def write_log_figure(
    path: Path, log: LogAnalysis, against: LogAnalysis | None = None, rows: list[Suppression] = ()
) -> Path:
    """Draw the panels (frequency spectrum; order spectrum with an angle; suppression with ``against``),
    one above the other, ``FIGSIZE_IN[0]`` wide and ``FIGSIZE_IN[1]`` tall each, and write them to
    ``path`` as a PNG at `DPI`. Returns ``path``."""
    panels = 1 + (log.angle is not None) + (against is not None)
    fig, axes = subplots(panels, 1, figsize=(FIGSIZE_IN[0], FIGSIZE_IN[1] * panels), squeeze=False)
    axes = list(axes[:, 0])
    logs = [log] + ([against] if against is not None else [])
    unit = f" [{log.unit}]" if log.unit else ""
    ax = axes.pop(0)
    for a in logs:
        ax.loglog(*_positive(a.spectrum), lw=0.7, label=a.file)
    _label(ax, log.peaks, " rad/s")
    _limits(ax, log.spectrum[0], [p.peak.position for p in log.peaks[:LABELLED_PEAKS]])
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel(f"amplitude{unit}")
    ax.set_title(f"frequency spectrum of {log.column}", fontsize=10)
    if log.angle is not None:
        ax = axes.pop(0)
        for a in logs:
            ax.loglog(*_positive(a.order_spectrum), lw=0.7, label=a.file)
        _label(ax, log.order_peaks, "")
        _limits(
            ax,
            log.order_spectrum[0],
            log.positions() + [p.peak.position for p in log.order_peaks[:LABELLED_PEAKS]],
        )
        ax.set_xlabel(f"order of the {log.angle.kind} angle {log.angle.name}")
        ax.set_ylabel(f"amplitude{unit}")
        ax.set_title(f"order spectrum of {log.column}", fontsize=10)
    if against is not None:
        ax = axes.pop(0)
        labels = [f"{s.position:g}" for s in rows]
        ax.bar(
            labels,
            [s.suppression_dB for s in rows],
            color=["tab:green" if s.suppression_dB < 0 else "tab:red" for s in rows],
        )
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_xlabel("order" if log.angle is not None else "frequency [rad/s]")
        ax.set_ylabel("suppression [dB]")
        ax.set_title(f"{against.file} against {log.file}: 20 log10(after / before)", fontsize=10)
    for ax in fig.axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0] and against is not None:
            ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return save_png(fig, path, DPI)


def _limits(ax, positions, shown: list[float]) -> None:
    """The x range: from the spectrum's second line to twice the highest of ``shown`` (its labelled
    peaks and tracked orders), within the spectrum."""
    low = float(positions[1])
    high = 2 * max(shown) if shown else float(positions[-1])
    ax.set_xlim(low, min(max(high, 10 * low), float(positions[-1])))


def _positive(spectrum):
    """The points of a spectrum above 0 (a log axis drops the rest)."""
    positions, amplitudes = spectrum
    keep = amplitudes > 0
    return positions[keep], amplitudes[keep]


def _label(ax, peaks: list[LabelledPeak], unit: str) -> None:
    """Mark the `LABELLED_PEAKS` largest peaks, each with its position and its cause's kind."""
    for p in peaks[:LABELLED_PEAKS]:
        kind = "" if p.cause is None else f" {p.cause.kind}"
        ax.annotate(
            f"{p.peak.position:.4g}{unit}{kind}",
            (p.peak.position, p.peak.amplitude),
            xytext=(0, 4),
            textcoords="offset points",
            ha="center",
            fontsize=7,
        )
        ax.plot([p.peak.position], [p.peak.amplitude], "v", ms=4, color="k")
