"""`mprc analyze` on logs of simulated runs: order tracking while the speed varies, before against after
(`--against`) as `mprc simulate`'s summary measures it, the peaks' likely causes (`--config`), the
output folder (`--out`: JSON, Markdown tables, the figure), and bad input refused in one line with
nothing written."""

import json
import math
import struct

import numpy as np
import pytest

from mprc import simulate
from mprc.analysis.log_figure import DPI, FIGSIZE_IN
from mprc.cli import main
from mprc.config import preset, save_config
from mprc.harmonics import summary_harmonics
from mprc.sim.scenario import Profile, Scenario

ON = dict(current_compensation_on_s=0.0, speed_compensation_on_s=0.0)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The corrected preset at 1 rad/s and 1047.2 rad/s for 2 s, PI and MPRC (compensation from 0 s),
    written as Parquet (PI) and CSV (MPRC); and a PI run whose speed reference swings +-20 %
    (1 + 0.2 sin(2 pi t) rad/s, rotor at rest), as Parquet. Returns (folder, {name: Result})."""
    folder = tmp_path_factory.mktemp("logs")
    results = {
        m: simulate(
            "corrected",
            Scenario(duration_s=2, speed_ref=1.0, rotor_speed=1047.2, method=m, **ON),
            progress=False,
        )
        for m in ("pi", "mprc")
    }
    results["pi"].to_parquet(folder / "pi.parquet")
    results["mprc"].to_csv(folder / "mprc.csv")
    varying = Scenario(duration_s=2, speed_ref=Profile.sinusoid(0.2, 1.0, 1.0), method="pi")
    results["varying"] = simulate("corrected", varying, progress=False)
    results["varying"].to_parquet(folder / "varying.parquet")
    save_config(preset("corrected"), folder / "corrected.toml")
    return folder, results


def analyze(capsys, *argv):
    """`mprc analyze ARGV`: (exit code, stdout, stderr)."""
    code = main(["analyze", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_tracking_by_order_where_the_speed_varies(runs, capsys):
    """omega_ref = 1 + 0.2 sin(2 pi t) rad/s: the cogging torque in T_d_Nm (1.13 Nm at order 60 of theta) by
    order of the angle column, or of the angle integrated from the speed column, within 1 % (measured 2e-15
    and 3e-10); the plain fit at 60 rad/s finds 0.32 Nm (28 %)."""
    folder, results = runs
    log = folder / "varying.parquet"
    cogging = preset("corrected")["cogging"][0]["T_Nm"]
    for angle in (["--angle-column", "theta_rad"], ["--speed-column", "omega_rad_s"]):
        code, out, _ = analyze(capsys, log, "--column", "T_d_Nm", *angle, "--orders", "60", "--json")
        assert code == 0
        (c,) = json.loads(out)["log"]["components"]
        assert c["order"] == 60 and c["amplitude_Nm"] == pytest.approx(cogging, rel=0.01)
        assert c["mean_frequency_rad_s"] == pytest.approx(60, rel=0.01)
    code, out, _ = analyze(capsys, log, "--column", "T_d_Nm", "--harmonics", "60", "--json")
    (fixed,) = json.loads(out)  # the plain fit: today's list
    assert fixed["amplitude_Nm"] / cogging < 0.8


def _db(after, before):
    return 20 * math.log10(after / before)


def test_against_gives_the_suppression_the_simulate_summary_measures(runs, capsys):
    """PI (Parquet) against MPRC (CSV): at fixed frequencies the suppression of every frequency of the
    summary equals the summary's (`Result.summary`: 60 rad/s -38.64 dB, 1047.2 rad/s -35.66 dB; the same
    fit, measured equal to the bit); by order of theta the 60th, and by order of the rotor angle the 1st,
    within 0.5 dB of the summary's speed_orders (measured 0.10 and 0.01 dB). (The 120th, 25 dB under the
    rotor's line, moves by 0.4 dB between the summary's own two fits and is left out.)"""
    folder, results = runs
    pi, mprc = results["pi"], results["mprc"]
    freqs, _ = summary_harmonics(preset("corrected"), 1.0, 1047.2, 1.0)
    code, out, _ = analyze(
        capsys, folder / "pi.parquet", "--column", "omega_rad_s", "--against", folder / "mprc.csv", "--json"
    )
    assert code == 0
    rows = json.loads(out)["suppression"]
    summary = [pi.summary(freqs)["speed_harmonics"], mprc.summary(freqs)["speed_harmonics"]]
    assert [r["frequency_rad_s"] for r in rows] == freqs
    for r, before, after in zip(rows, *summary):
        assert r["suppression_dB"] == pytest.approx(
            _db(after["amplitude_rad_s"], before["amplitude_rad_s"]), abs=1e-9
        )
    assert rows[0]["suppression_dB"] < -30
    orders = {name: [o for o in r.orders()] for name, r in (("pi", pi), ("mprc", mprc))}
    expected = {
        o["order"]: _db(a["amplitude_rad_s"], o["amplitude_rad_s"])
        for o, a in zip(orders["pi"], orders["mprc"])
    }
    for angle, kind, order, name in (
        ("theta_rad", "mechanical", 60, "6p theta"),
        ("rotor_angle_rad", "external", 1, "rotor angle"),
    ):
        code, out, _ = analyze(
            capsys, folder / "pi.parquet", "--column", "omega_rad_s", "--angle-column", angle, "--angle", kind,
            "--against", folder / "mprc.csv", "--json",
        )  # fmt: skip
        assert code == 0
        row = next(r for r in json.loads(out)["suppression"] if r["order"] == order)
        assert row["suppression_dB"] == pytest.approx(expected[name], abs=0.5)


def test_the_peaks_are_labelled_with_their_causes(runs, capsys):
    """The corrected preset's PI run with --config: the line at 60 rad/s is the cogging's (with the 6p flux
    harmonic), 120 rad/s the 12p flux harmonic's, 1047.2 rad/s the rotor's; 180 rad/s, the cogging's third
    multiple that no row models, is listed as unexplained, with the row to add."""
    folder, _ = runs
    code, out, _ = analyze(
        capsys,
        folder / "pi.parquet",
        "--column",
        "omega_rad_s",
        "--config",
        folder / "corrected.toml",
        "--json",
    )
    assert code == 0
    report = json.loads(out)
    kinds = {round(p["frequency_rad_s"], 1): p["cause"]["kind"] for p in report["log"]["peaks"]}
    assert (kinds[60.0], kinds[120.0], kinds[1047.2]) == ("cogging", "flux", "rotor")
    unexplained = {round(p["frequency_rad_s"]): p["cause"]["label"] for p in report["unexplained"]}
    assert "add a [[cogging]] row with n = 3" in unexplained[180]
    assert all(not p["cause"]["configured"] for p in report["unexplained"])
    code, out, _ = analyze(
        capsys, folder / "pi.parquet", "--column", "omega_rad_s", "--config", folder / "corrected.toml"
    )
    assert "### Peaks of omega_rad_s that no configured row explains" in out and "rotor, Omega" in out


def test_out_writes_the_json_the_markdown_tables_and_the_figure(runs, capsys, tmp_path):
    folder, _ = runs
    out_dir = tmp_path / "analysis"
    code, out, _ = analyze(
        capsys, folder / "pi.parquet", "--column", "omega_rad_s", "--angle-column", "theta_rad",
        "--against", folder / "mprc.csv", "--out", out_dir,
    )  # fmt: skip
    assert code == 0
    assert sorted(p.name for p in out_dir.iterdir()) == ["analysis.json", "analysis.md", "analysis.png"]
    png = (out_dir / "analysis.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])  # three panels: spectrum, order spectrum, suppression
    assert (width, height) == (round(FIGSIZE_IN[0] * DPI), round(3 * FIGSIZE_IN[1] * DPI))
    markdown = (out_dir / "analysis.md").read_text()
    assert "| order | amplitude [rad_s] | phase [deg] | mean frequency [rad/s] |" in markdown
    assert "### Suppression of omega_rad_s" in markdown and "| 60 | " in markdown
    assert json.loads((out_dir / "analysis.json").read_text())["suppression"][0]["order"] == 60
    assert markdown in out and f"wrote {out_dir / 'analysis.json'}" in out


def _write(folder, name, text):
    (folder / name).write_text(text) if isinstance(text, str) else (folder / name).write_bytes(text)
    return folder / name


@pytest.mark.parametrize(
    "make, argv, words",
    [
        (
            lambda d: _write(
                d, "two.csv", "t_s,a_rad_s,b_A\n" + "".join(f"{i * 1e-3},{i},{i}\n" for i in range(50))
            ),
            ["--column", "c", "--harmonics", "100"],
            "has no channel 'c'; available channels: a_rad_s, b_A",
        ),
        (
            lambda d: _write(
                d, "two.csv", "t_s,a_rad_s,b_A\n" + "".join(f"{i * 1e-3},{i},{i}\n" for i in range(50))
            ),
            ["--harmonics", "100"],
            "has 2 channels (a_rad_s, b_A): give the one to analyze, --column NAME",
        ),
        (
            lambda d: _write(
                d,
                "rev.csv",
                "t_s,x,theta_rad\n"
                + "".join(f"{t:.4f},0,{3 * math.sin(math.pi * t):.6f}\n" for t in np.arange(0, 2, 1e-3)),
            ),
            ["--column", "x", "--angle-column", "theta_rad", "--orders", "60", "--window", "0,2"],
            r"angle theta_rad reverses at t = 0.5 s (sample 500)",
        ),
        (
            lambda d: _write(
                d,
                "short.csv",
                "t_s,x,theta_rad\n" + "".join(f"{i * 1e-3},0,{i * 1e-4}\n" for i in range(1000)),
            ),
            ["--column", "x", "--angle-column", "theta_rad", "--orders", "60,72"],
            "less than one period of order 60",
        ),
        (
            lambda d: _write(d, "blob.bin", b"\x00\x01\x02garbage"),
            ["--harmonics", "100"],
            "is none of the formats read",
        ),
        (
            lambda d: _write(
                d,
                "nan.csv",
                "t_s,x\n" + "".join(f"{i * 1e-3},{'nan' if i in (7, 9) else i}\n" for i in range(50)),
            ),
            ["--column", "x", "--harmonics", "100"],
            "has non-finite samples (2 in 'x'), the first at index 7, t = 0.007 s",
        ),
        (
            lambda d: _write(
                d, "speed.csv", "t_s,x,speed\n" + "".join(f"{i * 1e-3},{i},1\n" for i in range(50))
            ),
            ["--column", "x", "--speed-column", "speed", "--unit", "speed=furlong/fortnight"],
            "unit 'furlong/fortnight' of channel 'speed' is not a known unit",
        ),
    ],
    ids=[
        "missing-channel",
        "no-column",
        "reversing-angle",
        "too-short",
        "no-format",
        "non-finite",
        "unknown-unit",
    ],
)
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, make, argv, words):
    path = make(tmp_path)
    out_dir = tmp_path / "out"
    code, out, err = analyze(capsys, path, *argv, "--out", out_dir)
    assert (code, out, err.count("\n")) == (2, "", 1)
    assert err.startswith("mprc analyze: error: ") and words in err
    assert not out_dir.exists()


def test_drop_nonfinite_goes_on_with_a_note(tmp_path, capsys):
    """--drop-nonfinite: the fit goes on without the two samples, and the readers' notes say so on stderr."""
    t = np.arange(0, 1, 1e-3)
    x = 0.5 * np.sin(60 * t)
    x[[7, 9]] = np.nan
    path = _write(tmp_path, "nan.csv", "t_s,x\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(t, x)))
    code, out, err = analyze(capsys, path, "--column", "x", "--harmonics", "60", "--drop-nonfinite", "--json")
    assert code == 0
    assert err.splitlines() == [
        f"note: {path}: 2 gaps (dt > 1.5 x the median 0.001 s), the longest 0.002 s, the first at t = 0.006 s; "
        "kept as they are",
        f"note: {path}: dropped 2 samples with non-finite values (2 in 'x'), the first at index 7, t = 0.007 s",
    ]
    (h,) = json.loads(out)
    assert h["amplitude"] == pytest.approx(0.5, rel=1e-9)


def test_the_plain_fit_keeps_its_json_list_and_the_new_modes_give_an_object(runs, capsys):
    folder, _ = runs
    code, out, _ = analyze(capsys, folder / "pi.parquet", "--column", "omega_rad_s", "--json")
    assert code == 0 and isinstance(json.loads(out), list)
    code, out, _ = analyze(
        capsys, folder / "pi.parquet", "--column", "omega_rad_s", "--angle-column", "theta_rad", "--json"
    )
    report = json.loads(out)
    assert set(report) == {"log", "against", "suppression", "unexplained", "notes"}
    assert report["log"]["angle"] == {"column": "theta_rad", "kind": "mechanical", "from": "angle column"}
    assert [c["order"] for c in report["log"]["components"]] == [
        60,
        120,
        180,
        240,
    ]  # the run's configuration's
    assert report["log"]["speeds_rad_s"] == {
        "gimbal": pytest.approx(1.0, rel=1e-3),
        "rotor": pytest.approx(1047.2),
    }
