"""The C library's reference (reference/c/*.md), generated at build time from its headers
(core/control/include/mprc/*.h): each header's comments as text, in order, each followed by the
declarations it documents, so the headers' documentation (units, difference equations) is the page."""

from __future__ import annotations

import sys
import re
import textwrap
from pathlib import Path

import mkdocs_gen_files

sys.path.insert(0, str(Path(__file__).parent))  # the docs' helpers, beside this script
from _gen_text import inline  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HEADERS = sorted((ROOT / "core" / "control" / "include" / "mprc").glob("*.h"))
#: the headers' machinery, not their interface: the link names' macros, the include guard, the C++ linkage
MACHINERY = (
    re.compile(r"^#define (\w+) MPRC_SYMBOL\(\1\)\n", re.M),
    re.compile(r"^#ifndef (MPRC_\w+_H)\n#define \1\n", re.M),
    re.compile(r"^#ifdef __cplusplus\n(extern \"C\" \{|\})\n#endif.*\n", re.M),
    re.compile(r"^#endif.*\s*\Z", re.M),  # the guard's end, the file's last line
)


def interface(text: str) -> str:
    for pattern in MACHINERY:
        text = pattern.sub("", text)
    return text


def items(text: str) -> list[tuple[str, str]]:
    """The header as ("comment", text) and ("code", text) items, in order: a comment is one at the top
    level starting its line; code runs to a blank line outside braces (comments inside it stay)."""
    out, code, depth = [], [], 0
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if depth == 0 and line.lstrip().startswith("/*") and not code:
            block = [line]
            while "*/" not in block[-1]:
                i += 1
                block.append(lines[i])
            out.append(("comment", "\n".join(block)))
        elif depth == 0 and not line.strip():
            if code:
                out.append(("code", "\n".join(code)))
                code = []
        else:
            code.append(line)
            depth += line.count("{") - line.count("}")
        i += 1
    if code:
        out.append(("code", "\n".join(code)))
    return out


def comment_markdown(comment: str) -> str:
    """A C comment as Markdown: prose joined into paragraphs; indented or column-aligned lines (equations,
    tables) kept as text."""
    body = re.sub(r"^\s*/\*+ ?|\s*\*+/\s*$", "", comment.strip())
    lines = [re.sub(r"^\s*\* ?", "", line) for line in body.splitlines()]
    out, prose, pre = [], [], []

    def flush():
        if prose:
            out.append(inline(" ".join(prose)))
            prose.clear()
        if pre:
            out.append("```text\n" + textwrap.dedent("\n".join(pre)) + "\n```")
            pre.clear()

    following = [*lines[1:], ""]
    for line, after in zip(lines, following):
        aligned = (
            line.startswith("    ")
            or re.search(r"\S {3,}\S", line)
            or (re.search(r"\S {2}\S", line) and re.search(r"^    |\S {2,}\S", after))  # a list of terms
            or (re.search(r"\S {2}\S", line) and " = " in line)  # a label and its equation
            or (pre and line.startswith(" "))
        )
        if aligned and line.strip():
            if prose:
                flush()
            pre.append(line)
        elif not line.strip():
            flush()
        else:
            if pre:
                flush()
            prose.append(line.strip())
    flush()
    return "\n\n".join(out)


def declared(code: str) -> str | None:
    """The name a declaration declares (a type, a macro, a function), for its heading."""
    head = code.split("{")[0] if code.lstrip().startswith("static inline") else code
    if code.lstrip().startswith("typedef"):
        found = re.search(r"(\w+)\s*;\s*$", code)
        return found[1] if found else None
    found = re.search(r"^\s*#\s*define\s+(\w+)", code, re.M) or re.search(r"(\w+)\s*\(", head)
    return found[1] if found else None


def page(header: Path) -> str:
    parts = items(interface(header.read_text()))
    title = f"mprc/{header.name}"
    lines = [f"# {title}", ""]
    if parts and parts[0][0] == "comment":
        lines += [comment_markdown(parts.pop(0)[1]), ""]
    lines += [f"Generated from `core/control/include/mprc/{header.name}` when the site is built.", ""]
    pending = None
    for kind, text in parts:
        if kind == "comment":
            if pending:
                lines += [pending, ""]
            pending = comment_markdown(text)
            continue
        name = declared(text)
        if name and not text.lstrip().startswith("#include"):
            lines += [f"### {name}", ""]
        if pending:
            lines += [pending, ""]
            pending = None
        lines += ["```c", text, "```", ""]
    if pending:
        lines += [pending, ""]
    return "\n".join(lines)


nav = mkdocs_gen_files.Nav()
for header in HEADERS:
    path = f"reference/c/{header.stem}.md"
    with mkdocs_gen_files.open(path, "w") as f:
        f.write(page(header))
    mkdocs_gen_files.set_edit_path(path, f"../core/control/include/mprc/{header.name}")
    nav[f"mprc/{header.name}"] = f"{header.stem}.md"
with mkdocs_gen_files.open("reference/c/SUMMARY.md", "w") as f:
    f.writelines(nav.build_literate_nav())
