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

- ``no_figure``: the test runs without `mprc simulate`'s and `mprc sweep`'s figures (tests/figureless.py).

Under pytest-xdist the workers share each of them through a file lock (``shared_dir``).

The markers (pyproject.toml, tests/README.md) are set here at collection: ``fast`` on the tests of
`FAST_FILES` that need no system tool; ``compiler``, ``valgrind``, ``clang``, ``browser``, ``arm`` and
``dask`` on every test whose code, fixtures or module helpers reach what needs the tool
(`TOOL_MARKERS`), so that the marks follow the code.
"""

import functools
import inspect
import itertools
import os
import re
import shutil
import subprocess
import tokenize
from dataclasses import dataclass
from pathlib import Path

import pytest

from figureless import figureless
from systools import compiler, file_lock, need

TESTS = Path(__file__).resolve().parent
CORE = TESTS.parent / "core"


def shared_dir(tmp_path_factory) -> Path:
    """A folder of this session's that every pytest-xdist worker sees (the base temp folder without xdist)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@dataclass(frozen=True)
class CoreBuild:
    build: Path  # the CMake build folder (ctest runs here)
    prefix: Path  # `cmake --install` prefix: include/mprc, lib/libmprc_control.a, CMake package, pkg-config
    log: str  # the verbose log of building the target mprc_control alone (its compile lines)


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
            _run(
                "cmake",
                "-S",
                CORE,
                "-B",
                build,
                f"-DCMAKE_C_COMPILER={compiler(cc)}",
                f"-DMPRC_USE_FLOAT={'ON' if precision == 'float' else 'OFF'}",
                "-DCMAKE_BUILD_TYPE=Release",
                f"-DMPRC_BUILD_TESTS={'ON' if full else 'OFF'}",
            )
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
LONGEST_FIRST = (
    "test_docs.py",  # the site's two builds and the docs' commands: 103 s wall in one process (load 2-4)
    "test_reproduce.py",
    "test_export_fmu.py",
    "test_target.py",
    "test_design.py",
    "test_compare.py",
    "test_fuzz.py",
    "test_export_c.py",
    "test_alternatives.py",
    "test_design_verdict.py",
    "test_embedded_build.py",
    "test_sweep.py",
    "test_figure_backend.py",
    "test_markers.py",
)


#: the files of the ``fast`` tier (`python -m pytest -m fast`, the edit loop): each under 3 s in one
#: process (`python -m pytest -n 0 --durations=0`); their tests that reach a system tool
#: (`TOOL_MARKERS`) or are marked slow are left out of it
FAST_FILES = (
    "test_analysis_continuous.py",
    "test_excitation.py",
    "test_analysis_discrete.py",
    "test_analysis_batched.py",
    "test_gain_limits.py",
    "test_loop_cache.py",
    "test_design_labels.py",
    "test_scenario.py",
    "test_twin.py",
    "test_trig.py",
    "test_layout.py",
    "test_c_template.py",
    "test_systools.py",
    "test_sweep_batch.py",
    "test_style.py",
    "test_logs.py",
    "test_order_tracking.py",
    "test_identify.py",
    "test_attribution.py",
)

#: marker -> what a test's code reaches when it needs the tool: a call of tests/systools.py's
#: `need` or `compiler`, the fixtures that call them (``core_build``, ``chromium``), a C compiler
#: found on PATH, mprc.deploy.cost's compiled tick driver, Dask's ``distributed``, the arm toolchain and QEMU
TOOL_MARKERS = {
    "compiler": re.compile(r"\bcompiler\(|\bcore_build\b|which\(\"cc\"\)|\bcompile_inputs\("),
    "valgrind": re.compile(r"need\(\"valgrind\""),
    "clang": re.compile(r"compiler\(\"clang\"\)|need\(\"clang\""),
    "browser": re.compile(r"need\(\"chromium\""),
    "dask": re.compile(r"\bdistributed\b"),
    "arm": re.compile(r"need\(\"(arm-none-eabi-gcc|qemu-system-arm)\""),
}


@functools.lru_cache(maxsize=None)
def _reached(fn) -> frozenset:
    """The functions ``fn`` calls by name, transitively, among those defined in its own module (with
    ``fn``): a test's helpers, a fixture's."""
    out, todo = set(), [inspect.unwrap(fn)]
    while todo:
        f = todo.pop()
        if f in out or not inspect.isfunction(f):
            continue
        out.add(f)
        for name in set(re.findall(r"\b(\w+)\(", _source(f))):
            g = f.__globals__.get(name)
            g = inspect.unwrap(g) if callable(g) else None
            if inspect.isfunction(g) and g.__module__ == f.__module__:
                todo.append(g)
    return frozenset(out)


def _in_tests(fn) -> bool:
    try:
        return Path(inspect.getsourcefile(fn)).resolve().parent == TESTS
    except TypeError:
        return False


@functools.lru_cache(maxsize=None)
def _source(fn) -> str:
    """The code of ``fn`` without its comments."""
    try:
        text = inspect.getsource(fn)
    except (OSError, TypeError):
        return ""
    if "#" not in text:
        return text
    try:
        tokens = list(tokenize.generate_tokens(iter(text.splitlines(keepends=True)).__next__))
    except (tokenize.TokenError, SyntaxError):  # (a method's indented source)
        return text
    return tokenize.untokenize(t for t in tokens if t.type != tokenize.COMMENT)


def tool_markers(item) -> set:
    """The `TOOL_MARKERS` that ``item`` reaches through its function, its fixtures and their helpers;
    ``clang`` also where a parameter is ``"clang"`` (a test run with each compiler); ``compiler``
    with ``clang`` and ``valgrind``."""
    fixtures = (d.func for defs in item._fixtureinfo.name2fixturedefs.values() for d in defs)
    roots = [item.function, *(f for f in fixtures if _in_tests(f))]  # (pytest's own fixtures need no tool)
    text = "\n".join(_source(f) for root in roots for f in _reached(root))
    marks = {name for name, pattern in TOOL_MARKERS.items() if pattern.search(text)}
    if "compiler" in marks and "clang" in getattr(getattr(item, "callspec", None), "params", {}).values():
        marks.add("clang")
    if marks & {"clang", "valgrind"}:  # (clang compiles; valgrind counts a tick driver compiled for it)
        marks.add("compiler")
    return marks


def pytest_itemcollected(item):
    # (tests/test_systools.py's tests call `need` on tools they hide: they need none)
    marks = tool_markers(item) if item.path.name != "test_systools.py" else set()
    for name in sorted(marks):
        item.add_marker(name)
    if item.path.name in FAST_FILES and not marks and item.get_closest_marker("slow") is None:
        item.add_marker("fast")


def _selects_only_fast(config) -> bool:
    """True where ``-m`` can select no test that is not marked fast (`python -m pytest -m fast`)."""
    text = config.getoption("markexpr", "") or ""
    if not text.strip():
        return False
    try:  # (pytest's own parser of -m; without it every file is collected, and -m deselects)
        from _pytest.mark.expression import Expression

        expr = Expression.compile(text)
    except (ImportError, AttributeError, SyntaxError):
        return False
    others = sorted(set(re.findall(r"[\w-]+", text)) - {"and", "or", "not", "fast"})
    return not any(
        expr.evaluate(lambda name, chosen=chosen, **kw: name in chosen)
        for n in range(len(others) + 1)
        for chosen in map(set, itertools.combinations(others, n))
    )


def pytest_ignore_collect(collection_path, config):
    """Under ``-m fast`` the files outside `FAST_FILES` are not even imported (a third of the time)."""
    if (
        collection_path.suffix == ".py"
        and collection_path.name.startswith("test_")
        and collection_path.name not in FAST_FILES
        and _selects_only_fast(config)
    ):
        return True
    return None


def pytest_collection_modifyitems(items):
    """The collected tests, file by file, with the `LONGEST_FIRST` files at the front (a stable sort:
    every file keeps its own order, and the others theirs)."""
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(LONGEST_FIRST)))


@pytest.fixture
def no_figure():
    """The test runs without the figures of `mprc simulate` and `mprc sweep` (`figureless`)."""
    with figureless():
        yield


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
