"""Tests of mprc.analysis.spectrum_peaks (amplitude spectra and their significant lines) and
mprc.analysis.attribution (each line's likely cause from the configuration)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mprc import Scenario, simulate
from mprc.analysis.attribution import attribute_frequency, attribute_order, candidate_causes
from mprc.analysis.spectrum_peaks import amplitude_spectrum, order_spectrum, significant_peaks
from mprc.config import preset
from mprc.errors import InputError

RATE_HZ = 20000.0
T_S = np.arange(20000) / RATE_HZ  # 1 s: FFT lines 2 pi rad/s apart
LINE_RAD_S = 2 * math.pi
OFFSETS = np.linspace(0.0, 0.5, 11)  # of a line: on a line, between two, and between


def _reading(offset: float, **spectrum) -> tuple[float, float, float]:
    """A sinusoid of amplitude 0.7 at (100 + offset) FFT lines: its spectrum's largest point near it,
    and the first peak's amplitude and position [rad/s] (the sinusoid's frequency subtracted)."""
    w0 = (100 + offset) * LINE_RAD_S
    w, a = amplitude_spectrum(T_S, 0.7 * np.sin(w0 * T_S + 0.4), **spectrum)
    peak = significant_peaks(w, a)[0]
    return float(a[np.abs(w - w0) < 2 * LINE_RAD_S].max()), peak.amplitude, peak.position - w0


def test_amplitude_spectrum_reads_a_sinusoid_between_lines():
    """A sinusoid of amplitude A between two FFT lines reads A within 0.5 % at the spectrum's
    largest point (measured: 0.38 % at worst, half a line off; Blackman-Harris padded 4 times) and
    within 1e-4 at the interpolated peak (measured 1e-5, its position within 1e-4 of a line). Fails
    with Hann and no padding: measured 15.1 % low half a line off (its scalloping), 3.8 % interpolated."""
    readings = np.array([_reading(d) for d in OFFSETS])
    assert np.max(np.abs(readings[:, 0] / 0.7 - 1)) < 0.005
    assert np.max(np.abs(readings[:, 1] / 0.7 - 1)) < 1e-4
    assert np.max(np.abs(readings[:, 2])) < 1e-4 * LINE_RAD_S
    hann = np.array([_reading(d, window="hann", zero_pad=1) for d in OFFSETS])
    assert np.max(np.abs(hann[:, 0] / 0.7 - 1)) > 0.15
    assert np.max(np.abs(hann[:, 1] / 0.7 - 1)) > 0.03


def test_amplitude_spectrum_resamples_jittered_times_and_rejects_bad_input():
    """Time stamps jittered by 20 % of a sample are interpolated onto a uniform grid: the peak reads
    within 1e-3 (measured 8e-5) at its frequency within 1e-3 rad/s (measured 1e-4)."""
    rng = np.random.default_rng(0)
    t = T_S + rng.uniform(-0.2, 0.2, T_S.size) / RATE_HZ
    w0 = 2 * math.pi * 100.37
    peak = significant_peaks(*amplitude_spectrum(t, 0.7 * np.sin(w0 * t)))[0]
    assert peak.amplitude == pytest.approx(0.7, rel=1e-3)
    assert peak.position == pytest.approx(w0, abs=1e-3)
    with pytest.raises(InputError, match=r"t_s\[2\] = 0 does not increase"):
        amplitude_spectrum([0, 1, 0, 3, 4, 5, 6, 7], np.zeros(8))
    with pytest.raises(InputError, match="window = 'nope' is invalid"):
        amplitude_spectrum(T_S, T_S, window="nope")
    with pytest.raises(InputError, match=r"x\[1\] is nan"):
        amplitude_spectrum(T_S[:8], [0, math.nan, 0, 0, 0, 0, 0, 0])


def test_order_spectrum_puts_an_angle_periodic_line_at_its_order():
    """A component of order 60 of an angle whose speed varies by +-30 % is one line at order 60 in
    the order spectrum (measured: within 1e-4 in order and in amplitude)."""
    theta = 2 * math.pi * 5 * T_S + 0.3 * 5 * np.sin(2 * math.pi * T_S)  # 5 turns, speed +-30 %
    peak = significant_peaks(*order_spectrum(theta, 0.4 * np.sin(60 * theta)))[0]
    assert peak.position == pytest.approx(60, abs=1e-3)
    assert peak.amplitude == pytest.approx(0.4, rel=1e-3)
    backwards = significant_peaks(*order_spectrum(-theta, 0.4 * np.sin(60 * theta)))[0]
    assert backwards.position == pytest.approx(60, abs=1e-3)


COMPONENTS = [(150.0, 1.0), (400.0, 0.5), (1234.5, 0.2)]  # (rad/s, amplitude)


def _noisy(seed: int, floor_below_dB: float = 40.0) -> np.ndarray:
    """The components with white noise whose spectrum's median is ``floor_below_dB`` under the
    smallest component."""
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal(T_S.size)
    median = np.median(amplitude_spectrum(T_S, noise)[1])
    scale = COMPONENTS[-1][1] * 10 ** (-floor_below_dB / 20) / median
    return sum(a * np.sin(w * T_S + 1.0) for w, a in COMPONENTS) + scale * noise


def test_significant_peaks_finds_the_sinusoids_and_no_noise():
    """Three sinusoids over a white-noise floor 40 dB under the smallest: exactly those three, by
    amplitude, in 5 noise draws (measured: 3 each, 38.6 to 54.2 dB prominent). Fails at a 10 dB threshold: 12 to 29 lines, the
    noise's (white noise's spectrum exceeds its median by 10 dB in 1e-3 of its points)."""
    for seed in range(5):
        w, a = amplitude_spectrum(T_S, _noisy(seed))
        peaks = significant_peaks(w, a, max_peaks=100)
        assert [round(p.position, 1) for p in peaks] == [c[0] for c in COMPONENTS]
        for p, (_, amplitude) in zip(peaks, COMPONENTS):
            assert p.amplitude == pytest.approx(amplitude, rel=0.01)
            assert p.prominence_dB > 35
        assert len(significant_peaks(w, a, max_peaks=100, min_prominence_dB=10.0)) > 10
    w, a = amplitude_spectrum(T_S, _noisy(0))
    assert len(significant_peaks(w, a, max_peaks=2)) == 2
    assert [p.position for p in significant_peaks(w, a, min_position=200.0)][0] == pytest.approx(
        400.0, abs=0.01
    )


def test_significant_peaks_leaves_out_a_strong_lines_sidelobes():
    """One line 120 dB over the noise: one peak (measured: its prominence 118 dB). Without the dynamic
    range limit the window's sidelobes 6.5 lines either side (93 dB down) are taken for two more."""
    rng = np.random.default_rng(0)
    w, a = amplitude_spectrum(T_S, np.sin(2 * math.pi * 100.37 * T_S) + 1e-7 * rng.standard_normal(T_S.size))
    assert len(significant_peaks(w, a)) == 1
    assert len(significant_peaks(w, a, dynamic_range_dB=200.0)) == 3


CORRECTED = preset("corrected")  # p = 10, 60 slots: Nco = 60 = 6p
SMALL = CORRECTED.replace(  # p = 4, 9 slots: Nco = lcm(8, 9) = 72; flux at 24, 48; a load row; 2 Omega
    {
        "motor.pole_pairs": 4,
        "motor.slots": 9,
        "cogging": [{"n": 1, "T_Nm": 0.1}, {"n": 2, "T_Nm": 0.05}],
        "flux": [{"order": 6, "psi_d_Wb": 1e-3}, {"order": 12, "psi_q_Wb": 5e-4}],
        "load": [{"order": 2, "T_Nm": 0.3}],
        "rotor_torque": [{"order": 2, "T_Nm": 0.01}],
    }
)
OMEGA, ROTOR = 1.5, 1047.2  # rad/s


@pytest.mark.parametrize(
    "cfg, order, row, kind",
    [
        (CORRECTED, 60, "cogging[1]", "cogging"),
        (CORRECTED, 120, "flux[2]", "flux"),
        (SMALL, 72, "cogging[1]", "cogging"),
        (SMALL, 144, "cogging[2]", "cogging"),
        (SMALL, 24, "flux[1]", "flux"),
        (SMALL, 48, "flux[2]", "flux"),
        (SMALL, 2, "load[1]", "load"),
    ],
)
def test_each_configured_row_gets_its_line(cfg, order, row, kind):
    """Each configured row's frequency, 1 % off (within rel_tol = 2 %), is attributed to its row;
    its order spectrum's line (`attribute_order`) too."""
    cause = attribute_frequency(1.01 * order * OMEGA, OMEGA, ROTOR, cfg)
    assert (cause.row, cause.kind, cause.configured, cause.order) == (row, kind, True, order)
    assert attribute_order(0.99 * order, cfg).row == row


def test_rotor_lines_get_the_unbalance_and_the_rotor_torque_rows():
    for cfg, rows in (
        (CORRECTED, ["rotor.JrAr_kgm2", None]),
        (SMALL, ["rotor.JrAr_kgm2", "rotor_torque[1]"]),
    ):
        causes = [attribute_frequency(m * ROTOR, OMEGA, ROTOR, cfg) for m in (1, 2)]
        assert [c.row for c in causes] == rows
        assert [c.kind for c in causes] == ["rotor", "rotor"]
        assert causes[0].label == "rotor, Omega"
    assert (
        "add a [[rotor_torque]] row of order 2"
        in attribute_frequency(2 * ROTOR, OMEGA, ROTOR, CORRECTED).label
    )


def test_sensor_lines_are_candidates_that_no_row_models():
    for cfg, p in ((CORRECTED, 10), (SMALL, 4)):
        causes = [attribute_frequency(k * p * OMEGA, OMEGA, ROTOR, cfg) for k in (1, 2)]
        assert [(c.kind, c.row, c.configured, c.order) for c in causes] == [
            ("sensor", None, False, p),
            ("sensor", None, False, 2 * p),
        ]
        assert causes[0].label == (
            f"sensor, 1x electrical ({p} omega), not modelled: no configuration row models sensor errors"
        )


def test_coincident_causes_are_named_together():
    """The paper's motor has Nco = 6p: cogging's first harmonic and the 6th electrical flux harmonic
    are both at 60 omega; at 120 omega the configured flux row comes before the unconfigured 2 Nco."""
    at60 = attribute_frequency(60 * OMEGA, OMEGA, ROTOR, CORRECTED)
    assert (at60.label, at60.kind, at60.row) == (
        "cogging, 1 Nco, and flux, 6p (60 omega)",
        "cogging",
        "cogging[1]",
    )
    at120 = attribute_frequency(120 * OMEGA, OMEGA, ROTOR, CORRECTED)
    assert (at120.label, at120.kind, at120.row) == (
        "flux, 12p, and cogging, 2 Nco (120 omega)",
        "flux",
        "flux[2]",
    )
    at180 = attribute_frequency(180 * OMEGA, OMEGA, ROTOR, CORRECTED)
    assert (at180.kind, at180.row, at180.configured) == ("cogging", None, False)
    assert at180.label == "cogging, 3 Nco (180 omega), not modelled: add a [[cogging]] row with n = 3"


def test_unexplained_and_near_miss_lines_are_unknown():
    """A line at 37.2 omega is no candidate's; lines 3 % off a candidate (beyond rel_tol = 2 %) are
    unknown, and within a rel_tol of 4 % explained."""
    cause = attribute_frequency(37.2 * OMEGA, OMEGA, 0.0, CORRECTED)
    assert (cause.kind, cause.label, cause.row, cause.configured) == (
        "unknown",
        "unknown: no configured row at 37.2 omega",
        None,
        False,
    )
    assert cause.order == pytest.approx(37.2)
    for cfg, order in ((CORRECTED, 60), (CORRECTED, 10), (SMALL, 72), (SMALL, 2)):
        for side in (0.97, 1.03):
            assert attribute_frequency(side * order * OMEGA, OMEGA, 0.0, cfg).kind == "unknown"
            assert attribute_frequency(side * order * OMEGA, OMEGA, 0.0, cfg, rel_tol=0.04).kind != "unknown"
    assert attribute_frequency(1.03 * ROTOR, 0.0, ROTOR, CORRECTED).kind == "unknown"


def test_zero_speed_leaves_the_rotor_orders_only():
    assert attribute_frequency(ROTOR, 0.0, ROTOR, CORRECTED).row == "rotor.JrAr_kgm2"
    cause = attribute_frequency(60.0, 0.0, 0.0, CORRECTED)
    assert (cause.kind, cause.label, cause.order) == (
        "unknown",
        "unknown: no configured row at 60 rad/s",
        None,
    )


def test_candidate_causes_lists_rows_first_each_once():
    causes = candidate_causes(SMALL)
    rows = [c.row for _, _, c in causes if c.configured]
    assert rows == [
        "cogging[1]",
        "cogging[2]",
        "flux[1]",
        "flux[2]",
        "load[1]",
        "rotor.JrAr_kgm2",
        "rotor_torque[1]",
    ]
    assert all(c.configured for _, _, c in causes[: len(rows)])
    keys = [(angle, c.kind, order) for angle, order, c in causes]
    assert len(keys) == len(set(keys))
    assert ("mechanical", "cogging", 12 * 72.0) in keys and ("mechanical", "cogging", 13 * 72.0) not in keys


@pytest.fixture(scope="module")
def corrected_run():
    """The corrected preset at 1 rad/s, rotor at 1047.2 rad/s, PI only, 4 s; its steady 1 to 4 s."""
    r = simulate(CORRECTED, Scenario(duration_s=4, speed_ref=1.0, rotor_speed=1047.2))
    m = r.t_s >= 1.0
    return r.t_s[m], r["omega_rad_s"][m], float(np.mean(r["omega_rad_s"][m])), 1047.2


def test_a_simulated_runs_lines_are_its_cogging_flux_and_rotor(corrected_run):
    """The 20 strongest lines of the simulated speed are explained (measured: of the 50 strongest,
    49; the 50th, at 13 Nco, 3.3e-5 rad/s, 52 dB under the largest, is unknown): Omega (1.314e-2
    rad/s, the fit's 1.3142e-2), 60 omega (7.140e-3, the fit's 7.1407e-3) and 120 omega are the
    configured rows, 180 and 240 omega the cogging's higher multiples, the rest the rotor's sidebands
    Omega +- n 60 omega and the speed loop's images 2 pi 1000 rad/s +- Omega."""
    t, omega, mean_omega, rotor = corrected_run
    peaks = significant_peaks(*amplitude_spectrum(t, omega))
    causes = [attribute_frequency(p.position, mean_omega, rotor, CORRECTED) for p in peaks]
    assert len(peaks) == 20
    assert [c.kind for c in causes if c.kind not in ("cogging", "flux", "rotor")] == []
    assert [(c.row, round(p.position, 1)) for p, c in zip(peaks, causes)][:2] == [
        ("rotor.JrAr_kgm2", 1047.2),
        ("cogging[1]", 60.0),
    ]
    assert peaks[0].amplitude == pytest.approx(1.3142e-2, rel=1e-3)
    assert peaks[1].amplitude == pytest.approx(7.1407e-3, rel=1e-3)
    labels = {round(p.position): c.label for p, c in zip(peaks, causes)}
    assert labels[120] == "flux, 12p, and cogging, 2 Nco (120 omega)"
    assert labels[987] == "sideband Omega - 60 omega: rotor, Omega, with cogging, 1 Nco, and flux, 6p"
    assert labels[5236] == "image at the speed loop's 1000 Hz - rotor, Omega"
    flux_off = CORRECTED.replace({"flux": [], "cogging": []})  # without the rows: named, with the row to add
    unmodelled = attribute_frequency(peaks[1].position, mean_omega, rotor, flux_off)
    assert (
        unmodelled.label
        == "cogging, 1 Nco, and flux, 6p (60 omega), not modelled: add a [[cogging]] row with n = 1"
    )


def test_order_lines_have_no_speed_loop_images_and_bad_input_is_refused():
    """6223.2 rad/s at 1 rad/s is the speed loop's image 2 pi 1000 - 60 of the cogging; order 6223.2
    of an order spectrum is no image (the angle has no sampling rate)."""
    image = attribute_frequency(2 * math.pi * 1000 - 60, 1.0, 0.0, CORRECTED)
    assert (image.kind, image.row) == ("cogging", "cogging[1]")
    assert image.label == "image at the speed loop's 1000 Hz - cogging, 1 Nco, and flux, 6p (60 omega)"
    assert attribute_order(2 * math.pi * 1000 - 60, CORRECTED).kind == "unknown"
    with pytest.raises(InputError, match=r"rel_tol = 0 is invalid: expected a number in \(0, 0.25\]"):
        attribute_frequency(60.0, 1.0, 0.0, CORRECTED, rel_tol=0)
    with pytest.raises(InputError, match="omega_rad_s = nan is invalid"):
        attribute_frequency(60.0, math.nan, 0.0, CORRECTED)
