"""The line a benchmark prints above its result: the commit (``+ changes`` when the work tree differs from
it), the UTC date and the machine, and any versions the benchmark names."""

from __future__ import annotations

import datetime as dt
import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def stamp(*versions: str) -> str:
    """``commit 1a2b3c4[ + changes], 2026-12-25 10:00 UTC, machine NAME (x86_64, 2 CPUs), Python 3.11.7``
    and ``versions`` (e.g. ``"numpy 2.4.6"``)."""

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        except OSError:
            return ""

    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    changed = " + changes" if git("status", "--porcelain", "--untracked-files=no") else ""
    return ", ".join(
        (
            f"commit {commit}{changed}",
            f"{dt.datetime.now(dt.timezone.utc):%Y-%m-%d %H:%M} UTC",
            f"machine {platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs)",
            f"Python {platform.python_version()}",
            *versions,
        )
    )
