"""Tests of mprc.harmonics.fit_harmonics and the ``mprc analyze`` subcommand."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from mprc.cli import main
from mprc.errors import InputError
from mprc.harmonics import Harmonic, fit_angle_harmonics, fit_harmonics, left_out_note

# (frequency rad/s, amplitude, phase rad): two close frequencies (3 rad/s apart over a 10 s
# record, i.e. about 5 cycles of the beat) and a phase in every quadrant.
COMPONENTS = [(100.0, 1.5, 0.3), (103.0, 0.7, -2.0), (250.0, 0.2, 2.9), (40.0, 3.0, -0.9)]
DC = 4.25


def signal(t_s, components=COMPONENTS, dc=DC):
    return dc + sum(a * np.sin(w * t_s + p) for w, a, p in components)


def uniform_times(n=5000, duration_s=10.0):
    return np.arange(n) * (duration_s / n)


def random_times(n=5000, duration_s=10.0, seed=1):
    return np.sort(np.random.default_rng(seed).uniform(0.0, duration_s, n))


def assert_fit(fit, components, atol_amplitude, atol_phase):
    assert [h.frequency_rad_s for h in fit] == [w for w, _, _ in components]
    for h, (_, amplitude, phase) in zip(fit, components):
        assert h.amplitude == pytest.approx(amplitude, abs=atol_amplitude)
        assert math.remainder(h.phase_rad - phase, 2 * math.pi) == pytest.approx(0, abs=atol_phase)


@pytest.mark.parametrize("times", [uniform_times, random_times], ids=["uniform", "non-uniform"])
def test_noise_free_fit_is_exact(times):
    t = times()
    fit = fit_harmonics(t, signal(t), [w for w, _, _ in COMPONENTS])
    assert_fit(fit, COMPONENTS, 1e-10, 1e-10)


def test_phase_convention_is_sine_referenced_to_t_zero():
    t = uniform_times()
    sine, cosine, minus_sine = fit_harmonics(
        t, np.sin(5 * t) + 2 * np.cos(7 * t) - 3 * np.sin(11 * t), [5, 7, 11]
    )
    assert (sine.amplitude, sine.phase_rad) == pytest.approx((1, 0), abs=1e-10)
    assert (cosine.amplitude, cosine.phase_rad) == pytest.approx((2, math.pi / 2), abs=1e-10)
    assert minus_sine.amplitude == pytest.approx(3, abs=1e-10)
    assert abs(minus_sine.phase_rad) == pytest.approx(math.pi, abs=1e-10)


def test_noise_error_within_five_standard_errors():
    t = random_times(n=20000)
    sigma = 0.5
    x = signal(t) + np.random.default_rng(7).normal(0, sigma, t.size)
    fit = fit_harmonics(t, x, [w for w, _, _ in COMPONENTS])
    # Standard error of each cos/sin coefficient: sigma * sqrt(2 / n).
    se = sigma * math.sqrt(2 / t.size)
    for h, component in zip(fit, COMPONENTS):
        assert_fit([h], [component], 5 * se, 5 * se / component[1])
    # The errors are not all negligible: the tolerance is not trivially loose.
    assert max(abs(h.amplitude - a) for h, (_, a, _) in zip(fit, COMPONENTS)) > 0.2 * se


def test_window_selects_samples_and_keeps_t_zero_phase_reference():
    t = uniform_times()
    late = [(60.0, 2.0, 1.0)]
    x = np.where(t >= 5.0, signal(t, late, 0.0), signal(t, [(60.0, 9.0, -1.0)], 3.0))
    (h,) = fit_harmonics(t, x, [60.0], window=(5.0, 20.0))
    assert_fit([h], late, 1e-10, 1e-10)


def test_detrend_removes_a_linear_trend():
    t = random_times()
    x = signal(t) + 0.8 * t
    freqs = [w for w, _, _ in COMPONENTS]
    assert_fit(fit_harmonics(t, x, freqs, detrend=True), COMPONENTS, 1e-10, 1e-10)
    without = fit_harmonics(t, x, freqs)
    assert max(abs(h.amplitude - a) for h, (_, a, _) in zip(without, COMPONENTS)) > 1e-3


@pytest.mark.parametrize("window, detrend", [(None, False), ((2.0, 9.0), True)])
@pytest.mark.parametrize("n", [5000, 70000], ids=["one block", "two blocks"])
def test_several_signals_fit_as_each_alone_to_the_bit(window, detrend, n):
    """A 2-D x (a sweep's PI reference and its MPRC run on the same samples) shares one design
    matrix; each row's fit is the 1-D fit of that row exactly, in one block of the normal
    equations and in several (70000 samples)."""
    t = random_times(n=n)
    rows = np.vstack(
        [
            signal(t),
            signal(t, [(w, 0.3 * a, -p) for w, a, p in COMPONENTS], -1.0) + 0.2 * t,
            np.random.default_rng(3).normal(0.0, 1.0, t.size),
        ]
    )
    freqs = [w for w, _, _ in COMPONENTS]
    together = fit_harmonics(t, rows, freqs, window=window, detrend=detrend)
    assert len(together) == 3
    for x, fit in zip(rows, together):
        assert fit == fit_harmonics(t, x, freqs, window=window, detrend=detrend)
    assert together[0] != together[1]  # (the rows' fits are their own)
    assert_fit(fit_harmonics(t, rows[:1], freqs)[0], COMPONENTS, 1e-10, 1e-10)


def test_as_dict_names_the_amplitude_unit():
    h = Harmonic(10.0, 2.0, 0.5)
    assert h.as_dict() == {"frequency_rad_s": 10.0, "amplitude": 2.0, "phase_rad": 0.5}
    assert h.as_dict("rad_s") == {"frequency_rad_s": 10.0, "amplitude_rad_s": 2.0, "phase_rad": 0.5}


T = uniform_times(n=1000)
X = signal(T)


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (([], [], [100.0]), {}, r"t_s must be a non-empty.*shape \(0,\)"),
        ((T, X[:-1], [100.0]), {}, r"differ in length: 1000 vs 999"),
        ((T, np.where(T == T[17], np.nan, X), [100.0]), {}, r"x\[17\] is nan"),
        ((np.where(T == T[3], np.inf, T), X, [100.0]), {}, r"t_s\[3\] is inf"),
        ((T, X, [100.0, 0.0]), {}, r"frequency 0 rad/s is not positive"),
        ((T, X, [-5.0]), {}, r"frequency -5 rad/s is not positive"),
        ((T, X, [math.nan]), {}, r"freqs_rad_s\[0\] is nan"),
        ((T, X, []), {}, r"freqs_rad_s must be a non-empty"),
        ((T, X, [100.0, 40.0, 100.0]), {}, r"frequency 100 rad/s is listed twice"),
        ((T, X, [100.0]), {"window": (5.0, 5.0)}, r"window \(5, 5\) s is empty"),
        ((T, X, [0.5]), {}, r"harmonic 0.5 rad/s has period 12.57 s, longer than the 9.99 s window"),
        (
            (T, X, [1.0, 1.0 + 2 * math.pi / (T[1] - T[0])]),
            {},
            r"harmonic 629.319 rad/s is at or above the Nyquist",
        ),
    ],
)
def test_bad_input_raises_input_error_naming_the_value(args, kwargs, message):
    with pytest.raises(InputError, match=message):
        fit_harmonics(*args, **kwargs)


def test_too_few_samples_names_count_and_need():
    with pytest.raises(InputError, match=r"^14 samples in the window, need at least 15 to fit 5"):
        fit_harmonics(T, X, [1000.0, 1030.0], window=(0.0, 0.135))


@pytest.mark.parametrize(
    "x, message",
    [
        (np.vstack([X, np.where(T == T[5], np.nan, X)]), r"x\[1, 5\] is nan"),
        (np.vstack([X, X])[:, :-1], r"differ in length: 1000 vs 999"),
        (np.zeros((2, 1, 1000)), r"x must be a non-empty 1-D array or a 2-D array"),
    ],
)
def test_several_signals_bad_input(x, message):
    with pytest.raises(InputError, match=message):
        fit_harmonics(T, x, [100.0])


# --- CLI -----------------------------------------------------------------------------------


def run_cli(argv):
    return main(argv)


@pytest.fixture
def record(tmp_path):
    """CSV sampled at 500 Hz for 10 s: junk in the first half, COMPONENTS in the second."""
    t = np.arange(5000) / 500.0
    speed = np.where(t >= 5.0, signal(t), signal(t, [(100.0, 8.0, 0.0)], -1.0))
    path = tmp_path / "run.csv"
    np.savetxt(
        path,
        np.column_stack([t, speed, 2 * speed]),
        delimiter=",",
        header="t_s,speed_rad_s,other",
        comments="",
        fmt="%.17g",
    )
    return path


HARMONICS = ",".join(f"{w:g}" for w, _, _ in COMPONENTS)


@pytest.mark.parametrize("timing", [["--rate", "500"], ["--time-column", "t_s"]])
def test_cli_json_default_window_is_second_half(record, capsys, timing):
    code = run_cli(
        ["analyze", str(record), "--column", "speed_rad_s", *timing, "--harmonics", HARMONICS, "--json"]
    )
    out = capsys.readouterr().out
    assert code == 0
    rows = json.loads(out)
    # the unit comes from the column name, as in the simulation summary
    assert [set(r) for r in rows] == [{"frequency_rad_s", "amplitude_rad_s", "phase_rad"}] * 4
    fit = [Harmonic(r["frequency_rad_s"], r["amplitude_rad_s"], r["phase_rad"]) for r in rows]
    assert_fit(fit, COMPONENTS, 1e-9, 1e-9)


def test_cli_non_uniform_time_column_and_window(tmp_path, capsys):
    """Times and phases count from the log's first sample (a rig's epoch times start anywhere)."""
    t = random_times()
    path = tmp_path / "irregular.csv"
    path.write_text("time, x\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(t, signal(t))))
    code = run_cli(
        [
            "analyze",
            str(path),
            "--column",
            "x",
            "--time-column",
            "time",
            "--harmonics",
            HARMONICS,
            "--window",
            "0,10",
            "--json",
        ]
    )
    assert code == 0
    from_first = [(w, a, p + w * t[0]) for w, a, p in COMPONENTS]
    assert_fit([Harmonic(**r) for r in json.loads(capsys.readouterr().out)], from_first, 1e-9, 1e-9)


def test_cli_table(record, capsys):
    code = run_cli(
        ["analyze", str(record), "--column", "speed_rad_s", "--rate", "500", "--harmonics", HARMONICS]
    )
    lines = capsys.readouterr().out.splitlines()
    assert code == 0
    assert lines[0] == "column 'speed_rad_s', window 4.999 s to 9.998 s, fitted together at 4 frequencies"
    assert lines[1].split() == ["frequency_rad_s", "amplitude", "phase_deg"]
    table = [[float(v) for v in line.split()] for line in lines[2:]]
    assert table == [pytest.approx([w, a, math.degrees(p)], abs=5e-3) for w, a, p in COMPONENTS]
    assert len({len(line) for line in lines[1:]}) == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--column", "speed_rad_s", "--rate", "500", "FILE=missing.csv"], "cannot read .*missing.csv"),
        (
            ["--column", "speed", "--rate", "500"],
            r"has no channel 'speed'; available channels: speed_rad_s, other",
        ),
        (["--column", "speed_rad_s", "--time-column", "t", "--rate", "500"], "not both"),
        (
            ["--column", "speed_rad_s", "FILE=notime.csv"],
            r"has no time column: give a rate \(--rate HZ\) or a time column \(--time-column NAME\)",
        ),
        (["--column", "speed_rad_s", "--rate", "fast"], r"--rate 'fast' is not"),
        (["--column", "speed_rad_s", "--rate", "-3"], r"--rate must be a positive .* '-3'"),
        (
            ["--column", "speed_rad_s", "--rate", "500", "--harmonics=100,,3"],
            r"--harmonics '100,,3' is not a comma-separated list",
        ),
        (
            ["--column", "speed_rad_s", "--rate", "500", "--harmonics=100,0"],
            r"frequency 0 rad/s is not positive",
        ),
        (
            ["--column", "speed_rad_s", "--rate", "500", "--window", "1"],
            r"--window '1' needs 2 comma-separated",
        ),
        (
            ["--column", "speed_rad_s", "--rate", "500", "FILE=bad.csv"],
            r"bad.csv line 3, column 'speed_rad_s': 'oops' is not a number",
        ),
    ],
)
def test_cli_errors_are_one_line_with_exit_code_2(record, capsys, argv, message):
    (record.parent / "bad.csv").write_text("t_s,speed_rad_s\n0,1\n0.1,oops\n")
    (record.parent / "notime.csv").write_text("x,speed_rad_s\n0,1\n0.1,2\n")
    file = next((a[5:] for a in argv if a.startswith("FILE=")), record.name)
    options = [a for a in argv if not a.startswith("FILE=")]
    if not any(a.startswith("--harmonics") for a in options):
        options += ["--harmonics", "100"]
    code = run_cli(["analyze", str(record.parent / file), *options])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    assert captured.err.count("\n") == 1
    assert captured.err.startswith("mprc analyze: error: ")
    assert re.search(message, captured.err)


def test_analyze_fits_what_the_simulate_summary_fits_by_default(tmp_path, capsys, no_figure):
    """On a run's own time series, analyze without --harmonics fits the frequencies of its summary
    (the configured orders at the run's speeds, here with 4 pole pairs: 24, 48, 120, ... rad/s and Omega),
    so that both give the same amplitudes; alone, 120 rad/s comes out otherwise."""
    config = ["--set", "motor.pole_pairs=4"]
    assert (
        main(["simulate", *config, "--rotor-rpm", "10000", "--duration", "0.6", "--out", str(tmp_path)]) == 0
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    capsys.readouterr()
    series = str(tmp_path / "timeseries.csv")
    assert main(["analyze", series, "--column", "omega_rad_s", *config, "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert [h["frequency_rad_s"] for h in fit] == [h["frequency_rad_s"] for h in summary["speed_harmonics"]]
    assert len(fit) == 7 and fit[2]["frequency_rad_s"] == 120.0  # the cogging order Nco = 120 at 1 rad/s
    for ours, theirs in zip(fit, summary["speed_harmonics"], strict=True):
        assert ours == pytest.approx(theirs, rel=1e-12, abs=1e-15)
    assert main(["analyze", series, "--column", "omega_rad_s", *config]) == 0
    assert (
        f"fitted together at {len(fit)} frequencies (the configured orders of preset corrected with --set "
        f"motor.pole_pairs=4, at omega_ref 1 rad/s, Omega 1047.2 rad/s)" in capsys.readouterr().out
    )
    assert main(["analyze", series, "--column", "omega_rad_s", "--harmonics", "120", "--json"]) == 0
    (alone,) = json.loads(capsys.readouterr().out)
    assert abs(alone["amplitude_rad_s"] / fit[2]["amplitude_rad_s"] - 1) > 1e-3


#: a motor of 4 pole pairs and 9 slots (cogging order 72) with a load torque once per turn (1 rad/s at 1 rad/s)
OTHER_MOTOR = (
    "[motor]\npole_pairs = 4\nslots = 9\n[[cogging]]\nn = 1\nT_Nm = 0.3\n[[load]]\norder = 1\nT_Nm = 0.08\n"
)


def _simulate_other_motor(tmp_path, out, *options):
    """`mprc simulate` of OTHER_MOTOR (written to tmp_path/m.toml) at 10000 rpm for 0.6 s into ``out``."""
    (tmp_path / "m.toml").write_text(OTHER_MOTOR)
    args = ["--config", str(tmp_path / "m.toml"), "--rotor-rpm", "10000", "--duration", "0.6"]
    assert main(["simulate", *args, *options, "--out", str(out)]) == 0


@pytest.mark.parametrize("fmt", ["npz", "parquet"])
def test_analyze_fits_the_orders_of_the_run_in_the_file_s_metadata(tmp_path, capsys, no_figure, fmt):
    """An .npz or .parquet time series carries its run's configuration: without --preset, --config or
    --set, analyze fits that configuration's orders (24, 48, 72, ... rad/s here, as the summary), not the
    default preset's (60, 120, ...), and says so; an explicit configuration wins. The 1 rad/s of the load
    row is left out of both with the same note."""
    out = tmp_path / "run"
    _simulate_other_motor(tmp_path, out, "--format", fmt)
    summary = json.loads((out / "summary.json").read_text())
    simulate_note = capsys.readouterr().err
    assert simulate_note == left_out_note([1.0], 0.3, "the summary", "steady window") + "\n"
    series = str(out / f"timeseries.{fmt}")
    assert main(["analyze", series, "--column", "omega_rad_s", "--json"]) == 0
    captured = capsys.readouterr()
    fit = json.loads(captured.out)
    assert [h["frequency_rad_s"] for h in fit][:3] == [24.0, 48.0, 72.0]
    for ours, theirs in zip(fit, summary["speed_harmonics"], strict=True):
        assert ours == pytest.approx(theirs, rel=1e-12, abs=1e-15)
    assert captured.err == left_out_note([1.0], 0.29995, "the fit", "window") + "\n"
    assert main(["analyze", series, "--column", "omega_rad_s"]) == 0
    assert (
        "frequencies (the configured orders of the run's configuration in the file's metadata, at omega_ref "
        "1 rad/s" in capsys.readouterr().out
    )
    assert main(["analyze", series, "--column", "omega_rad_s", "--preset", "corrected", "--json"]) == 0
    assert [h["frequency_rad_s"] for h in json.loads(capsys.readouterr().out)][:2] == [60.0, 120.0]


def test_analyze_of_a_csv_file_fits_the_default_preset_s_orders_and_says_so(tmp_path, capsys, no_figure):
    """A CSV file has no metadata: the default preset's orders are fitted and named as such."""
    _simulate_other_motor(tmp_path, tmp_path)
    capsys.readouterr()
    assert main(["analyze", str(tmp_path / "timeseries.csv"), "--column", "omega_rad_s"]) == 0
    out = capsys.readouterr().out
    assert "(the configured orders of preset corrected, at omega_ref 1 rad/s" in out
    assert [float(line.split()[0]) for line in out.splitlines()[2:4]] == [60.0, 120.0]


def test_analyze_notes_the_orders_its_window_leaves_out(tmp_path, capsys, no_figure):
    """A 0.1 s window (its samples 0.09995 s apart) cannot resolve 60 rad/s (period 0.105 s): it is left
    out of the fit with the note that mprc simulate gives for its summary (`left_out_note`), on stderr; a
    window that resolves no order is refused in one line, without the note. (Before, without a word.)"""
    assert main(["simulate", "--rotor-rpm", "10000", "--duration", "0.6", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert (
        main(
            [
                "analyze",
                str(tmp_path / "timeseries.csv"),
                "--column",
                "omega_rad_s",
                "--window",
                "0.5,0.6",
                "--json",
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert [h["frequency_rad_s"] for h in json.loads(captured.out)][0] == 120.0
    assert captured.err == "note: 60 rad/s left out of the fit: longer in period than the 0.09995 s window\n"
    assert (
        main(
            ["analyze", str(tmp_path / "timeseries.csv"), "--column", "omega_rad_s", "--window", "0.598,0.6"]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mprc analyze: error: ")


@pytest.mark.parametrize(
    "columns, words",
    [
        (
            "t_s,omega_rad_s\n0,1\n1,1\n",
            "has no omega_ref_rad_s and rotor_speed_rad_s columns to take the configured "
            "orders' frequencies from: give --harmonics F1,F2,...",
        ),
        (
            "t_s,omega_rad_s,omega_ref_rad_s,rotor_speed_rad_s\n0,1,1,0\n1,1,1,0\n2,1,2,0\n",
            "omega_ref_rad_s varies from 1 to 2 rad/s over the window: the orders' frequencies move, give --harmonics",
        ),
    ],
)
def test_analyze_without_harmonics_needs_constant_speed_columns(tmp_path, capsys, columns, words):
    (tmp_path / "run.csv").write_text(columns)
    assert main(["analyze", str(tmp_path / "run.csv"), "--column", "omega_rad_s"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err


def test_angle_fit_resolves_a_reversing_angle():
    """Case 4's gimbal angle swings back and forth: a track that covers a whole period is fitted,
    its rate reported as the mean absolute rate; one that covers less is refused."""
    t = np.linspace(0.0, 2.0, 20001)
    theta = 0.06 * np.sin(2 * np.pi * 3 * t)  # +-0.06 rad: 60 theta covers +-3.6 rad
    x = 1e-3 * np.sin(60 * theta + 0.4) + 0.5
    (h,) = fit_angle_harmonics(t, x, [60 * theta])
    assert h.amplitude == pytest.approx(1e-3, rel=1e-9) and h.phase_rad == pytest.approx(0.4, abs=1e-9)
    assert h.frequency_rad_s == pytest.approx(60 * 0.06 * 4 * 3, rel=1e-3)  # 4 a f per period of travel
    with pytest.raises(InputError, match="covers less than one period"):
        fit_angle_harmonics(t, x, [20 * theta])
