"""Outputs that scale and never mix runs: streamed CSV/NPZ/Parquet, default recording, staging, Ctrl-C."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

import mprc
from mprc.sim.recording import recorded_channels
from mprc.cli import main
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from figureless import figureless

NAMES = list(recorded_channels(False))  # a run without an excitation: every channel but that one


def _read(path):
    if path.suffix == ".csv":
        with path.open() as fh:
            rows = list(csv.reader(fh))
        assert rows[0] == NAMES
        return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(NAMES)}
    if path.suffix == ".npz":
        with np.load(path) as z:
            assert json.loads(str(z["metadata"]))["ticks_run"] > 0
            return {name: z[name] for name in NAMES}
    table, meta = pq.read_table(path), pq.read_metadata(path).metadata  # the file's key-value metadata
    assert json.loads(meta[b"units"])["omega_rad_s"] == "rad/s"
    assert json.loads(meta[b"metadata"])["ticks_run"] > 0
    return {name: table.column(name).to_numpy() for name in NAMES}


def test_a_long_parquet_file_keeps_its_metadata(tmp_path, no_figure):
    """The writer opens at the first batch (65536 rows); the run's metadata comes at its end."""
    assert main(["simulate", "--duration", "3.5", "--format", "parquet", "--out", str(tmp_path)]) == 0
    assert _read(tmp_path / "timeseries.parquet")["t_s"].size == 70000


@pytest.mark.parametrize("fmt", ["csv", "npz", "parquet"])
def test_streamed_file_equals_the_run_to_the_bit(tmp_path, fmt, no_figure):
    """The CLI streams the run window by window; the file holds exactly what mprc.simulate records."""
    assert (
        main(
            [
                "simulate",
                "--controller",
                "mprc",
                "--on",
                "0.05",
                "--rotor-rpm",
                "10000",
                "--duration",
                "0.13",
                "--record-every",
                "3",
                "--format",
                fmt,
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    got = _read(tmp_path / f"timeseries.{fmt}")
    ref = mprc.simulate(
        "corrected",
        Scenario(
            duration_s=0.13,
            rotor_speed=Profile.constant(10000 * RPM),
            speed_compensation_on_s=0.05,
            current_compensation_on_s=0.05,
            record_every=3,
        ),
    )
    for name in NAMES:
        np.testing.assert_array_equal(got[name], ref[name], err_msg=name)
    assert getattr(ref, f"to_{fmt}")(tmp_path / f"api.{fmt}").exists()
    np.testing.assert_array_equal(_read(tmp_path / f"api.{fmt}")["omega_rad_s"], ref["omega_rad_s"])


def test_default_recording_and_a_summary_that_ignores_it(tmp_path, no_figure):
    base = ["simulate", "--rotor-rpm", "6000", "--duration", "5.5", "--json"]
    s20 = _summary(tmp_path / "a", base)
    s1 = _summary(tmp_path / "b", base + ["--record-every", "1"])
    assert s20["record_every"] == 20 and s1["record_every"] == 1  # beyond 5 s: the speed-loop rate
    assert (
        _rows(tmp_path / "a" / "timeseries.csv") == 5500
        and _rows(tmp_path / "b" / "timeseries.csv") == 110000
    )
    for key in ("speed_harmonics", "id_harmonics", "verdict_message", "speed_range_rad_s", "speed_orders"):
        assert s20[key] == s1[key], key
    assert _summary(tmp_path / "c", ["simulate", "--duration", "0.2", "--json"])["record_every"] == 1


def _summary(out, argv):
    assert main(argv + ["--out", str(out)]) == 0
    return json.loads((out / "summary.json").read_text())


def _rows(path):
    with path.open() as fh:
        return sum(1 for _ in fh) - 1


def test_a_new_run_replaces_the_old_runs_files(tmp_path):
    with figureless():  # (the old run's figure, if any, would be replaced all the same)
        assert main(["simulate", "--duration", "0.1", "--format", "npz", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "timeseries.npz").exists()
    (tmp_path / "mine.txt").write_text("a user's file")
    assert main(["simulate", "--duration", "0.1", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "mine.txt",
        "speed_currents.png",
        "summary.json",
        "timeseries.csv",
    ]


def _never_called(*args, **kwargs):
    raise AssertionError("the work started before the input was checked")


def test_an_output_path_that_cannot_be_written_stops_before_simulating(tmp_path, capsys, monkeypatch):
    import mprc.sim.kernel

    (tmp_path / "file").write_text("")
    monkeypatch.setattr(mprc.sim.kernel, "run_kernel", _never_called)
    assert main(["simulate", "--duration", "50", "--out", str(tmp_path / "file" / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert "Not a directory" in err and "\n" not in err


def _has_rows(out) -> bool:
    """The NPZ writer in ``out``'s staging folder has written its first batch of rows."""
    return any(p.stat().st_size > 0 for p in out.glob(".mprc-staging-*/.timeseries.npz.*/*.raw"))


def test_ctrl_c_keeps_what_ran_as_complete_files(tmp_path):
    """A real SIGINT to `mprc simulate`: one line, exit 130, a valid time series with completed false.
    The signal goes once the time-series file has its first rows (the NPZ writer writes its
    columns at its first batch of 65536 rows, 3.3 s of the run): the command's Ctrl-C handler is
    in place (the staging folder is made inside it) and the run, 2000 s (about 15 s of CPU), is
    still running. (NPZ: its writer needs no pandas, whose import pyarrow's CSV one costs.)"""
    out = tmp_path / "run"
    out.mkdir()
    (out / "timeseries.csv").write_text("an old run's")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "mprc.cli",
            "simulate",
            "--duration",
            "2000",
            "--record-every",
            "1",
            "--format",
            "npz",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 300  # against a hang only
    while not _has_rows(out):
        assert time.monotonic() < deadline and proc.poll() is None, "the run wrote no rows"
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    (line,) = stderr.strip().splitlines()
    assert line.startswith("mprc simulate: interrupted at t = ") and "Traceback" not in stderr
    assert sorted(p.name for p in out.iterdir()) == ["speed_currents.png", "summary.json", "timeseries.npz"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False and summary["interrupted"] is True
    series = _read(out / "timeseries.npz")
    assert 0 < series["t_s"][-1] < 2000 and np.all(np.isfinite(series["omega_rad_s"]))
    assert os.path.getsize(out / "speed_currents.png") > 1000


def test_staging_leaves_the_folder_as_it_was_when_the_work_fails(tmp_path):
    """design, reproduce and export-c stage their files: a failure part-way changes nothing."""
    from mprc.outputs import Staging

    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old")
    with pytest.raises(RuntimeError), Staging(out, ["summary.json", "fig.png"]) as stage:
        (stage.path / "summary.json").write_text("new")
        raise RuntimeError("the work failed")
    assert [p.name for p in out.iterdir()] == ["summary.json"] and (out / "summary.json").read_text() == "old"
    with pytest.raises(RuntimeError), Staging(tmp_path / "new" / "deeper"):
        raise RuntimeError
    assert not (tmp_path / "new" / "deeper").exists()
    with Staging(out, ["summary.json", "fig.png"]) as stage:
        (stage.path / "fig.png").write_text("new figure")
        stage.commit()
    assert [p.name for p in out.iterdir()] == ["fig.png"]  # the old run's summary went with it


def test_the_command_line_starts_without_the_analysis_stack():
    """Every `mprc` call parses all subcommands; none may import python-control (2 s) to do so."""
    code = (
        "import sys, mprc.cli; mprc.cli.build_parser(); "
        "print(sorted(m for m in ('control', 'scipy.signal', 'mprc.analysis') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_ctrl_c_while_the_files_are_written_still_finishes_them(tmp_path, monkeypatch, capsys):
    """SIGINT after the simulation, in the figure: the files are finished all the same, exit 130."""
    import mprc.sim.result

    plot = mprc.sim.result.Result.plot

    def interrupted_plot(self, *args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        return plot(self, *args, **kwargs)

    monkeypatch.setattr(mprc.sim.result.Result, "plot", interrupted_plot)
    assert main(["simulate", "--duration", "0.3", "--out", str(tmp_path)]) == 130
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "the whole run (Ctrl-C came as its files were written)" in line and "completed: true" in line
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["completed"] is True and summary["verdict"] == "settled"
    assert _rows(tmp_path / "timeseries.csv") == 6000


def test_cli_usage_errors_are_one_line_and_a_closed_pipe_is_not_an_error(tmp_path, capsys):
    for argv in (["simulate", "--duration", "abc"], ["simulate", "--format", "xls"], ["export-c"]):
        with pytest.raises(SystemExit) as exit_:
            main(argv)
        err = capsys.readouterr().err.strip()
        assert exit_.value.code == 2 and "\n" not in err and err.startswith("mprc ") and "--help" in err
    (tmp_path / "file").write_text("")
    for argv, words in (
        (["simulate", "--out", str(tmp_path / "file")], "is a file: expected a folder"),
        (["simulate", "--controller", "mprc", "--on", "5", "--duration", "1"], "within the run"),
        (["simulate", "--duration", "0"], "expected a finite number > 0"),
    ):
        assert main(argv) == 2
        assert words in capsys.readouterr().err
    proc = subprocess.Popen(
        [sys.executable, "-m", "mprc.cli", "params"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stdout.readline()
    proc.stdout.close()  # as `mprc params | head -1` does
    assert proc.wait(timeout=60) == 0 and proc.stderr.read() == ""


def test_saved_files_get_the_usual_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        assert main(["params", "--save", str(tmp_path / "p.toml")]) == 0
    finally:
        os.umask(old)
    assert (tmp_path / "p.toml").stat().st_mode & 0o777 == 0o644


def test_saved_schedules_are_not_replaced_without_force(tmp_path, capsys, monkeypatch):
    import mprc.analysis.design

    (tmp_path / "s.toml").write_text("mine")
    monkeypatch.setattr(mprc.analysis.design, "design", _never_called)  # refused before the design's work
    assert main(["design", "--save-schedules", str(tmp_path / "s.toml"), "--out", str(tmp_path / "d")]) == 2
    assert "exists: expected a new file (--force replaces it)" in capsys.readouterr().err
    assert (tmp_path / "s.toml").read_text() == "mine" and not (tmp_path / "d").exists()


def test_ctrl_c_in_a_script_raises_as_usual():
    """Outside a command, mprc.simulate does not swallow Ctrl-C: a script or a sweep stops."""
    import threading

    # A script's handler raises KeyboardInterrupt, as Python's own does, but only where mprc's code
    # runs: a single press at a fixed time can land while Python runs a weakref callback during
    # set-up, which swallows the exception (seen once in CI). Ctrl-C is pressed every 0.2 s until
    # the run has stopped; presses that land elsewhere (in pytest, after the raise) do nothing.
    package = os.path.dirname(mprc.__file__)

    def script_handler(signum, frame):
        if frame is not None and frame.f_code.co_filename.startswith(package):
            raise KeyboardInterrupt

    stopped = threading.Event()

    def press():
        while not stopped.wait(0.2):
            os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGINT, script_handler)
    presser = threading.Thread(target=press, daemon=True)
    presser.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            mprc.simulate("corrected", Scenario(duration_s=600.0, record_every=1000))
    finally:
        stopped.set()
        presser.join()
        signal.signal(signal.SIGINT, previous)


def test_results_as_dataframes_and_datasets(monkeypatch):
    r = mprc.simulate("corrected", Scenario(duration_s=0.05, record_every=10))
    frame = r.to_pandas()
    assert frame.index.name == "t_s" and list(frame.columns) == NAMES[1:]
    np.testing.assert_array_equal(frame["omega_rad_s"].to_numpy(), r["omega_rad_s"])
    assert frame.attrs["units"]["omega_rad_s"] == "rad/s" and frame.attrs["metadata"]["ticks_run"] == 1000
    ds = r.to_xarray()
    assert ds["i_q_A"].attrs["units"] == "A" and ds["t_s"].attrs["units"] == "s"
    np.testing.assert_array_equal(ds["i_q_A"].values, r["i_q_A"])
    assert json.loads(ds.attrs["metadata"])["precision"] == "double"
    import builtins

    real_import = builtins.__import__

    def no_xarray(name, *args, **kwargs):
        if name == "xarray":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_xarray)
    monkeypatch.delitem(sys.modules, "xarray", raising=False)
    with pytest.raises(
        mprc.InputError, match=r"^xarray is not installed: pip install 'mprc\[notebook\]' brings it$"
    ):
        r.to_xarray()


@pytest.mark.parametrize("stop_s", [1.0, 2.5])
def test_the_summary_of_an_interrupted_run_holds_what_ran(stop_s, tmp_path, monkeypatch, capsys, no_figure):
    """A real SIGINT as the run reaches ``stop_s`` of 4 s (its steady window 2-4 s): the summary gives the
    time the run reached, the part of the window that ran (none before it) and the verdict over that
    part (none before it)."""
    from mprc.sim.recording import SeriesWriter

    write = SeriesWriter.__call__

    def interrupting(self, first_tick, block):
        if first_tick * 5e-5 >= stop_s and not getattr(self, "sent", False):
            self.sent = True
            os.kill(os.getpid(), signal.SIGINT)
        return write(self, first_tick, block)

    monkeypatch.setattr(SeriesWriter, "__call__", interrupting)
    assert main(["simulate", "--duration", "4", "--out", str(tmp_path)]) == 130
    summary = json.loads((tmp_path / "summary.json").read_text())
    last_t = _read(tmp_path / "timeseries.csv")["t_s"][-1]
    assert stop_s < summary["stopped_at_s"] < 4.0 and summary["stopped_at_s"] == pytest.approx(last_t + 5e-5)
    assert f"interrupted at t = {summary['stopped_at_s']:.4g} s" in capsys.readouterr().err
    if stop_s < 2.0:
        assert (
            summary["window_s"] is None
            and summary["verdict"] is None
            and summary["saturated_fraction"] is None
        )
        assert summary["verdict_message"] == (
            f"interrupted at t = {summary['stopped_at_s'] - 5e-5:.4g} s, before "
            f"the steady window from 2 s: no verdict"
        )
    else:
        assert summary["window_s"] == [2.0, last_t] and summary["verdict"] == "settled"
        assert f"over t = 2-{last_t:.4g} s" in summary["verdict_message"]
