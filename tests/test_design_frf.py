"""`mprc design --frf`: the automatic schedules from a measured frequency response (frf.csv)."""

import json
import math

import numpy as np
import pytest

from mprc.analysis.auto_schedule import auto_schedules
from mprc.analysis.discrete import speed_pi_c
from mprc.analysis.loop_cache import baseline
from mprc.analysis.measured_phase import _FORM_C, pi_response
from mprc.cli import main
from mprc.config import preset
from mprc.config.frf_file import FRF_COLUMNS, read_frf
from mprc.errors import InputError

CFG = preset("corrected")
W = np.geomspace(1.0, 1200.0, 160)  # the measured band covers every table point of the default envelope
CI_RAD = math.radians(1.0)


def model_frf(cfg, path, w=W, shift_rad=0.0, ci_rad=CI_RAD):
    """frf.csv of the model's own loops: the speed loop's G' and the closed current loop Gi, solved from
    the current loop's discrete G' (the inverse of `measured_phases`), phases shifted by ``shift_rad``."""
    loop = baseline(cfg, 1.0)
    gv = pi_response(
        cfg["speed.K_p_As_per_rad"], cfg["speed.K_i_A_per_rad"], cfg.T_speed_s, speed_pi_c(cfg), w
    )
    c = pi_response(
        cfg["current.K_p_V_per_A"],
        cfg["current.K_i_V_per_As"],
        cfg.T_current_s,
        _FORM_C[cfg["current.form"]],
        w,
    )
    gs = loop.speed_prime(w)
    gi = (loop.current_prime(w) * c - gv * gs) / (1 - gv * gs)
    rows = [",".join(FRF_COLUMNS)]
    for name, g in (("speed_plant", gs), ("current_closed", gi)):
        phase = np.unwrap(np.angle(g)) + shift_rad
        for f, a, ph in zip(w, np.abs(g), phase):
            rows.append(
                f"{name},{f:.17g},{a:.17g},{ph:.17g},0.99,{a * 0.99:.17g},{a * 1.01:.17g},{ci_rad:.17g}"
            )
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture(scope="module")
def today():
    return auto_schedules(CFG)


def _max_diff_deg(a, b):
    out = 0.0
    for name in a:
        assert a[name].frequency_rad_s == pytest.approx(b[name].frequency_rad_s)
        d = np.degrees(np.angle(np.exp(1j * (np.array(a[name].theta_rad) - np.array(b[name].theta_rad)))))
        out = max(out, float(np.abs(d).max()))
    return out


def test_the_models_own_response_gives_todays_schedules(today, tmp_path):
    measured = read_frf(model_frf(CFG, tmp_path / "frf.csv"))
    # measured: 0.050 degree at most (the log-frequency interpolation between 160 points)
    diff = _max_diff_deg(auto_schedules(CFG, measured=measured), today)
    print(f"largest difference {diff:.3f} deg")
    assert diff < 0.2


def test_a_phase_shifted_response_shifts_the_schedules(today, tmp_path):
    measured = read_frf(model_frf(CFG, tmp_path / "frf.csv", shift_rad=math.radians(20.0)))
    shifted = auto_schedules(CFG, measured=measured)
    for name in ("speed_mech_60", "speed_ext_1"):  # the speed resonators' G' is the measured one
        th, th0 = np.array(shifted[name].theta_rad), np.array(today[name].theta_rad)
        w = np.array(today[name].frequency_rad_s)
        d = np.degrees(np.angle(np.exp(1j * (th - th0))))[w > 0]  # w0 = 0 keeps the model's phase
        assert d == pytest.approx(-20.0, abs=0.5), name
    for name in ("current_elec_6", "current_elec_12"):  # G'q -> 1/C where the speed loop's gain is large
        d = np.degrees(
            np.angle(np.exp(1j * (np.array(shifted[name].theta_rad) - np.array(today[name].theta_rad))))
        )
        print(name, f"moves {np.abs(d).max():.2f} deg")
        assert np.abs(d).max() < 3.0  # measured 2.1


def test_design_names_the_disagreement(tmp_path, capsys):
    frf = model_frf(CFG, tmp_path / "frf.csv", shift_rad=math.radians(20.0), ci_rad=math.radians(2.0))
    out = tmp_path / "design"
    code = main(["design", "--preset", "corrected", "--frf", str(frf), "--out", str(out), "--no-figures"])
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    frf_s = s["frf"]
    assert frf_s["verdict"] == "disagrees"  # 20 degrees is outside the 2 degree interval, inside the margin
    named = {d["resonator"] for d in frf_s["disagreements"]}
    assert {"speed_mech_60", "speed_ext_1"} <= named
    for d in frf_s["disagreements"]:
        if d["resonator"].startswith("speed"):
            assert abs(d["difference_deg"]) == pytest.approx(20.0, abs=0.5)
        assert abs(d["difference_deg"]) > d["phase_ci_deg"] and not d["exceeds_margin"]
    assert "speed_ext_1: measured and modelled arg G' disagree" in capsys.readouterr().out
    for name in ("speed_mech_60", "speed_ext_1"):
        r = frf_s["resonators"][name]
        assert all(c == pytest.approx(2.0) for c, f in zip(r["phase_ci_deg"], r["frequency_rad_s"]) if f > 0)


def test_the_models_own_response_agrees(tmp_path, capsys):
    out = tmp_path / "design"
    frf = model_frf(CFG, tmp_path / "frf.csv")
    assert (
        main(["design", "--preset", "corrected", "--frf", str(frf), "--out", str(out), "--no-figures"]) == 0
    )
    assert json.loads((out / "summary.json").read_text())["frf"]["verdict"] == "agrees"
    assert "agrees with the model" in capsys.readouterr().out


def test_points_of_low_coherence_are_interpolated_across(today, tmp_path):
    lines = model_frf(CFG, tmp_path / "frf.csv").read_text().splitlines()
    for k, line in enumerate(lines[1:], start=1):  # a ripple swamps the excitation from 50 to 70 rad/s
        cells = line.split(",")
        if cells[0] == "speed_plant" and 50 < float(cells[1]) < 70:
            cells[3], cells[4] = repr(float(cells[3]) + math.pi / 2), "0.03"
            lines[k] = ",".join(cells)
    path = tmp_path / "ripple.csv"
    path.write_text("\n".join(lines) + "\n")
    assert _max_diff_deg(auto_schedules(CFG, measured=read_frf(path, 0.9)), today) < 0.3  # measured 0.10
    assert (
        _max_diff_deg(auto_schedules(CFG, measured=read_frf(path)), today) > 45.0
    )  # kept, it misleads (measured 90.0)


def _write(tmp_path, text):
    p = tmp_path / "frf.csv"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.replace(",coherence", ",coh"), "column 'coherence' is missing"),
        (lambda t: t.replace("speed_plant,1,", "speed_plant,1e4,", 1), "frequency_rad_s = "),
        (
            lambda t: "\n".join(x for x in t.splitlines() if not x.startswith("current_closed")),
            "loop 'current_closed' is missing",
        ),
    ],
    ids=["missing-column", "non-increasing", "missing-loop"],
)
def test_bad_files_exit_2(tmp_path, capsys, edit, message):
    good = model_frf(CFG, tmp_path / "good.csv").read_text()
    out = tmp_path / "design"
    code = main(
        ["design", "--preset", "corrected", "--frf", str(_write(tmp_path, edit(good))), "--out", str(out)]
    )
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_band_that_misses_a_resonator_frequency_exits_2(tmp_path, capsys):
    frf = model_frf(CFG, tmp_path / "frf.csv", w=np.geomspace(1.0, 500.0, 80))
    out = tmp_path / "design"
    code = main(["design", "--preset", "corrected", "--frf", str(frf), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "outside the measured band [1, 500] rad/s" in err
    assert not out.exists()


def test_low_coherence_at_the_band_edge_takes_the_nearest_kept_point(tmp_path):
    lines = model_frf(CFG, tmp_path / "frf.csv").read_text().splitlines()
    for k, line in enumerate(lines[1:], start=1):  # the closed current loop is poorly measured below 10 rad/s
        cells = line.split(",")
        if cells[0] == "current_closed" and float(cells[1]) < 10:
            cells[4] = "0.1"
            lines[k] = ",".join(cells)
    path = tmp_path / "edge.csv"
    path.write_text("\n".join(lines) + "\n")
    measured = read_frf(path, 0.9)
    assert measured["current_closed"].band_rad_s == (1.0, 1200.0)  # the file's band, not the kept points'
    assert measured["current_closed"].frequency_rad_s[0] > 10
    # the current rows' G' tends to 1/C there: 0.050 degree, the interpolation's own (measured)
    assert _max_diff_deg(auto_schedules(CFG, measured=measured), auto_schedules(CFG)) < 0.2
    with pytest.raises(InputError, match="loop speed_plant has 0 points with coherence >= 0.95"):
        read_frf(path.write_text(path.read_text().replace(",0.99,", ",0.1,")) and path, 0.95)
