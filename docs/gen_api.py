"""The Python API reference (reference/api/*.md), generated at build time: one page per public module of
mprc (no part of its name private, the command line aside: its reference is the CLI page), each a
mkdocstrings directive that renders the module's docstrings."""

from __future__ import annotations

from pathlib import Path

import mkdocs_gen_files

SRC = Path(__file__).resolve().parents[1] / "src"


def public_modules() -> list[str]:
    names = []
    for path in sorted((SRC / "mprc").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts) or parts[:2] == ["mprc", "cli"]:
            continue
        names.append(".".join(parts))
    return names


nav = mkdocs_gen_files.Nav()
for module in public_modules():
    path = f"reference/api/{module}.md"
    with mkdocs_gen_files.open(path, "w") as f:
        f.write(f"# {module}\n\n::: {module}\n")
    source = module.replace(".", "/")
    is_package = (SRC / source).is_dir()
    mkdocs_gen_files.set_edit_path(path, f"../src/{source}{'/__init__' if is_package else ''}.py")
    nav[tuple(module.split(".")[1:]) or ("mprc",)] = f"{module}.md"
with mkdocs_gen_files.open("reference/api/SUMMARY.md", "w") as f:
    f.writelines(nav.build_literate_nav())
