"""Titled tables of text cells, rendered as HTML or Markdown, and the style sheet of the HTML
reports (`mprc reproduce`, `mprc compare`, `mprc sweep`): a module of its own, so that a report
imports neither the reproduction nor the analysis behind it."""

from __future__ import annotations

import html
import math
import re
from dataclasses import dataclass

__all__ = ["Table", "CSS", "decibels", "engineering", "prose_html"]


@dataclass
class Table:
    """A titled table of text cells, rendered as HTML or Markdown."""

    title: str
    header: list[str]
    rows: list[list[str]]
    note: str = ""

    def html(self) -> str:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in self.header)
        body = "".join(
            "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in self.rows
        )
        note = f"<p class='note'>{html.escape(self.note)}</p>" if self.note else ""
        return f"<h3>{html.escape(self.title)}</h3><table><tr>{head}</tr>{body}</table>{note}"

    def markdown(self) -> str:
        lines = [
            f"### {self.title}",
            "",
            "| " + " | ".join(self.header) + " |",
            "|" + "---|" * len(self.header),
        ]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return "\n".join(lines + ([""] + [self.note] if self.note else []) + [""])


#: the HTML reports' style sheet
CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0;font-size:0.9em}td,th{border:1px solid #bbb;padding:3px 8px}
th{background:#eee}.note{font-size:0.85em;color:#555;max-width:1000px}img{max-width:100%;border:1px solid #ddd}
figure{margin:1em 0}figcaption{font-size:0.9em;color:#444}"""


_PREFIXES = {-18: "a", -15: "f", -12: "p", -9: "n", -6: "\u00b5", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}


def decibels(x_dB: float) -> str:
    """A level or a change in decibels, signed, to 0.1 dB: ``-31.4 dB``."""
    return f"{x_dB:+.1f} dB"


def engineering(x: float | None, unit: str, digits: int = 3, prefix: bool = True) -> str:
    """``x`` [``unit``] in engineering notation, ``digits`` significant digits and an SI prefix:
    ``engineering(0.000132, "rad/s")`` is ``132 \u00b5rad/s``; without ``prefix`` (a unit that takes
    none) the power of ten is written out, a multiple of 3: ``132e-6 kg m^2``; ``-`` for None or NaN."""
    if x is None or math.isnan(x):
        return "-"
    if x == 0:
        return f"0 {unit}"
    exponent = min(max(3 * math.floor(math.log10(abs(x)) / 3), -18), 9)
    mantissa = x / 10**exponent
    if abs(float(f"{mantissa:.{digits}g}")) >= 1000 and exponent < 9:  # rounded up into the next prefix
        exponent, mantissa = exponent + 3, mantissa / 1000
    decimals = max(digits - 1 - math.floor(math.log10(abs(float(f"{mantissa:.{digits}g}")))), 0)
    if not prefix:
        return (
            f"{mantissa:.{decimals}f}" + (f"e{exponent}" if exponent else "") + (f" {unit}" if unit else "")
        )
    return f"{mantissa:.{decimals}f} {_PREFIXES[exponent]}{unit}"


def prose_html(text: str) -> str:
    """Text as HTML: escaped, with each backticked span (single or double) set as ``<code>``."""
    return re.sub(r"``?([^`]+)``?", r"<code>\1</code>", html.escape(text))
