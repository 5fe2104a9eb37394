"""`mprc identify` on synthetic logs of a known loop at 20 dB SNR, and its bad inputs."""

import csv
import json
import math

import numpy as np
import pytest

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
        "excitation_A": r,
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
    log = synthetic(folder / "run.csv")
    assert main(["identify", str(log), "--preset", "corrected", "--out", str(folder / "out")]) == 0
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
            r"no 'excitation_A' channel \(the excitation\)",
        ),
        (
            dict(columns=["t_s", "excitation_A", "i_q_A", "i_q_ref_A"]),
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
