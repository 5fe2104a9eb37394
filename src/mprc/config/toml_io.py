"""Reading TOML files with errors that name the file (for configurations and schedules)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from mprc.errors import InputError

__all__ = ["read_toml"]


def read_toml(path: str | Path, kind: str) -> dict[str, Any]:
    """The tables of the TOML file ``path``; InputError naming the ``kind`` of file when it cannot."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{kind} file {str(path)!r} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{kind} file {str(path)!r} is not valid TOML: {exc}") from None
    except OSError as exc:
        raise InputError(f"{kind} file {str(path)!r} cannot be read: {exc.strerror}") from None
