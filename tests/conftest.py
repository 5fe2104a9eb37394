"""Fixtures that several test files share, built once per test session.

- ``core_build(cc, precision)``: core/ configured, built and installed by CMake on its own, once
  per compiler and precision for the whole session, shared by tests/test_core_c.py,
  test_export_c.py, test_embedded_build.py and test_fuzz.py: with gcc the standalone library
  mprc_control, the host library and the C unit tests (ctest); with clang mprc_control alone
  (``-DMPRC_BUILD_TESTS=OFF``, as a cross build; test_embedded_build.py compiles the host sources
  with clang on its own).
- ``chromium``: Debian's headless chromium driven by selenium (the HTML reports of `mprc reproduce` and
  `mprc compare` checked in a real browser), once per module.
- ``exported_design``: ``mprc export-c``'s files of the corrected preset (``export_c(preset("corrected"),
  folder)``: mprc_design.h and main.c), exported once for the session. Read it, do not write into
  it: a test that needs the files in a folder of its own copies them.

Under pytest-xdist the workers share each of them through a file lock (``shared_dir``).
"""

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from systools import compiler, file_lock, need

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
    full = cc == "gcc"  # the host library and the C unit tests too (ctest: tests/test_core_c.py)
    with file_lock(root / f"{name}.lock"):
        if not log.exists():  # written last: a build another worker finished
            _run("cmake", "-S", CORE, "-B", build, f"-DCMAKE_C_COMPILER={compiler(cc)}",
                 f"-DMPRC_USE_FLOAT={'ON' if precision == 'float' else 'OFF'}", "-DCMAKE_BUILD_TYPE=Release",
                 f"-DMPRC_BUILD_TESTS={'ON' if full else 'OFF'}")
            text = _run("cmake", "--build", build, "--target", "mprc_control", "--verbose")
            if full:
                _run("cmake", "--build", build)  # the rest: mprc_core and the C unit tests
            _run("cmake", "--install", build, "--prefix", prefix)
            tmp = log.with_suffix(".part")
            tmp.write_text(text)
            tmp.rename(log)
    return CoreBuild(build, prefix, log.read_text())


@pytest.fixture(scope="session")
def core_build(tmp_path_factory):
    """``core_build(cc, precision)`` -> CoreBuild, for cc in gcc, clang and precision double, float
    (clang: mprc_control and its installed package only, no ctest)."""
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


@pytest.fixture(scope="session")
def exported_design(tmp_path_factory) -> Path:
    """The folder of ``export_c(preset("corrected"), folder)`` (mprc_design.h, main.c), exported once
    for the session (shared by the xdist workers). Read only: copy the files to write beside them."""
    from mprc.config import preset
    from mprc.deploy.export_c import export_c

    root = shared_dir(tmp_path_factory) / "exports"
    root.mkdir(exist_ok=True)
    folder = root / "corrected"
    with file_lock(root / "corrected.lock"):
        if not folder.exists():  # renamed into place last: an export another worker finished
            part = root / "corrected.part"
            shutil.rmtree(part, ignore_errors=True)
            export_c(preset("corrected"), part)
            part.rename(folder)
    return folder


#: the longest test files, longest first (CPU-s on a quiet 2-core machine, 2026-12-15: 35, 26, 21,
#: 17, 14, 12, 11, 10, 9); the rest follow in their own order. pytest-xdist hands files to its
#: workers in this order (`--no-loadscope-reorder` in pyproject.toml), so that no long file starts
#: last while the other worker idles. A wrong or stale list costs only time.
LONGEST_FIRST = ("test_reproduce.py", "test_export_fmu.py", "test_design.py", "test_compare.py", "test_fuzz.py",
                 "test_export_c.py", "test_alternatives.py", "test_design_verdict.py", "test_embedded_build.py",
                 "test_sweep.py", "test_figure_backend.py")


def pytest_collection_modifyitems(items):
    """The collected tests, file by file, with the `LONGEST_FIRST` files at the front (a stable sort:
    every file keeps its own order, and the others theirs)."""
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(LONGEST_FIRST)))


@pytest.fixture(scope="module")
def chromium():
    """Debian's chromium and chromedriver (.ci/debian-packages)."""
    need("chromium", "chromium", "chromium-driver")
    need("chromedriver", "chromium", "chromium-driver")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    yield driver
    driver.quit()
