"""The examples' pages (examples/*.md), generated at build time: each script of examples/ (jupytext's
percent format) as its Markdown cells and code cells, with each code cell's output as
``docs/make_results.py examples`` last recorded it (docs/examples/outputs/); a cell changed since has
none until that runs again. The build itself runs no example."""

from __future__ import annotations

import sys
import json
from pathlib import Path

import jupytext
import mkdocs_gen_files

sys.path.insert(0, str(Path(__file__).parent))  # the docs' helpers, beside this script
from make_results import EXAMPLE_OUTPUTS, cell_key  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def page(path: Path) -> str:
    notebook = jupytext.read(path)
    record_path = EXAMPLE_OUTPUTS / f"{path.stem}.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {"stamp": None, "cells": {}}
    lines = []
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            lines += [cell.source, ""]
            if len(lines) == 2:  # after the title: where it is and how its outputs were made
                lines += [
                    f"`examples/{path.name}`: run it with `python examples/{path.name}`, or open it as a"
                    " notebook (`jupytext --to notebook`).",
                    "",
                ]
                if record["stamp"]:
                    lines += [f'!!! info "Outputs"\n    {record["stamp"]}', ""]
            continue
        lines += ["```python", cell.source.strip(), "```", ""]
        output = record["cells"].get(cell_key(cell.source))
        if output:
            lines += [output, ""]
    return "\n".join(lines)


nav = mkdocs_gen_files.Nav()
for path in EXAMPLES:
    with mkdocs_gen_files.open(f"examples/{path.stem}.md", "w") as f:
        f.write(page(path))
    mkdocs_gen_files.set_edit_path(f"examples/{path.stem}.md", f"../examples/{path.name}")
    nav[jupytext.read(path).cells[0].source.lstrip("# ").splitlines()[0]] = f"{path.stem}.md"
with mkdocs_gen_files.open("examples/SUMMARY.md", "w") as f:
    f.writelines(nav.build_literate_nav())
