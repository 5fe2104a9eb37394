"""A gate in front of a sweep's chunks, so that the tests that kill a worker mid-sweep (a process
pool's, a Dask cluster's) kill one that holds a chunk, whatever the load of the machine: no
sleep, no race.

`install(folder, chunks_from)` wraps `mprc.studies.sweeps.execute.run_chunk` in the calling process:
a chunk numbered ``chunks_from`` or above first writes ``folder/waiting-CHUNK-PID``, then waits
until ``folder/open`` exists (`open_gate`: the test opens it after killing a waiting worker),
and runs as usual after that.

A process started with `gated_env` installs the gate at start-up (a ``sitecustomize`` on its
PYTHONPATH), and so do the processes it starts (a process pool's fork server, and so its
workers); Dask workers get it by ``client.run(install, ...)``.
"""

from __future__ import annotations

import functools
import os
import time
from pathlib import Path

#: the longest anything here waits before it fails the test instead of hanging it [s]; a bound
#: against a hang only: nothing is decided by the time a step takes
TIMEOUT_S = 300.0


def install(folder: str, chunks_from: int) -> None:
    """Gate every chunk numbered ``chunks_from`` or above in this process. The wrapper keeps
    `run_chunk`'s module and name, so the pool and Dask still send it by reference."""
    from mprc.studies.sweeps import execute

    real = getattr(execute.run_chunk, "__wrapped__", execute.run_chunk)
    folder = Path(folder)

    @functools.wraps(real)
    def gated(task):
        if task.chunk >= chunks_from:
            (folder / f"waiting-{task.chunk}-{os.getpid()}").touch()
            wait_for((folder / "open").exists, f"the gate in {folder} to open")
        return real(task)

    execute.run_chunk = gated


def uninstall() -> None:
    from mprc.studies.sweeps import execute

    execute.run_chunk = getattr(execute.run_chunk, "__wrapped__", execute.run_chunk)


def open_gate(folder: Path) -> None:
    (folder / "open").touch()


def waiting(folder: Path) -> list[tuple[int, int]]:
    """``(chunk, pid)`` of the chunks that reached the gate in ``folder``."""
    return sorted(tuple(int(x) for x in p.name.split("-")[1:]) for p in folder.glob("waiting-*"))


def wait_for(condition, what: str):
    """Poll ``condition()`` until it is true, and return its value; fail naming ``what`` after
    `TIMEOUT_S`."""
    deadline = time.monotonic() + TIMEOUT_S
    while not (value := condition()):
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.005)
    return value


def gated_env(folder: Path, chunks_from: int) -> dict:
    """The environment of a process whose chunks from ``chunks_from`` wait at the gate in
    ``folder`` (created, with the ``sitecustomize`` that installs it)."""
    site = folder / "site"
    site.mkdir(parents=True, exist_ok=True)
    (site / "sitecustomize.py").write_text(
        "import os\n"
        "if os.environ.get('MPRC_TEST_GATE'):\n"
        "    import sweep_gate\n"
        "    sweep_gate.install(os.environ['MPRC_TEST_GATE'], int(os.environ['MPRC_TEST_GATE_FROM']))\n"
    )
    tests = str(Path(__file__).resolve().parent)
    path = os.pathsep.join(p for p in (str(site), tests, os.environ.get("PYTHONPATH", "")) if p)
    return {
        **os.environ,
        "PYTHONPATH": path,
        "MPRC_TEST_GATE": str(folder),
        "MPRC_TEST_GATE_FROM": str(chunks_from),
    }
