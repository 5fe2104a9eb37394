"""Tests of mprc.logs: each format's reader round-trips a run with known ripple (the fitted
amplitudes and phases), the time base (epoch, jitter, gaps), the units, and each bad input's
one InputError."""

from __future__ import annotations

import datetime as dt
import math
import re
import sys

import numpy as np
import pytest

import log_files
from mprc.errors import InputError
from mprc.harmonics import fit_harmonics
from mprc.logs import FORMATS, detect_format, log_channels, read_log
from mprc.logs.units import UNITS, to_si, unit_from_name

REV_S = {"servo_stats.velocity": "rev/s"}

#: format -> (writer, file name, read_log keywords, speed channel, current channel, the first
#: sample's time in the run [s] from the log's start (None: 0))
CASES = {
    "csv": (log_files.epoch_csv, "epoch.csv", {}, "speed", "current", True),
    "tview-csv": (
        log_files.tview_csv,
        "tview.csv",
        {"units": REV_S},
        "servo_stats.velocity",
        "servo_stats.q_A",
        True,
    ),
    "tview-jsonl": (
        log_files.tview_jsonl,
        "tview.jsonl",
        {"units": REV_S},
        "servo_stats.velocity",
        "servo_stats.q_A",
        True,
    ),
    "odrive-dump": (
        log_files.odrive_dump,
        "dump.txt",
        {"rate_hz": 2000.0, "units": {"value": "rad/s"}},
        "value",
        None,
        False,
    ),
    "mf4": (log_files.mf4, "run.mf4", {}, "speed", "current", False),
    "npz": (log_files.mprc_series, "run.npz", {}, "omega_rad_s", "i_q_A", False),
    "parquet": (log_files.mprc_series, "run.parquet", {}, "omega_rad_s", "i_q_A", False),
}


def offset_s(log, epoch: bool) -> float:
    """The run's time [s] of the log's first sample: from its start for the epoch-timed writers."""
    if not epoch:
        return 0.0
    start = dt.datetime.fromisoformat(log.start.replace("Z", "+00:00"))
    return start.timestamp() - log_files.EPOCH_S


def assert_ripple(t_s, x, ripple, t0_s):
    """The fitted amplitudes within 1 % and the phases within 1 degree of the written ``ripple``."""
    fit = fit_harmonics(t_s, x, [w for w, _, _ in ripple])
    for h, (w, a, p) in zip(fit, ripple):
        assert h.amplitude == pytest.approx(a, rel=0.01)
        error = (h.phase_rad - (p + w * t0_s) + math.pi) % (2 * math.pi) - math.pi
        assert abs(math.degrees(error)) < 1.0


@pytest.mark.parametrize("fmt", list(CASES))
def test_every_reader_round_trips_the_ripple(tmp_path, fmt):
    pytest.importorskip("asammdf") if fmt == "mf4" else None
    writer, name, options, speed, current, epoch = CASES[fmt]
    path = writer(tmp_path / name)
    assert detect_format(path) == fmt
    asked = [speed] + ([current] if current else [])
    assert set(asked) <= set(log_channels(path))
    log = read_log(path, asked, **options)
    assert (log.format, list(log.channels)) == (fmt, asked)
    assert log.t_s[0] == 0 and (np.diff(log.t_s) > 0).all()
    assert all(values.dtype == np.float64 and values.size == log.t_s.size for values in log.channels.values())
    assert log.units[speed] == "rad_s"
    t0 = offset_s(log, epoch)
    assert_ripple(log.t_s, log.channels[speed], log_files.SPEED_RIPPLE, t0)
    assert np.mean(log.channels[speed]) == pytest.approx(log_files.SPEED_MEAN_RAD_S, rel=1e-3)
    if current:
        assert log.units[current] == "A"
        assert_ripple(log.t_s, log.channels[current], log_files.CURRENT_RIPPLE, t0)
    assert (log.metadata is not None) == (fmt in ("npz", "parquet"))
    assert log.notes[0].startswith("time base: ")


def test_epoch_time_jitter_and_gap_are_kept_and_reported(tmp_path):
    log = read_log(log_files.epoch_csv(tmp_path / "epoch.csv"))
    assert log.start == "2023-11-14T22:13:20Z"
    base, gap, *conversions = log.notes
    assert "epoch times from 2023-11-14T22:13:20Z" in base and "jitter 1.01 %" in base
    assert gap.startswith("1 gap (dt > 1.5 x the median 0.0004999")
    longest, first = map(float, re.search(r"the longest (\S+) s, the first at t = (\S+) s", gap).groups())
    assert longest == pytest.approx(21 / 2000, rel=0.01) and first == pytest.approx(
        0.4, abs=1e-3
    )  # 20 missing
    assert conversions == [
        "speed: rpm converted to rad_s (x 0.104719755)",
        "current: mA converted to A (x 0.001)",
    ]
    written = log_files.irregular_times()
    assert log.t_s == pytest.approx(written - written[0], abs=1e-6)  # not resampled


def test_mf4_channels_at_another_rate_are_interpolated_with_a_note(tmp_path):
    pytest.importorskip("asammdf")
    log = read_log(log_files.mf4(tmp_path / "run.mf4"), ["current", "speed"])
    assert log.t_s.size == 2000  # the current's 2 kHz
    assert "speed resampled onto the times of 'current' (linear interpolation)" in log.notes
    assert log.units == {"current": "A", "speed": "rad_s"}


def test_tview_jsonl_channels_at_their_own_times_are_resampled(tmp_path):
    log = read_log(
        log_files.tview_jsonl(tmp_path / "t.jsonl"), ["servo_stats.velocity", "servo_cmd.velocity"]
    )
    assert log.channels["servo_cmd.velocity"] == pytest.approx(1 / (2 * math.pi))
    assert any(
        "servo_cmd.velocity resampled onto the times of 'servo_stats.velocity'" in n for n in log.notes
    )


def test_a_file_of_one_channel_needs_no_name_and_a_rate_ignores_the_time_column(tmp_path):
    log = read_log(log_files.odrive_dump(tmp_path / "dump.txt"), rate_hz=500)
    assert list(log.channels) == ["value"] and log.t_s[1] == 1 / 500
    log = read_log(log_files.mprc_series(tmp_path / "run.npz"), rate_hz=100)
    assert list(log.channels) == ["omega_rad_s", "i_q_A"] and log.t_s[-1] == pytest.approx(19.99)


@pytest.mark.parametrize("unit, si, factor", [
    ("rpm", "rad_s", 2 * math.pi / 60), ("RPM", "rad_s", 2 * math.pi / 60), ("rev/s", "rad_s", 2 * math.pi),
    ("rps", "rad_s", 2 * math.pi), ("deg/s", "rad_s", math.pi / 180), ("rad/s", "rad_s", 1.0),
    ("deg", "rad", math.pi / 180), ("rev", "rad", 2 * math.pi), ("mA", "A", 1e-3), ("mV", "V", 1e-3),
    ("N m", "Nm", 1.0), ("mNm", "Nm", 1e-3), ("ms", "s", 1e-3), ("", "", 1.0),
])  # fmt: skip
def test_units_convert_to_si(unit, si, factor):
    assert to_si(unit, "x") == (si, pytest.approx(factor, rel=1e-15))


def test_a_unit_comes_from_the_header_the_name_or_the_caller(tmp_path):
    path = log_files.write_csv(
        tmp_path / "u.csv", ["t_s", "a [deg/s]", "omega_rad_s", "speed_rpm", "b"], [np.arange(3.0)] * 5
    )
    log = read_log(path, units={"b": "mA"})
    assert log.units == {"a": "rad_s", "omega_rad_s": "rad_s", "speed_rpm": "rad_s", "b": "A"}
    assert log.channels["speed_rpm"][1] == pytest.approx(2 * math.pi / 60)
    assert log.channels["b"][2] == pytest.approx(2e-3)
    assert read_log(path, "a [deg/s]").channels["a [deg/s]"][1] == pytest.approx(math.pi / 180)
    assert [unit_from_name(n) for n in ("omega_rad_s", "theta_rad", "v_rpm", "servo_stats.q_A", "x")] == [
        "rad_s", "rad", "rpm", "A", "",
    ]  # fmt: skip


def test_a_progress_bar_only_when_asked_or_on_a_terminal(tmp_path, capsys):
    path = log_files.epoch_csv(tmp_path / "epoch.csv")
    read_log(path)
    assert capsys.readouterr().err == ""
    read_log(path, progress=True)
    assert "reading epoch.csv" in capsys.readouterr().err


def bad_csv(tmp_path, text, name="bad.csv"):
    (tmp_path / name).write_text(text)
    return tmp_path / name


@pytest.mark.parametrize(
    "text, options, message",
    [
        ("t_s,speed,current\n0,1,2\n", {"channels": "velocity"}, "has no channel 'velocity'; available channels: speed, current"),
        ("t_s,speed\n0,1\n0.1,2\n0.05,3\n", {}, r"time column 't_s' goes backwards at sample 2: 0.05 s after 0.1 s"),
        ("t_s,speed\n0,1\n0.1,2\n0.1,3\n", {}, r"time column 't_s' repeats a time at sample 2"),
        ("t_s,speed\n0,1\n0.1,2\n", {"time_column": "t_s", "rate_hz": 10}, r"give a time column \('t_s'\) or a rate"),
        ("step,speed\n0,1\n1,2\n", {}, "has no time column: give a rate .--rate HZ. or a time column"),
        ("t_s,speed\n0,1\n1,2\n", {"units": {"speed": "furlong/s"}}, "unit 'furlong/s' of channel 'speed' is not a known unit; known units: rad/s, "),
        ("t_s,speed\n0,1\n1,2\n", {"units": {"speed": "Hz"}}, r"unit 'Hz' of channel 'speed' is ambiguous for a speed \(give rev/s or rad/s\)"),
        ("t_s,speed [furlong/s]\n0,1\n1,2\n", {}, "unit 'furlong/s' of channel 'speed' is not a known unit"),
        ("t_s,speed\n0,1\n1,2\n", {"units": {"sped": "rpm"}}, "a unit is given for 'sped', which is not a channel read: speed"),
        ("t_s,speed\n0,1\n1,oops\n", {}, r"bad.csv line 3, column 'speed': 'oops' is not a number"),
        ("t_s,speed\n0,1\n", {"format": "xls"}, "format 'xls' is not one of csv, tview-csv, "),
        ("1.0\n2.0\n", {}, "has no time column: give a rate"),
        ("t_s,speed\n0,1\n", {"channels": []}, "no channel asked of .*bad.csv; available channels: speed"),
    ],
)  # fmt: skip
def test_bad_input_is_one_input_error(tmp_path, text, options, message):
    with pytest.raises(InputError, match=message) as error:
        read_log(bad_csv(tmp_path, text), **options)
    assert "\n" not in str(error.value)


def test_non_finite_samples_are_counted_and_placed_or_dropped(tmp_path):
    path = bad_csv(tmp_path, "t_s,speed,current\n0,1,1\n0.1,2,2\n0.2,nan,3\n0.3,4,\n0.4,inf,5\n0.5,6,6\n")
    message = (
        r"has non-finite samples \(2 in 'speed', 1 in 'current'\), the first at index 2, t = 0.2 s: "
        r"drop them \(drop_nonfinite, --drop-nonfinite\)"
    )
    with pytest.raises(InputError, match=message):
        read_log(path)
    log = read_log(path, drop_nonfinite=True)
    assert log.t_s.tolist() == pytest.approx([0, 0.1, 0.5]) and log.channels["speed"].tolist() == [1, 2, 6]
    assert log.notes[-1] == (
        "dropped 3 samples with non-finite values (2 in 'speed', 1 in 'current'), the first at index 2, t = 0.2 s"
    )
    assert read_log(path, "speed", drop_nonfinite=True).t_s.size == 4  # only the channels asked


def test_a_file_of_none_of_the_formats(tmp_path):
    path = tmp_path / "image.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    with pytest.raises(InputError, match="image.png is none of the formats read: " + ", ".join(FORMATS)):
        read_log(path)
    with pytest.raises(InputError, match="cannot read .*missing.csv"):
        read_log(tmp_path / "missing.csv")


def test_a_missing_mf4_channel_lists_the_present_ones(tmp_path):
    pytest.importorskip("asammdf")
    with pytest.raises(InputError, match="has no channel 'torque'; available channels: speed, current$"):
        read_log(log_files.mf4(tmp_path / "run.mf4"), ["speed", "torque"])


def test_mf4_without_asammdf_names_the_extra(tmp_path, monkeypatch):
    path = tmp_path / "run.mf4"
    path.write_bytes(b"MDF     4.10    ")
    monkeypatch.setitem(sys.modules, "asammdf", None)
    with pytest.raises(InputError, match=r"reading an MF4 file needs asammdf: pip install 'mprc\[mdf\]'"):
        read_log(path)


def test_the_units_table_names_mprc_s_si_units():
    assert {si for si, _ in UNITS.values()} == {"rad", "rad_s", "A", "V", "Nm", "s", ""}
