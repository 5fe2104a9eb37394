"""The C templates of the exports (``templates/*.c.in``, ``*.h.in``, package data) and their filling.

A template is C text with placeholders ``@KEY@`` (upper-case letters, digits and ``_``, as in
CMake's ``configure_file``; C has no other use for ``@``):

- a line that is nothing but ``@KEY@`` is a block: it becomes the lines of a list of str (an
  empty list removes the line);
- ``@KEY@`` anywhere else in a line becomes a str.

`fill` replaces every placeholder in one pass (a value's own text is not scanned again) and
refuses a placeholder without a value, a value without a placeholder and a value of the wrong kind,
so a template and its caller cannot drift apart silently.
"""

from __future__ import annotations

import re
from functools import cache
from importlib import resources

__all__ = ["template", "fill"]

_KEY = re.compile(r"@([A-Z][A-Z0-9_]*)@")


@cache
def template(name: str) -> str:
    """The text of ``templates/<name>`` (e.g. ``main.c.in``), as installed with the package."""
    return (resources.files("mprc.deploy") / "templates" / name).read_text(encoding="utf-8")


def fill(text: str, **values: str | list[str]) -> str:
    """``text`` with each ``@KEY@`` replaced by ``values[KEY]``: a list of lines for a placeholder
    alone on its line, a str elsewhere (module docstring).

    Raises
    ------
    KeyError
        A placeholder has no value.
    ValueError
        A value has no placeholder, or a block is given a str or an inline placeholder a list.
    """
    used = set()

    def value(key: str, block: bool):
        if key not in values:
            raise KeyError(f"template placeholder @{key}@ has no value")
        v = values[key]
        if isinstance(v, str) == block:
            raise ValueError(
                f"template placeholder @{key}@ takes {'a list of lines' if block else 'a str'}, "
                f"not {type(v).__name__}"
            )
        used.add(key)
        return v

    out = []
    for line in text.split("\n"):
        block = _KEY.fullmatch(line)
        if block:
            out += value(block[1], True)
        else:
            out.append(_KEY.sub(lambda m: value(m[1], False), line))
    unused = set(values) - used
    if unused:
        raise ValueError(f"values without a placeholder in the template: {', '.join(sorted(unused))}")
    return "\n".join(out)
