"""Debian packages the tests need (compilers, valgrind, a browser), installed once when missing.

CI runs as root on a fresh machine, so a test installs what it needs with apt-get the first
time; the install takes a lock shared by every pytest process (pytest-xdist's workers and any
other run on the machine), since two apt-gets at once fail on dpkg's own lock.
"""

import contextlib
import fcntl
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Callable, Optional

import pytest

#: one lock for every apt-get that a test starts on this machine
APT_LOCK = Path(tempfile.gettempdir()) / "mprc-tests-apt.lock"


@contextlib.contextmanager
def file_lock(path: Path):
    """Exclusive lock on ``path`` (created if missing) across processes, held inside the block."""
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def need(tool: str, *packages: str, works: Optional[Callable[[], bool]] = None) -> str:
    """The path of ``tool``, installing the Debian ``packages`` (default: ``tool``) if it is missing
    or ``works()`` says it does not work yet (clang without libFuzzer); fails the test if it cannot."""
    packages = packages or (tool,)
    ok = works or (lambda: shutil.which(tool) is not None)
    if not ok():
        with file_lock(APT_LOCK):
            if not ok():  # another process may have installed it while this one waited
                env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive",
                       "PATH": os.environ.get("PATH", "") + ":/usr/sbin:/usr/bin:/sbin:/bin"}
                for step in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", *packages]):
                    r = subprocess.run(step, capture_output=True, text=True, env=env)
                    if r.returncode != 0:
                        pytest.fail(f"{tool} is needed and `{' '.join(step)}` failed (run as root with Debian's "
                                    f"package registry reachable):\n{r.stderr[-2000:]}")
    path = shutil.which(tool)
    if path is None or not ok():
        pytest.fail(f"{tool} is needed: install the Debian packages {' '.join(packages)}")
    return path


def compiler(name: str) -> str:
    """The path of the C compiler ``name`` (gcc, clang with its sanitizer runtimes, or cc)."""
    if name == "clang":
        return need("clang", "clang", "libclang-rt-dev")
    return need(name, "gcc")
