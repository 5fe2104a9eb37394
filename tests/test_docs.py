"""The documentation site: `mkdocs build --strict` builds it (a broken link, page, anchor or reference
fails), its generated references name every command, option and configuration field, every results page
carries the stamp of the run that wrote it, and the docs' own shell and Python blocks run as written."""

import html
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from systools import need

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RESULTS = ("reproduction", "comparison", "robustness", "cost")
#: a block whose first line starts so is not run (it says why)
ILLUSTRATIVE = "# illustrative"
#: the walk-through's step that needs the arm toolchain and QEMU (run by its own test, marked arm)
TARGET_STEP = "mprc target-check"
ENV = {
    **os.environ,
    "NO_MKDOCS_2_WARNING": "1",
    "DISABLE_MKDOCS_2_WARNING": "true",
    "PATH": os.pathsep.join((str(Path(sys.executable).parent), os.environ.get("PATH", ""))),
}


def blocks(path: Path, language: str) -> list[str]:
    """The fenced blocks of ``language`` in ``path`` (a title or other attributes after it allowed)."""
    return re.findall(rf"^```{language}(?:[ \t][^\n]*)?\n(.*?)^```", path.read_text(), flags=re.S | re.M)


def runnable(code: str) -> bool:
    return not code.lstrip().startswith(ILLUSTRATIVE)


def pages() -> list[Path]:
    """The site's own pages (the results pages are written by docs/make_results.py, and have no code to run)."""
    return [p for p in sorted(DOCS.rglob("*.md")) if "results" not in p.relative_to(DOCS).parts]


def build(site: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "--site-dir",
            str(site),
            "--config-file",
            str(ROOT / "mkdocs.yml"),
        ],
        cwd=ROOT,
        env=ENV,
        capture_output=True,
        text=True,
    )


def text_of(page: Path) -> str:
    """A built page's text, tags removed and entities decoded."""
    return html.unescape(re.sub(r"<[^>]+>", "", page.read_text()))


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    r = build(site)
    assert r.returncode == 0, r.stdout + r.stderr
    return site


@pytest.mark.slow
def test_the_site_builds_strict_with_every_page(site):
    for page in (
        "index",
        "reference/cli/index",
        "reference/config/index",
        "reference/c/servo/index",
        "reference/api/mprc.sim.run/index",
        "examples/01_ripple_pi_against_mprc/index",
        "model/index",
        "loop-structure/index",
        "development/index",
    ):
        assert (site / f"{page}.html").exists(), page
    for result in RESULTS:
        assert (site / "results" / result / "index.html").exists(), result


@pytest.mark.slow
def test_the_cli_reference_has_every_command_and_option(site):
    """Each command has its section, and each of its options a row of that section's tables (not only
    a mention in the usage line)."""
    import argparse

    from mprc.cli import build_parser

    page = (site / "reference" / "cli" / "index.html").read_text()
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    sections = dict(re.findall(r'<h2 id="mprc-([\w-]+)">(.*?)(?=<h2 |\Z)', page, flags=re.S))
    assert list(sections) == list(sub.choices)
    missing = []
    for name, parser in sub.choices.items():
        first_cells = " ".join(re.findall(r"<tr>\s*<td>(.*?)</td>", sections[name], flags=re.S))
        listed = set(re.findall(r"<code>(-[^\s<]+)", first_cells))
        missing += [f"{name} {o}" for a in parser._actions for o in a.option_strings if o not in listed]
    assert not missing


@pytest.mark.slow
def test_the_configuration_reference_has_every_field_and_column(site):
    from mprc.config import SCHEMA

    text = text_of(site / "reference" / "config" / "index.html")
    names = [f.name for f in SCHEMA] + [f"{f.name}.{c.name}" for f in SCHEMA for c in f.columns]
    missing = [n for n in names if n.split(".")[-1] not in text or n.split(".")[0] not in text]
    missing += [f.name for f in SCHEMA if f.kind != "table" and f.name not in text]
    assert not missing


@pytest.mark.slow
def test_the_c_reference_has_every_header_and_function(site):
    for header in sorted((ROOT / "core" / "control" / "include" / "mprc").glob("*.h")):
        text = text_of(site / "reference" / "c" / header.stem / "index.html")
        declared = re.findall(r"^\s*(?:static inline )?[\w ]+?\**\b(mprc_\w+)\s*\(", header.read_text(), re.M)
        assert not [name for name in declared if name not in text], header.name


def test_a_broken_link_fails_the_build(tmp_path):
    """The perturbation the strict build is for: a link to a page that does not exist, on a two-page
    site built with the site's own strictness (its ``strict`` and ``validation`` settings)."""
    import yaml

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    tiny = {"site_name": "tiny", "strict": config["strict"], "validation": config["validation"]}
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(tiny))
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text("# Home\n\nSee [the other page](other.md).\n")
    (tmp_path / "docs" / "other.md").write_text("# Other\n\nSee [the missing page](no-such-page.md).\n")
    command = [sys.executable, "-m", "mkdocs", "build", "--site-dir", str(tmp_path / "site")]
    r = subprocess.run(command, cwd=tmp_path, env=ENV, capture_output=True, text=True)
    assert r.returncode != 0 and "no-such-page.md" in r.stdout + r.stderr
    (tmp_path / "docs" / "other.md").write_text("# Other\n\nSee [the home page](index.md).\n")
    r = subprocess.run(command, cwd=tmp_path, env=ENV, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("result", RESULTS)
def test_each_results_page_carries_the_stamp_of_its_run(result):
    sys.path.insert(0, str(DOCS))
    from make_results import STAMP_PREFIX

    text = (DOCS / "results" / f"{result}.md").read_text()
    stamp = re.search(
        rf"{re.escape(STAMP_PREFIX)} at commit [0-9a-f]{{7,40}}( \+ changes)?, \d{{4}}-\d\d-\d\d \d\d:\d\d UTC, on .+ CPUs\.",
        text,
    )
    assert stamp, f"docs/results/{result}.md has no stamp: run python docs/make_results.py {result}"
    for figure in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (DOCS / "results" / figure).exists(), figure


def test_each_example_has_recorded_outputs():
    for example in sorted((ROOT / "examples").glob("*.py")):
        assert (DOCS / "examples" / "outputs" / f"{example.stem}.json").exists(), example.name


PYTHON = [(p, code) for p in pages() for code in blocks(p, "python") if runnable(code)]


@pytest.mark.slow
@pytest.mark.parametrize("page, code", PYTHON, ids=[f"{p.stem}-{i}" for i, (p, _) in enumerate(PYTHON)])
def test_docs_python_block_runs(page, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(page), "exec"), {})  # noqa: S102 - the page's own example


def mprc_commands(code: str) -> list[list[str]] | None:
    """The argument lists of a block whose every command is a plain ``mprc ...`` line (continuations
    joined, comments dropped; no pipe, redirection, variable or command list), else None."""
    lines = [line for line in code.replace("\\\n", " ").splitlines() if shlex.split(line, comments=True)]
    commands = [shlex.split(line, comments=True) for line in lines]
    plain = all(
        c[0] == "mprc" and not re.search(r"[|&;<>$`]", line.split("#")[0]) for c, line in zip(commands, lines)
    )
    return [c[1:] for c in commands] if commands and plain else None


def run_block(code: str, cwd: Path) -> None:
    """Run a block as written: a block of plain ``mprc`` commands through `mprc.cli.main` in this
    process, in ``cwd`` (the same entry point and arguments as the console script, without a Python
    start and its imports per command), any other block with bash."""
    commands = mprc_commands(code)
    if commands is not None:
        from mprc.cli import main

        here = os.getcwd()
        os.chdir(cwd)
        try:
            for argv in commands:
                assert main(argv) == 0, f"mprc {' '.join(argv)}"
        finally:
            os.chdir(here)
        return
    r = subprocess.run(["bash", "-e", "-c", code], cwd=cwd, env=ENV, capture_output=True, text=True)
    assert r.returncode == 0, f"{code}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"


SHELL = [
    (p, code) for p in pages() if p.name != "walkthrough.md" for code in blocks(p, "sh") if runnable(code)
]


@pytest.mark.slow
@pytest.mark.parametrize("page, code", SHELL, ids=[f"{p.stem}-{i}" for i, (p, _) in enumerate(SHELL)])
def test_docs_shell_block_runs(page, code, tmp_path):
    run_block(code, tmp_path)


WALKTHROUGH = DOCS / "guide" / "walkthrough.md"


@pytest.fixture(scope="module")
def walked(tmp_path_factory):
    """The walk-through's files written (its titled toml blocks) and its commands run in order, in one
    folder, but for the target step."""
    folder = tmp_path_factory.mktemp("walkthrough")
    text = WALKTHROUGH.read_text()
    for name, body in re.findall(r'^```toml title="([^"]+)"\n(.*?)^```', text, flags=re.S | re.M):
        (folder / name).write_text(body)
    for code in blocks(WALKTHROUGH, "sh"):
        if runnable(code) and TARGET_STEP not in code:
            run_block(code, folder)
    return folder


@pytest.mark.slow
def test_the_walkthrough_runs_as_written(walked):
    for made in (
        "my-schedules.toml",
        "run/summary.json",
        "robust/results.parquet",
        "compare/comparison.md",
        "firmware/mprc_design.h",
        "ctrl.fmu",
    ):
        assert (walked / made).exists(), made


@pytest.mark.slow
def test_the_walkthroughs_target_step_runs(walked):
    need("arm-none-eabi-gcc", "gcc-arm-none-eabi", "libnewlib-arm-none-eabi")
    need("qemu-system-arm")
    (code,) = [c for c in blocks(WALKTHROUGH, "sh") if TARGET_STEP in c]
    run_block(code, walked)


def test_no_page_cites_a_file_outside_the_repository():
    assert not [p.name for p in DOCS.rglob("*.md") if "DOMAIN.md" in p.read_text()]
