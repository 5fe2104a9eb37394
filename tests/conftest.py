"""Fixtures that several test files share, built once per test session.

- ``core_build(cc, precision)``: core/ configured, built and installed by CMake on its own (the
  standalone library mprc_control, the host library and the C unit tests), once per compiler and
  precision for the whole session, shared by tests/test_core_c.py, test_export_c.py and
  test_embedded_build.py. Under pytest-xdist the workers share one build through a file lock.
"""

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from systools import compiler, file_lock

CORE = Path(__file__).resolve().parents[1] / "core"


def shared_dir(tmp_path_factory) -> Path:
    """A folder of this session's that every pytest-xdist worker sees (the base temp folder without xdist)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@dataclass(frozen=True)
class CoreBuild:
    build: Path   # the CMake build folder (ctest runs here)
    prefix: Path  # `cmake --install` prefix: include/mprc, lib/libmprc_control.a, CMake package, pkg-config
    log: str      # the verbose log of building the target mprc_control alone (its compile lines)


def _run(*cmd):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))}\n{r.stdout}\n{r.stderr}"
    return r.stdout


def _build(root: Path, cc: str, precision: str) -> CoreBuild:
    name = f"{cc}-{precision}"
    build, prefix, log = root / f"build-{name}", root / f"prefix-{name}", root / f"{name}.log"
    with file_lock(root / f"{name}.lock"):
        if not log.exists():  # written last: a build another worker finished
            _run("cmake", "-S", CORE, "-B", build, f"-DCMAKE_C_COMPILER={compiler(cc)}",
                 f"-DMPRC_USE_FLOAT={'ON' if precision == 'float' else 'OFF'}", "-DCMAKE_BUILD_TYPE=Release")
            text = _run("cmake", "--build", build, "--target", "mprc_control", "--verbose")
            _run("cmake", "--build", build)  # the rest: mprc_core and the C unit tests
            _run("cmake", "--install", build, "--prefix", prefix)
            tmp = log.with_suffix(".part")
            tmp.write_text(text)
            tmp.rename(log)
    return CoreBuild(build, prefix, log.read_text())


@pytest.fixture(scope="session")
def core_build(tmp_path_factory):
    """``core_build(cc, precision)`` -> CoreBuild, for cc in gcc, clang and precision double, float."""
    root = shared_dir(tmp_path_factory) / "core-builds"
    root.mkdir(exist_ok=True)
    builds = {}

    def get(cc: str = "gcc", precision: str = "double") -> CoreBuild:
        assert cc in ("gcc", "clang") and precision in ("double", "float"), (cc, precision)
        if shutil.which("cmake") is None:
            pytest.fail("cmake is needed to build the C core on its own (pip install cmake)")
        if (cc, precision) not in builds:
            builds[cc, precision] = _build(root, cc, precision)
        return builds[cc, precision]
    return get
