"""The configuration reference (reference/config.md), generated at build time from the schema
(`mprc.config.SCHEMA`): every field with its unit, valid range, default and meaning, the tables'
columns, and the C core's capacities and limits (`mprc.config.capacities`)."""

from __future__ import annotations

import sys
from pathlib import Path
import re

import mkdocs_gen_files

sys.path.insert(0, str(Path(__file__).parent))  # the docs' helpers, beside this script
from _gen_text import cell, code, inline  # noqa: E402

from mprc.config import DEFAULT_PRESET, PRESETS, SCHEMA, preset
from mprc.config.capacities import CAPACITIES, LIMITS

#: the unit a name's suffix states, where the field's doc has no [unit]
SUFFIX_UNITS = {
    "Nm": "N m",
    "rad": "rad",
    "Wb": "Wb",
    "kgm2": "kg m^2",
    "s": "s",
    "rad_s": "rad/s",
    "Hz": "Hz",
    "A": "A",
    "V": "V",
    "H": "H",
    "ohm": "ohm",
}


def unit(field) -> str:
    """The field's unit: the first [unit] of its doc, else its name's suffix, else none (a count, a
    switch, a choice)."""
    found = re.search(r"\[([^\]]+)\]", field.doc)
    if found:
        return found[1]
    for suffix, text in sorted(SUFFIX_UNITS.items(), key=lambda kv: -len(kv[0])):
        if field.name.endswith("_" + suffix):
            return text
    return "-"


def value_text(value) -> str:
    if isinstance(value, tuple):
        return f"{len(value)} rows"
    if isinstance(value, bool):
        return code(str(value).lower())
    if isinstance(value, float):
        return code(f"{value:g}")
    if isinstance(value, list):
        return code("[" + ", ".join(f"{v:g}" for v in value) + "]")
    return code(value)


def section(name: str) -> str:
    return name.split(".", 1)[0] if "." in name else "tables"


def page() -> str:
    default, paper = preset(DEFAULT_PRESET), preset("paper")
    lines = [
        "# Configuration",
        "",
        "Generated from the configuration's schema (`mprc.config.SCHEMA`) when the site is built. A"
        " configuration is a TOML file of `[section] key = value` (`--config FILE`; `mprc params --save"
        " FILE` writes one) over a preset (`--preset`, default"
        f" `{DEFAULT_PRESET}`; the presets: {', '.join(code(p) for p in PRESETS)}), or single fields on the"
        " command line (`--set KEY=VALUE`, a table's cell as `--set 'flux[2].psi_d_Wb=1e-3'`, rows counted"
        " from 1). Every value is SI; the unit is in the field's name and in its meaning. A value outside"
        " its range stops the command before anything runs, with one line naming the field, the value and"
        " the range (exit code 2). `mprc params` lists the same fields with their values in a given"
        " configuration.",
        "",
        f"The default is the `{DEFAULT_PRESET}` preset's value, *paper* the `paper` preset's (the paper's"
        " Tables 1 and 2).",
        "",
    ]
    current = None
    for f in SCHEMA:
        if f.kind == "table":
            continue
        if section(f.name) != current:
            current = section(f.name)
            lines += ["", f"## {current}", "", "| Field | Unit | Range | Default | paper | Meaning |"]
            lines.append("|---|---|---|---|---|---|")
        lines.append(
            f"| {code(f.name)} | {cell(unit(f))} | {cell(f.range_text())} | {value_text(default[f.name])} "
            f"| {value_text(paper[f.name])} | {cell(f.doc)} |"
        )
    lines += [
        "",
        "## Tables",
        "",
        "Tables are TOML arrays of tables (`[[name]]`), one row each; a table in a"
        " file replaces the preset's rows as a whole (`name = []`: none). The most rows a table holds is"
        " the C core's capacity.",
        "",
    ]
    for f in SCHEMA:
        if f.kind != "table":
            continue
        key = ", ".join(code(k) for k in ((f.key,) if isinstance(f.key, str) else f.key))
        lines += [
            f"### {f.name}",
            "",
            f"{inline(f.doc)}.",
            "",
            f"At most {f.max_len} rows; no two rows share {key}. Default: {value_text(default[f.name])}"
            f" (paper: {value_text(paper[f.name])}).",
            "",
            "| Column | Unit | Range | Default | Meaning |",
            "|---|---|---|---|---|",
        ]
        for c in f.columns:
            col_default = (
                "optional" if c.optional else ("required" if c.default is None else value_text(c.default))
            )
            lines.append(
                f"| {code(c.name)} | {cell(unit(c))} | {cell(c.range_text())} | {col_default} | {cell(c.doc)} |"
            )
        lines.append("")
    lines += [
        "## Capacities and limits of the C core",
        "",
        "Read from the installed library's constant table (`mprc.config.capacities`); a build of the C core"
        " may set its own capacities.",
        "",
        "| Name | Value | Kind |",
        "|---|---|---|",
    ]
    lines += [f"| {code(k)} | {v} | capacity |" for k, v in CAPACITIES.items()]
    lines += [f"| {code(k)} | {v:g} | limit |" for k, v in LIMITS.items()]
    return "\n".join(lines) + "\n"


with mkdocs_gen_files.open("reference/config.md", "w") as out:
    out.write(page())
mkdocs_gen_files.set_edit_path("reference/config.md", "../src/mprc/config/_schema.py")
