"""The figure of `mprc analyze`: the frequency spectrum of a log with its significant peaks labelled,
its order spectrum, and, against a second log, both overlaid and the suppression per order or
frequency."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mprc.analysis.log_analysis import NOT_LOCKED, LabelledPeak, LogAnalysis
from mprc.analysis.log_comparison import Suppression
from mprc.plotting import save_png, subplots

__all__ = ["FIGSIZE_IN", "DPI", "LABELLED_PEAKS", "write_log_figure"]

#: the figure's size [in] per panel row, and its resolution [dots per inch]
FIGSIZE_IN = (10.0, 3.2)
DPI = 100
#: the largest peaks labelled in each spectrum
LABELLED_PEAKS = 5
#: a peak's label is left out when its position is within this factor of a stronger labelled one's
#: (on the log axis: ~8 %)
LABEL_SPACING = 1.08
#: the heights [fraction of the axes] of the rows the labels are written in, neighbours in turn
LABEL_ROWS = (0.9, 0.82, 0.74)
#: the most characters of a cause's label written at its peak (a longer one is cut, ending in "...")
LABEL_CHARS = 44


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
    _limits(ax, log.spectrum[0], [p.peak.position for p in log.peaks])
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
            log.positions() + [p.peak.position for p in log.order_peaks],
        )
        ax.set_xlabel(f"order of the {log.angle.kind} angle {log.angle.name}")
        ax.set_ylabel(f"amplitude{unit}")
        ax.set_title(f"order spectrum of {log.column}", fontsize=10)
    if against is not None:
        ax = axes.pop(0)
        labels = [f"{s.position:g}" for s in rows]
        bars = ax.bar(
            labels,
            [s.suppression_dB for s in rows],
            color=["tab:green" if s.suppression_dB < 0 else "tab:red" for s in rows],
        )
        ax.bar_label(bars, labels=[f"{s.suppression_dB:.1f} dB" for s in rows], fontsize=7, padding=2)
        ax.set_ymargin(0.15)  # room for the values beyond the longest bar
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
    """The x range: from the spectrum's second line to twice the highest of ``shown`` (its listed
    peaks and tracked orders), within the spectrum."""
    low = float(positions[1])
    high = 2 * max(shown) if shown else float(positions[-1])
    ax.set_xlim(low, min(max(high, 10 * low), float(positions[-1])))


#: the most points a spectrum's line is drawn with (a longer one is drawn by its blocks' maxima)
DRAWN_POINTS = 4000


def _positive(spectrum):
    """The points of a spectrum above 0 (a log axis drops the rest), at most `DRAWN_POINTS` of them: of a
    longer spectrum each block's largest, so that every peak is drawn at its height."""
    positions, amplitudes = spectrum
    keep = amplitudes > 0
    positions, amplitudes = positions[keep], amplitudes[keep]
    block = -(-positions.size // DRAWN_POINTS)
    if block > 1:
        n = positions.size // block * block
        top = amplitudes[:n].reshape(-1, block).argmax(axis=1) + np.arange(0, n, block)
        positions, amplitudes = positions[top], amplitudes[top]
    return positions, amplitudes


def _label(ax, peaks: list[LabelledPeak], unit: str) -> None:
    """Mark the `LABELLED_PEAKS` largest peaks, each with its position and its cause's label
    (`_short`); a peak within `LABEL_SPACING` of a stronger labelled one is marked without a label.
    The labels are written in `LABEL_ROWS` near the top, neighbours from left to right in turn, so
    that long ones do not run into each other, each joined to its peak by a thin line."""
    written: list[LabelledPeak] = []
    for p in peaks[:LABELLED_PEAKS]:
        x = p.peak.position
        ax.plot([x], [p.peak.amplitude], "v", ms=4, color="k")
        if not any(max(x / w.peak.position, w.peak.position / x) < LABEL_SPACING for w in written):
            written.append(p)
    for j, p in enumerate(sorted(written, key=lambda p: p.peak.position)):
        cause = "" if p.cause is None else f" {_short(p.cause.label)}"
        ax.annotate(
            f"{p.peak.position:.4g}{unit}{cause}",
            (p.peak.position, p.peak.amplitude),
            xytext=(p.peak.position, LABEL_ROWS[j % len(LABEL_ROWS)]),
            textcoords=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=7,
            arrowprops={"arrowstyle": "-", "lw": 0.4, "color": "0.5"},
        )
    if written:
        ax.set_ymargin(0.45)  # room above the highest peak for the labels' rows


def _short(label: str) -> str:
    """A cause's label to write at its peak: without its hint of the row to add, "not locked to the
    angle" as "unlocked", at most `LABEL_CHARS` characters."""
    label = label.split(", not modelled:")[0].replace(f"{NOT_LOCKED}:", "unlocked,")
    return label if len(label) <= LABEL_CHARS else label[: LABEL_CHARS - 3].rstrip(" ,") + "..."
