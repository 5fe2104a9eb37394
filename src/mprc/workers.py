"""Worker processes on this machine's cores: how many there are, and calls run in the background while
this process goes on (`mprc reproduce`'s floor checks, `mprc compare`'s robustness study and
instruction counts). The sweeps' pool, which retries the chunks of a killed worker, is
`mprc.studies.sweeps.execute`."""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator

__all__ = ["default_workers", "workers_count", "quiet_worker", "forkserver", "background", "Pending"]


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def workers_count(workers: int | None) -> int:
    """``workers`` processes as a command's ``--workers`` takes them (None: `default_workers`);
    InputError (exit code 2) for anything but an integer >= 1."""
    from mprc.errors import InputError

    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers = {workers!r} is invalid: expected an integer >= 1")
    return workers


def quiet_worker() -> None:
    """A worker's initializer: Ctrl-C, which the terminal sends to every process of the command, is
    left to the parent, which decides what stops."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start_worker(folder: str) -> None:
    """`background`'s initializer: `quiet_worker`, and the worker's temporary files in ``folder``, which
    the parent removes whatever happens (a terminated worker cleans up nothing of its own)."""
    quiet_worker()
    tempfile.tempdir = folder
    os.environ["TMPDIR"] = folder  # and its compilers' and valgrind's


def forkserver(preload: list[str]):
    """The ``forkserver`` start method (a fork of a clean server process, not of this one with its
    threads and open figures), the modules ``preload`` imported once in the server."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(preload)
    return context


class Pending:
    """A call's result, computed in a worker or, without workers, in this process when it is asked for."""

    def __init__(self, get: Callable[[], object]):
        self._get = get

    def result(self):
        return self._get()


def _in_worker(future, fn, args) -> Callable[[], object]:
    """The result of ``future``; where the workers could not run it (they died: killed, or unable to
    start, as under a script read from standard input), ``fn(*args)`` run here, said in one line."""
    from concurrent.futures.process import BrokenProcessPool

    def get():
        try:
            return future.result()
        except BrokenProcessPool as exc:
            print(
                f"mprc: a worker process stopped ({exc}): running {fn.__name__} in this process",
                file=sys.stderr,
            )
            return fn(*args)

    return get


def _terminate(pool) -> None:
    """Stop ``pool``'s workers now, the running calls with them."""
    if hasattr(pool, "terminate_workers"):  # Python 3.14
        pool.terminate_workers()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def background(processes: int, preload: list[str]) -> Iterator[Callable[..., Pending]]:
    """``submit(fn, *args)`` -> `Pending`: with ``processes`` >= 1 each call starts at once in a pool
    of that many worker processes (``fn`` and its arguments picklable, ``fn`` importable from the
    modules ``preload``); with 0, or when the main script is not a file (read from standard input),
    it runs in this process when its result is asked for. A failed call raises
    in `Pending.result`; a call that its worker could not finish runs there again, in this process.
    Leaving the block by an exception (Ctrl-C included) terminates the workers at once; leaving it
    normally waits for them. The workers' temporary files go to one folder, removed either way."""
    main = getattr(sys.modules.get("__main__"), "__file__", None)
    if processes < 1 or (
        main is not None and not os.path.exists(main)
    ):  # a worker starts by importing __main__ from its file
        yield lambda fn, *args: Pending(lambda: fn(*args))
        return
    from concurrent.futures import ProcessPoolExecutor

    folder = tempfile.mkdtemp(prefix="mprc-workers-")
    pool = ProcessPoolExecutor(
        max_workers=processes, mp_context=forkserver(preload), initializer=_start_worker, initargs=(folder,)
    )
    try:
        yield lambda fn, *args: Pending(_in_worker(pool.submit(fn, *args), fn, args))
    except BaseException:
        _terminate(pool)
        raise
    finally:
        pool.shutdown(wait=True)
        shutil.rmtree(folder, ignore_errors=True)
