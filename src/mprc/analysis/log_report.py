"""The tables of `mprc analyze`'s analysis of a log (and of a second log against it): the ripple per
order or frequency, the significant peaks with their likely causes, the peaks no configured row
explains, and the suppression per order or frequency; as Markdown and as the JSON object."""

from __future__ import annotations

import math

from mprc.analysis.log_analysis import LabelledPeak, LogAnalysis
from mprc.analysis.log_comparison import Suppression
from mprc.tables import Table

__all__ = ["report_tables", "report_markdown", "report_json"]


def report_tables(log: LogAnalysis, against: LogAnalysis | None, rows: list[Suppression]) -> list[Table]:
    """The tables: each log's ripple and peaks, then the suppression of ``against`` over ``log``."""
    tables = []
    for a in [log] + ([against] if against is not None else []):
        tables += [_components(a), _peaks(a, a.peaks, "frequency spectrum")]
        if a.angle is not None:
            tables.append(_peaks(a, a.order_peaks, "order spectrum"))
        unexplained = [p for p in a.peaks if _unexplained(p)] + [p for p in a.order_peaks if _unexplained(p)]
        if any(p.cause is not None for p in a.peaks + a.order_peaks):
            tables.append(
                Table(
                    f"Peaks of {a.column} that no configured row explains ({a.file})",
                    ["spectrum", "position", "amplitude", "likely cause"],
                    [
                        [
                            "order" if p in a.order_peaks else "frequency",
                            f"{p.peak.position:.6g}" + ("" if p in a.order_peaks else " rad/s"),
                            f"{p.peak.amplitude:.4g}",
                            p.cause.label,
                        ]
                        for p in unexplained
                    ],
                    "add the rows they name to the configuration to model them" if unexplained else "none",
                )
            )
    if against is not None:
        unit = f" [{log.unit}]" if log.unit else ""
        tables.append(
            Table(
                f"Suppression of {log.column}, {against.file} against {log.file}",
                [_position(log), f"before{unit}", f"after{unit}", "suppression [dB]"],
                [
                    [f"{s.position:g}", f"{s.before:.6g}", f"{s.after:.6g}", f"{s.suppression_dB:+.2f}"]
                    for s in rows
                ],
                "suppression = 20 log10(after / before): negative where the ripple went down",
            )
        )
    return tables


def report_markdown(
    log: LogAnalysis, against: LogAnalysis | None, rows: list[Suppression], notes: list[str] = ()
) -> str:
    """All `report_tables` as Markdown, then the ``notes`` (the readers') as a list."""
    text = "\n".join(t.markdown() for t in report_tables(log, against, rows))
    return text + ("\n### Notes\n\n" + "".join(f"- {n}\n" for n in notes) if notes else "")


def report_json(
    log: LogAnalysis, against: LogAnalysis | None, rows: list[Suppression], notes: list[str]
) -> dict:
    """The JSON object: ``log`` and ``against`` (`LogAnalysis.as_dict`, None without a second log),
    ``suppression`` (`Suppression.as_dict`, [] without one), ``unexplained`` (the peaks no configured
    row explains, of both logs) and ``notes`` (the readers' sentences)."""
    unexplained = [p.as_dict("frequency_rad_s", log.unit) for p in log.peaks if _unexplained(p)]
    unexplained += [p.as_dict("order", log.unit) for p in log.order_peaks if _unexplained(p)]
    return {
        "log": log.as_dict(),
        "against": None if against is None else against.as_dict(),
        "suppression": [s.as_dict(log.key, log.unit) for s in rows],
        "unexplained": unexplained,
        "notes": notes,
    }


def _unexplained(p: LabelledPeak) -> bool:
    return p.cause is not None and not p.cause.configured


def _position(a: LogAnalysis) -> str:
    return "order" if a.angle is not None else "frequency [rad/s]"


def _components(a: LogAnalysis) -> Table:
    unit = f" [{a.unit}]" if a.unit else ""
    window = f"window {a.window_s[0]:g} s to {a.window_s[1]:g} s"
    if a.angle is not None:
        return Table(
            f"Ripple of {a.column} by order of {a.angle.kind} angle {a.angle.name} ({a.file}, {window})",
            ["order", f"amplitude{unit}", "phase [deg]", "mean frequency [rad/s]"],
            [
                [
                    f"{c.order:g}",
                    f"{c.amplitude:.6g}",
                    f"{math.degrees(c.phase_rad):.2f}",
                    f"{c.mean_frequency_rad_s:.6g}",
                ]
                for c in a.components
            ],
            f"phase of A sin(order angle + phase), the angle from its {a.angle.source}",
        )
    return Table(
        f"Ripple of {a.column} at fixed frequencies ({a.file}, {window})",
        ["frequency [rad/s]", f"amplitude{unit}", "phase [deg]"],
        [
            [f"{h.frequency_rad_s:.6g}", f"{h.amplitude:.6g}", f"{math.degrees(h.phase_rad):.2f}"]
            for h in a.components
        ],
        "phase of A sin(frequency t + phase), t from the log's first sample",
    )


def _peaks(a: LogAnalysis, peaks: list[LabelledPeak], spectrum: str) -> Table:
    unit = f" [{a.unit}]" if a.unit else ""
    position = "order" if spectrum == "order spectrum" else "frequency [rad/s]"
    rows = [
        [
            f"{p.peak.position:.6g}",
            f"{p.peak.amplitude:.4g}",
            f"{p.peak.prominence_dB:.1f}",
            "-" if p.cause is None else p.cause.label,
        ]
        for p in peaks
    ]
    return Table(
        f"Significant peaks of the {spectrum} of {a.column} ({a.file})",
        [position, f"amplitude{unit}", "prominence [dB]", "likely cause"],
        rows,
        "likely causes from the configuration given with --config"
        if any(p.cause is not None for p in peaks)
        else "give the servo's configuration (--config FILE) to label each peak with its likely cause",
    )
