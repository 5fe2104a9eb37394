"""Ctrl-C at a safe point: SIGINT sets a flag that long work reads between its steps."""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["deferred_interrupt", "active_interrupt_flag"]


class _Flag:
    """True once SIGINT has arrived."""

    def __init__(self):
        self.set = False

    def __bool__(self) -> bool:
        return self.set


_active: list[_Flag] = []


@contextlib.contextmanager
def deferred_interrupt():
    """Within the block, Ctrl-C (SIGINT) sets the yielded flag instead of raising wherever the
    work is (half-way through writing a file, say); the work reads the flag at its safe points.
    A second Ctrl-C raises KeyboardInterrupt at once.
    Nested blocks share the outermost flag, so a command can keep finishing its files after the
    simulation inside it has stopped. In a thread other than the main one, where Python delivers
    no signals, nothing changes. The previous handler comes back afterwards."""
    if _active:
        yield _active[0]
        return
    flag = _Flag()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        if flag.set:  # a second Ctrl-C: stop now, whatever is being finished
            raise KeyboardInterrupt
        flag.set = True

    previous = signal.signal(signal.SIGINT, handler)
    _active.append(flag)
    try:
        yield flag
    finally:
        _active.pop()
        signal.signal(signal.SIGINT, previous)


def active_interrupt_flag() -> _Flag | None:
    """The flag of the `deferred_interrupt` block being run, or None outside one (where Ctrl-C
    raises KeyboardInterrupt as usual)."""
    return _active[0] if _active else None
