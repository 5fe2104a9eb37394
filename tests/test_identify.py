"""`mprc identify` on synthetic logs of a known loop at 20 dB SNR, and its bad inputs."""

import csv
import json
import math

import numpy as np
import pytest

from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.identify import IDENTIFY_FILES
from mprc.analysis.plant_fit import static_friction
from mprc.cli import main
from mprc.config import preset

RATE_HZ = 1000.0
T = 1 / RATE_HZ
CFG = preset("corrected")
J, B, K_T = 0.028, 2e-3, CFG["motor.K_T_Nm_per_A"]
DELAY = 2  # samples of the speed measurement
WB = 3000.0  # current-loop bandwidth [rad/s]


def true_speed_per_current(w):
    """omega_meas / iq of the synthetic plant (ZOH, measurement delay) at w [rad/s]."""
    z = np.exp(1j * w * T)
    c = math.exp(-B * T / J)
    return K_T * (1 - c) / B / (z - c) * z**-DELAY


def synthetic(path, seconds=30.0, amplitude_A=0.3, snr_db=20.0, seed=0, columns=None, omega_ref=1.0):
    """A closed speed loop at 1 kHz with white-noise excitation at iq_ref, sensor noise at SNR."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE_HZ)
    r = amplitude_A * rng.standard_normal(n)
    a = math.exp(-WB * T)
    c = math.exp(-B * T / J)
    kp = 100 * J / K_T  # crossover near 100 rad/s
    ki = 20 * kp
    w = np.zeros(n)
    iq = np.zeros(n)
    iq_ref = np.zeros(n)
    w_meas = np.zeros(n)
    integ = 0.0
    w[0] = omega_ref
    bias = B * omega_ref / K_T
    for k in range(n - 1):
        e = omega_ref - w_meas[k]
        integ += ki * T * e
        iq_ref[k] = bias + kp * e + integ + r[k]
        iq[k + 1] = a * iq[k] + (1 - a) * iq_ref[k]
        w[k + 1] = c * w[k] + K_T * (1 - c) / B * iq[k]
        w_meas[k + 1] = w[max(k + 1 - DELAY, 0)]
    iq_ref[-1] = iq_ref[-2]
    dw = w_meas - w_meas.mean()
    noise = rng.standard_normal(n) * np.std(dw) * 10 ** (-snr_db / 20)
    t = np.arange(n) * T
    data = {
        "t_s": t,
        "excitation": r,
        "omega_meas_rad_s": w_meas + noise,
        "i_q_A": iq,
        "i_q_ref_A": iq_ref,
        "omega_ref_rad_s": np.full(n, omega_ref),
        "theta_rad": np.cumsum(w) * T,
    }
    names = list(data) if columns is None else columns
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(names)
        out.writerows(np.column_stack([data[c] for c in names]).tolist())
    return path


def true_g_prime(w):
    """G' = omega_meas / r of the synthetic loop at w [rad/s]."""
    z = np.exp(1j * w * T)
    a = math.exp(-WB * T)
    kp = 100 * J / K_T
    P = (1 - a) / (z - a) * true_speed_per_current(w)
    Gv = kp + 20 * kp * T * z / (z - 1)
    return P / (1 + Gv * P)


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    folder = tmp_path_factory.mktemp("identify")
    log = synthetic(folder / "run.csv")  # the excitation held over each 1 kHz sample
    args = ["identify", str(log), "--preset", "corrected", "--excitation-hold", "log-sample"]
    assert main([*args, "--out", str(folder / "out")]) == 0
    return folder / "out"


def test_g_prime_at_the_resonators_within_half_a_db_and_two_degrees(identified):
    result = json.loads((identified / "identify.json").read_text())
    assert result["resonators"]
    for name, point in result["resonators"].items():
        H = true_g_prime(point["frequency_rad_s"])
        assert abs(20 * math.log10(point["gain"] / abs(H))) < 0.1, name  # measured: < 0.05 dB
        phase_err = math.remainder(point["phase_rad"] - np.angle(H), 2 * math.pi)
        assert abs(math.degrees(phase_err)) < 1.0, name  # measured: < 0.3 deg
        assert point["coherence"] > 0.99 and 0 < point["phase_ci_rad"] < math.radians(2)


def test_inertia_and_delay_fitted(identified):
    p = json.loads((identified / "identify.json").read_text())["parameters"]
    assert abs(p["gimbal.J_kgm2"]["value"] / J - 1) < 0.01  # measured: 0.03 %
    assert abs(p["delay_s"]["value"] - DELAY * T) < 5e-5
    toml = (identified / "identified.toml").read_text()
    assert f"J_kgm2 = {p['gimbal.J_kgm2']['value']!r}  # identified, +- " in toml


def test_frf_csv_columns_and_loops(identified):
    with open(identified / "frf.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == [
        "loop", "frequency_rad_s", "gain", "phase_rad", "coherence", "gain_ci_low", "gain_ci_high", "phase_ci_rad"
    ]  # fmt: skip
    assert {r[0] for r in rows[1:]} == {"speed_plant", "current_closed"}
    for r in rows[1:]:
        gain, low, high = float(r[2]), float(r[5]), float(r[6])
        assert low <= gain <= high


@pytest.mark.parametrize(
    "kwargs, args, message",
    [
        (
            dict(columns=["t_s", "omega_meas_rad_s", "i_q_A", "i_q_ref_A"]),
            [],
            r"no 'excitation' channel \(the excitation\)",
        ),
        (
            dict(columns=["t_s", "excitation", "i_q_A", "i_q_ref_A"]),
            [],
            r"no 'omega_meas_rad_s' channel \(the response\)",
        ),
        (dict(snr_db=-25.0), [], r"coherence of G' is below --min-coherence 0.9 at .*60 rad/s"),
        (dict(amplitude_A=3.0), [], r"at the current limit speed.i_q_max_A = 3 A for \d+\.\d % of the run"),
        (dict(), ["--segment-s", "0.005"], r"band .* misses the resonator"),
    ],
)
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, capsys, kwargs, args, message):
    log = synthetic(tmp_path / "run.csv", seconds=4.0, **kwargs)
    out = tmp_path / "out"
    assert main(["identify", str(log), "--preset", "corrected", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    import re

    assert re.search(message, err), err
    assert not out.exists()


SPEC = "chirp:at=current_ref,amplitude=0.3,band=30-600,duration=2.5,start=0.5"


def simulate(folder, fmt, spec=SPEC):
    """A 3 s run of the corrected preset with ``spec`` added, recorded every tick (20 kHz)."""
    args = ["simulate", "--duration", "3", "--excite", spec, "--format", fmt, "--allow-unsettled"]
    assert main([*args, "--out", str(folder)]) == 0
    return folder / f"timeseries.{fmt}"


@pytest.fixture(scope="module")
def simulated_run(tmp_path_factory):
    return simulate(tmp_path_factory.mktemp("simulated"), "parquet")


def test_simulated_csv_log_without_metadata(tmp_path, capsys):
    """The same run as CSV (no metadata: the window where the excitation is not zero, the band from its
    power, --preset): G' within 0.5 dB and 3 deg (measured 0.05 dB and 2.0 deg)."""
    log = simulate(tmp_path / "run", "csv")
    assert (
        main(
            [
                "identify",
                str(log),
                "--preset",
                "corrected",
                "--segment-s",
                "1",
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 0
    )
    assert "(where it is not zero) is used" in capsys.readouterr().out
    result = json.loads((tmp_path / "out" / "identify.json").read_text())
    assert {p["frequency_rad_s"] for p in result["resonators"].values()} == {60.0, 120.0}
    for name, p in result["resonators"].items():
        gain_db = 20 * math.log10(p["gain"] / p["model_gain"])
        phase_deg = math.degrees(math.remainder(p["phase_rad"] - p["model_phase_rad"], 2 * math.pi))
        assert abs(gain_db) < 0.5 and abs(phase_deg) < 3.0, (name, gain_db, phase_deg)


def test_a_speed_rate_csv_log_g_prime_within_two_degrees_to_600_rad_s(tmp_path, capsys):
    """A 1 kHz CSV log (no metadata) holds one sample per speed period of an excitation generated every
    20 kHz tick: each is replaced by the excitation's mean over its ticks, so G' has no lead of half a
    speed period. 4 s chirp 30-1000 rad/s, 0.5 s segments: arg G' within 2 deg of the model from 100
    to 600 rad/s (measured 1.9 deg; taken as held, as --excitation-hold log-sample does: 16.7 deg)."""
    spec = "chirp:at=current_ref,amplitude=0.45,band=30-1000,duration=4,start=0.5"
    args = ["simulate", "--speed", "1", "--duration", "4.5", "--excite", spec, "--record-every", "20"]
    assert main([*args, "--allow-unsettled", "--out", str(tmp_path / "run")]) == 0
    log = str(tmp_path / "run" / "timeseries.csv")
    args = ["identify", log, "--preset", "corrected", "--min-coherence", "0.01", "--segment-s", "0.5"]
    assert main([*args, "--phase-margin-deg", "90", "--out", str(tmp_path / "out")]) == 0
    assert "each sample replaced by its mean over its 20 ticks" in capsys.readouterr().out
    with open(tmp_path / "out" / "frf.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["loop"] == "speed_plant"]
    w = np.array([float(r["frequency_rad_s"]) for r in rows])
    phase = np.array([float(r["phase_rad"]) for r in rows])
    inside = (w >= 100) & (w <= 600)
    model = DiscreteLoop(CFG, 1.0, 0.0).speed_prime(w[inside])
    error_deg = np.degrees(np.angle(np.exp(1j * phase[inside]) / model))
    assert np.max(np.abs(error_deg)) < 2.0, dict(zip(w[inside].round(), error_deg.round(1)))


def test_an_excitation_at_the_speed_reference_is_refused(tmp_path, capsys):
    log = simulate(
        tmp_path / "run", "parquet", SPEC.replace("current_ref", "speed_ref").replace("0.3", "0.05")
    )
    out = tmp_path / "out"
    assert main(["identify", str(log), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "excitation is added at speed_ref" in err
    assert not out.exists()


def test_simulated_run_g_prime_against_the_model(simulated_run, tmp_path, capsys):
    """The recorded excitation channel, the metadata's window and band, the speed instants: G' at the
    resonators within 0.5 dB and 3 deg of the simulator's own plant (2.5 s of chirp, 1 s segments;
    measured 0.06 dB and 1.7 deg)."""
    out = tmp_path / "out"
    assert main(["identify", str(simulated_run), "--segment-s", "1", "--out", str(out)]) == 0
    notes = capsys.readouterr().out
    assert "window 0.5 to 3 s" in notes and "speed instants" in notes
    result = json.loads((out / "identify.json").read_text())
    assert {p["frequency_rad_s"] for p in result["resonators"].values()} == {60.0, 120.0}
    for name, p in result["resonators"].items():
        gain_db = 20 * math.log10(p["gain"] / p["model_gain"])
        phase_deg = math.degrees(math.remainder(p["phase_rad"] - p["model_phase_rad"], 2 * math.pi))
        assert abs(gain_db) < 0.5 and abs(phase_deg) < 3.0, (name, gain_db, phase_deg)
        assert p["coherence"] > 0.95
    assert (
        abs(result["parameters"]["gimbal.J_kgm2"]["value"] / CFG["gimbal.J_kgm2"] - 1) < 0.03
    )  # measured 2.0 %
    assert "not identified from a dynamic excitation" in result["parameters"]["gimbal.B_Nms_per_rad"]["note"]
    (cogging,) = [r for r in result["ripple"] if r["table"] == "cogging n = 1"]
    # the preset's cogging row: 1.13 N m at phase 0; measured 1.133 N m at 0.047 rad
    assert abs(cogging["torque_Nm"] / 1.13 - 1) < 0.05 and abs(cogging["torque_phase_rad"]) < 0.2
    toml = (out / "identified.toml").read_text()
    assert f"T_Nm = {cogging['torque_Nm']!r}  # identified from the speed's ripple, +- " in toml
    assert "B_Nms_per_rad = 0.001  # not identified: " in toml


def test_a_phase_interval_wider_than_the_margin_writes_and_exits_1(tmp_path, capsys):
    log = synthetic(tmp_path / "run.csv", seconds=4.0)
    out = tmp_path / "out"
    assert (
        main(["identify", str(log), "--preset", "corrected", "--out", str(out), "--phase-margin-deg", "0.5"])
        == 1
    )
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1].startswith("mprc identify: warning: the phase interval exceeds 0.5 deg at 60 rad/s (+-")
    assert sorted(p.name for p in out.iterdir()) == sorted(IDENTIFY_FILES)


def test_static_friction_from_speed_plateaus():
    rng = np.random.default_rng(1)
    ref = np.repeat([1.0, 2.0, 4.0], 4000)
    omega = ref + 0.01 * rng.standard_normal(ref.size)
    iq = (1e-3 * omega + 0.02) / K_T + 0.01 * rng.standard_normal(ref.size)
    fit = static_friction(ref, omega, iq, K_T)
    assert fit["plateaus"] == 3
    for key, true in (("B_Nms_per_rad", 1e-3), ("T_coulomb_Nm", 0.02)):
        e = fit[key]
        assert abs(e.value - true) < 3 * e.std and e.std < 0.3 * true, key
    assert static_friction(np.ones(12000), omega, iq, K_T) is None  # one speed: B and T_c unknown


def test_friction_from_the_speed_plateaus_of_a_simulated_run(tmp_path):
    """Speed steps 1 then 2 rad/s, the chirp during the first: B and T_c by the static balance over the
    plateaus outside the excitation, the cogging tracked out (preset 1e-3 N m s/rad and 0.02 N m;
    measured 1.019e-3 +- 0.29e-3 and 0.0200 +- 0.0005: B within 3 % with the flux harmonics' torque on
    the current's ripple counted; K_T i_q alone gives 1.12e-3, 12 % high)."""
    args = [
        "simulate",
        "--duration",
        "4",
        "--speed",
        "steps:0=1,2=2",
        "--allow-unsettled",
        "--format",
        "parquet",
    ]
    spec = "chirp:at=current_ref,amplitude=0.3,band=30-600,duration=1.5,start=0.3"
    assert main([*args, "--excite", spec, "--out", str(tmp_path / "run")]) == 0
    out = tmp_path / "out"
    assert (
        main(
            [
                "identify",
                str(tmp_path / "run" / "timeseries.parquet"),
                "--segment-s",
                "0.5",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    p = json.loads((out / "identify.json").read_text())["parameters"]
    B, T_c = p["gimbal.B_Nms_per_rad"], p["gimbal.T_coulomb_Nm"]
    assert abs(B["value"] / 1e-3 - 1) < 0.03 and B["std"] < 0.5e-3
    assert abs(T_c["value"] / 0.02 - 1) < 0.05 and T_c["std"] < 1e-3
    assert "T_coulomb_Nm = " in (out / "identified.toml").read_text()
    assert "note" not in B
