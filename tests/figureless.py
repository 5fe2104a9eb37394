"""`mprc simulate` and `mprc sweep` without their figures, for the tests that check their numbers
and their other files.

`Result.plot` takes about 85 % of the CPU of a short `mprc simulate` (0.4 s of 0.5 s for a
0.4 s run: matplotlib's layout and PNG), a sweep's three figures 0.36 s of its outputs' 0.45 s.
These tests compare summaries, exit codes, tables and time series; the figures keep their own
checks (tests/test_outputs.py: the Ctrl-C run's and a new run's files; tests/test_config.py: the
files a run writes; tests/test_simulate.py: `Result.plot`; tests/test_sweep.py: the report's
three figures).
"""

import contextlib
from unittest import mock


@contextlib.contextmanager
def figureless():
    """Within the block `Result.plot` draws nothing and a sweep draws no figure (its report has
    its tables only)."""
    from mprc.sim.result import Result
    from mprc.studies.sweeps import report

    with (
        mock.patch.object(Result, "plot", lambda self, path, *args, **kwargs: None),
        mock.patch.object(report, "figures", lambda *args, **kwargs: {}),
    ):
        yield
