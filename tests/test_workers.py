"""`mprc.workers.background`: calls in worker processes while this process goes on, the same results as
in this process, a failure raised where the result is asked for, and the workers terminated at once
when the block is left by Ctrl-C."""

import os
import time

import numpy as np
import pytest

from mprc.workers import background


def _run(duration_s):
    """A short run of the default preset's case 2, and the process it ran in."""
    import mprc
    from mprc.units import RPM
    from mprc.sim.scenario import Profile, Scenario

    r = mprc.simulate(
        mprc.preset("corrected"),
        Scenario(
            duration_s=duration_s,
            rotor_speed=Profile.constant(10000 * RPM),
            current_compensation_on_s=0.05,
            speed_compensation_on_s=0.05,
        ),
    )
    return os.getpid(), r["omega_rad_s"]


def _fails(message):
    raise ValueError(message)


def _dies_in_a_worker(parent_pid):
    if os.getpid() != parent_pid:
        os._exit(1)  # as a worker killed or out of memory
    return "ran here"


def _started_then_finishes(folder, sleep_s):
    import tempfile

    own = tempfile.mkdtemp()  # a worker's temporary folder (as the cost counts' builds make)
    (folder / "temporary").write_text(own)
    (folder / "started").write_text(str(os.getpid()))
    time.sleep(sleep_s)
    (folder / "finished").write_text("")


@pytest.mark.parametrize("processes", [0, 2])
def test_a_call_gives_the_same_result_in_a_worker_and_here(processes):
    here, omega = _run(0.1)
    with background(processes, ["mprc.sim.run"]) as submit:
        pending = [submit(_run, 0.1), submit(_run, 0.1)]
        results = [p.result() for p in pending]
    for pid, w in results:
        assert (pid != os.getpid()) == (processes > 0)
        np.testing.assert_array_equal(w, omega)


def test_a_failed_call_raises_where_its_result_is_asked_for():
    with background(2, []) as submit:
        pending = submit(_fails, "the worker's error")
        with pytest.raises(ValueError, match="the worker's error"):
            pending.result()


def test_a_call_whose_worker_dies_runs_here_and_says_so(capsys):
    with background(2, []) as submit:
        assert submit(_dies_in_a_worker, os.getpid()).result() == "ran here"
    assert "mprc: a worker process stopped" in capsys.readouterr().err


def test_ctrl_c_in_the_block_terminates_the_workers_at_once(tmp_path):
    """The call would write ``finished`` after 20 s: leaving the block by KeyboardInterrupt kills its
    worker first (no wait for it), the worker is gone when the block has been left, and so is the
    temporary folder it made (which its own clean-up, killed, could not remove)."""
    with pytest.raises(KeyboardInterrupt):
        with background(2, []) as submit:
            submit(_started_then_finishes, tmp_path, 20.0)
            while not (tmp_path / "started").exists():
                time.sleep(0.02)
            raise KeyboardInterrupt
    pid = int((tmp_path / "started").read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert not (tmp_path / "finished").exists()
    own = (tmp_path / "temporary").read_text()
    assert own and not os.path.exists(own)


def test_reproduce_refuses_no_workers_in_one_line_before_any_work(tmp_path, capsys):
    from mprc.cli import main

    assert main(["reproduce", "--workers", "0", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mprc reproduce: error: --workers = 0 is invalid: expected an integer >= 1"]
    assert not (tmp_path / "out").exists()
