"""Markdown helpers shared by the docs' generators (docs/gen_*.py): text from the code made safe for a
table cell or a paragraph."""

from __future__ import annotations

import html


def inline(text: str) -> str:
    """``text`` as Markdown prose: no HTML, no emphasis, no link or reference syntax."""
    text = html.escape(" ".join(str(text).split()), quote=False)
    for char in "\\`*_[]":
        text = text.replace(char, "\\" + char)
    return text


def cell(text: str) -> str:
    """``text`` for a table cell (its pipes escaped too)."""
    return inline(text).replace("|", "\\|")


def code(text: str) -> str:
    """``text`` as inline code in a table cell."""
    text = str(text).replace("|", "\\|")
    return f"``{text}``" if "`" in text else f"`{text}`"
