"""The Debian tools some tests need (compilers, valgrind, a browser): found, never installed.

`.ci/run` installs every package in `.ci/debian-packages` before the suite. A test whose tool is
missing fails under CI (``CI=true``) and skips elsewhere, in both cases with the line that installs it.
"""

import contextlib
import fcntl
import os
import shutil
from pathlib import Path
from typing import Callable, Optional

import pytest

#: the packages' list that .ci/run installs
DEBIAN_PACKAGES = Path(__file__).resolve().parents[1] / ".ci" / "debian-packages"


@contextlib.contextmanager
def file_lock(path: Path):
    """Exclusive lock on ``path`` (created if missing) across processes, held inside the block."""
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def missing(tool: str, packages: tuple) -> None:
    """Fail (under CI) or skip (elsewhere) the test, naming ``tool`` and the line that installs ``packages``."""
    message = f"{tool} is needed: apt-get install -y {' '.join(packages)}"
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(message, pytrace=False)
    pytest.skip(message)


def need(tool: str, *packages: str, works: Optional[Callable[[], bool]] = None) -> str:
    """The path of ``tool`` from the Debian ``packages`` (default: ``tool``); ``works()``, where given,
    must also hold (clang with libFuzzer). Fails under CI, skips elsewhere, where it is missing."""
    packages = packages or (tool,)
    listed = {line.strip() for line in DEBIAN_PACKAGES.read_text().splitlines() if not line.startswith("#")}
    assert set(packages) <= listed, f"{sorted(set(packages) - listed)} are not in {DEBIAN_PACKAGES}"
    path = shutil.which(tool)
    if path is None or (works is not None and not works()):
        missing(tool, packages)
    return path


def compiler(name: str) -> str:
    """The path of the C compiler ``name`` (gcc, clang with its sanitizer runtimes, or cc)."""
    if name == "clang":
        return need("clang", "clang", "libclang-rt-dev")
    return need(name, "gcc")
