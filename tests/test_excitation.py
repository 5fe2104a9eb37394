"""The excitation generator (mprc/excitation.h), its twin, mprc.excitation.Excitation and its injection
by the simulation kernel."""

import ctypes as C
import math

import numpy as np
import pytest

from mprc.config import Config
from mprc.errors import InputError
from mprc.excitation import Excitation, KIND_CODES
from mprc.reference.excitation import Generator, status
from mprc.sim.binding import core
from mprc.sim.run import run_scenario
from mprc.sim.scenario import Scenario

TS = 5e-5
BASE = dict(
    amplitude=0.5, f_low_rad_s=30.0, f_high_rad_s=3000.0, duration_s=0.5, ts_s=TS, points_per_decade=5,
    settle_periods=2, dwell_periods=3, prbs_order=10, prbs_divider=2, n_lines=8,
)  # fmt: skip


def c_samples(p: dict, n: int, precision: str = "double") -> np.ndarray:
    k = core(precision)
    params = k.ExcitationParams()
    for name, value in p.items():
        setattr(params, name, value)
    state = C.create_string_buffer(k.layout["mprc_excitation"][None][1])
    assert k.lib.mprc_excitation_init(state, C.byref(params)) == 0
    return np.array([k.lib.mprc_excitation_step(state) for _ in range(n)])


def c_status(p: dict) -> int:
    k = core("double")
    params = k.ExcitationParams()
    for name, value in p.items():
        setattr(params, name, value)
    return k.lib.mprc_excitation_init(
        C.create_string_buffer(k.layout["mprc_excitation"][None][1]), C.byref(params)
    )


def params(kind: str, **kw) -> dict:
    return {**BASE, "kind": KIND_CODES[kind], **({"duration_s": 8.0} if kind == "stepped-sine" else {}), **kw}


@pytest.mark.parametrize("kind", ["stepped-sine", "chirp", "prbs", "multisine"])
def test_the_twin_equals_the_c_double_build_and_float_is_close(kind):
    p = params(kind)
    n = int(round(p["duration_s"] / TS))
    c = c_samples(p, n + 5)
    assert np.array_equal(c, np.array(Generator(p).samples(n + 5)))
    assert not c[n:].any()  # 0 after the duration
    # measured: 6.2e-6 (stepped), 1.3e-5 (chirp), 0 (prbs), 4.7e-6 (multisine) of amplitude 0.5
    assert np.abs(c_samples(p, n + 5, "float") - c).max() <= 2e-5


def band_share(x: np.ndarray, lo: float, hi: float) -> float:
    f = np.fft.rfftfreq(x.size, TS) * 2 * np.pi
    power = np.abs(np.fft.rfft(x)) ** 2
    return power[(f >= lo) & (f <= hi)].sum() / power.sum()


@pytest.mark.parametrize("kind", ["chirp", "multisine"])
def test_the_sweeps_put_their_power_in_the_band_at_the_asked_peak(kind):
    p = params(kind, duration_s=5.0)
    x = c_samples(p, int(round(p["duration_s"] / TS)))
    assert band_share(x, 0.9 * p["f_low_rad_s"], 1.1 * p["f_high_rad_s"]) > 0.95
    peak = np.abs(x).max()
    assert peak <= p["amplitude"] * (1 + 1e-12)
    if kind == "chirp":
        assert peak > 0.999 * p["amplitude"]


def test_the_prbs_is_plus_minus_amplitude_with_90_percent_below_its_clock():
    p = params("prbs", duration_s=1.0)
    x = c_samples(p, int(round(p["duration_s"] / TS)))
    assert set(np.unique(x)) == {-0.5, 0.5}
    w_clock = 2 * np.pi / (p["prbs_divider"] * TS)
    assert band_share(x, 0.0, w_clock) > 0.89  # sinc^2: 90.3 % below the first null


@pytest.mark.parametrize("order", range(2, 17))
def test_the_prbs_register_has_maximal_length(order):
    p = params("prbs", prbs_order=order, prbs_divider=1, duration_s=TS * (2 ** (order + 1)))
    x = c_samples(p, 2 * (2**order - 1))
    period = 2**order - 1
    assert np.array_equal(x[:period], x[period:])
    assert all(not np.array_equal(x[:period], np.roll(x[:period], d)) for d in (1, period // 2))


def test_the_stepped_sine_steps_at_the_stated_frequencies():
    exc = Excitation("stepped-sine", "current_ref", 0.5, (30.0, 3000.0), 8.0, points_per_decade=5,
                     settle_periods=2, dwell_periods=3)  # fmt: skip
    lines = exc.lines_rad_s(TS)
    assert np.allclose(lines, 30.0 * 10 ** (np.arange(11) / 5), rtol=1e-12)
    p = exc.c_params(TS)
    x = c_samples(p, int(round(8.0 / TS)))
    # the first step: 5 periods of 30 rad/s from phase 0, up to the increment's rounding (half of
    # 2^-32 turn a sample: 2.4e-6 rad over the step's m samples, amplitude 0.5)
    m = math.ceil(5 * 2 * np.pi / (30.0 * TS))
    t = np.arange(m) * TS
    assert np.abs(x[:m] - 0.5 * np.sin(30.0 * t)).max() < 0.5 * np.pi * m / 2**32
    assert abs(x[m]) < 1e-9 and x[m + 1] > 0  # the second step starts from phase 0


def test_the_chirp_frequency_is_log_linear_and_its_float_phase_holds_over_60_s():
    p = params("chirp", duration_s=60.0, f_low_rad_s=10.0, f_high_rad_s=3000.0, amplitude=1.0)
    n = int(round(60.0 / TS))
    x = c_samples(p, n, "float")
    t = np.arange(n) * TS
    k = np.log(300.0) / 60.0
    # the phase of the definition, phi[n+1] = phi[n] + w(n Ts) Ts, w(t) = 10 e^{kt}, in double
    phase = np.concatenate([[0.0], np.cumsum(10.0 * np.exp(k * t[:-1]) * TS)])
    err = np.abs(x - np.sin(phase))
    # the float build's error after 60 s: its increments' rounding (w in float: 2^-24 relative)
    # summed; measured 7.5e-4 in the last second (the double build: 2.7e-7)
    assert err[-20000:].max() < 0.002


def test_a_constant_sine_keeps_its_phase_in_float_over_60_s_at_20_kHz():
    p = params(
        "multisine", n_lines=1, f_low_rad_s=1000.0, f_high_rad_s=1000.0, duration_s=60.0, amplitude=1.0
    )
    n = int(round(60.0 / TS))
    x = c_samples(p, n, "float")[-2000:]
    f = np.float32  # the float build's increment (its frequency, 2^-24 relative), then summed exactly
    inc = int(f(f(1000.0) * f(TS)) * (f(2**32) / f(2 * np.pi)) + f(0.5))
    t = np.arange(n - 2000, n)
    exact = np.sin(2 * np.pi * ((inc * t) % 2**32) / 2**32)
    assert np.abs(x - exact).max() < 1e-6


@pytest.mark.parametrize(
    "field, value",
    [("ts_s", 0.0), ("amplitude", -1.0), ("kind", 9), ("duration_s", 0.0), ("f_low_rad_s", 0.0),
     ("f_high_rad_s", 1e5), ("f_high_rad_s", 10.0), ("n_lines", 0), ("n_lines", 33)],
)  # fmt: skip
def test_init_refuses_each_bad_field_as_the_twin_does(field, value):
    p = params("multisine", **{field: value}) if field != "kind" else dict(params("chirp"), kind=value)
    assert c_status(p) != 0
    assert c_status(p) == status(p)


@pytest.mark.parametrize(
    "kind, field, value",
    [("prbs", "prbs_order", 1), ("prbs", "prbs_order", 32), ("prbs", "prbs_divider", 0),
     ("stepped-sine", "points_per_decade", 0), ("stepped-sine", "dwell_periods", 0),
     ("stepped-sine", "settle_periods", -1), ("stepped-sine", "duration_s", 1.0)],
)  # fmt: skip
def test_init_refuses_each_bad_per_kind_field(kind, field, value):
    p = params(kind, **{field: value})
    assert c_status(p) == status(p) == 6


@pytest.mark.parametrize(
    "spec, named",
    [("sweep:at=torque", "KIND"), ("chirp:at=motor,amplitude=1,band=1-2,duration=1", "at = 'motor'"),
     ("chirp:at=torque,amplitude=-1,band=1-2,duration=1", "amplitude = -1"),
     ("chirp:at=torque,amplitude=1,band=2-1,duration=1", "band = (2.0, 1.0)"),
     ("chirp:at=torque,amplitude=1,band=2,duration=1", "band = '2'"),
     ("chirp:at=torque,amplitude=1,band=1-2,duration=0", "duration = 0"),
     ("chirp:at=torque,amplitude=1,band=1-2,duration=1,start=-1", "start = -1"),
     ("chirp:at=torque,amplitude=1,band=1-2", "duration=..."),
     ("multisine:at=torque,amplitude=1,band=1-2,duration=1,lines=40", "lines = 40"),
     ("prbs:at=torque,amplitude=1,band=1-2,duration=1,order=40", "order = 40"),
     ("stepped-sine:at=torque,amplitude=1,band=1-2,duration=1,ppd=0", "ppd = 0"),
     ("stepped-sine:at=torque,amplitude=1,band=1-2,duration=1,dwell=x", "dwell = 'x'"),
     ("chirp:at=torque,amplitude=1,band=1-2,duration=1,colour=red", "colour=red")],
)  # fmt: skip
def test_parse_names_each_bad_field_on_one_line(spec, named):
    with pytest.raises(InputError) as e:
        Excitation.parse(spec)
    assert named in str(e.value) and "\n" not in str(e.value) and "expected" in str(e.value)


def test_parse_and_the_dict_round_trip():
    exc = Excitation.parse("chirp:at=current_ref,amplitude=0.05,band=10-3000,duration=30,start=1")
    assert exc == Excitation("chirp", "current_ref", 0.05, (10.0, 3000.0), 30.0, 1.0)
    assert Excitation.from_dict(exc.as_dict()) == exc


def test_the_scenario_refuses_an_excitation_cut_by_the_run_end():
    with pytest.raises(InputError, match="cut"):
        Scenario(duration_s=0.2, excitation=Excitation("chirp", "torque", 0.01, (10.0, 100.0), 0.2, 0.1))


@pytest.fixture(scope="module")
def cfg():
    return Config()


@pytest.mark.parametrize("at", ["speed_ref", "current_ref", "torque"])
def test_a_run_injects_and_records_the_excitation(cfg, at):
    amp = {"speed_ref": 0.05, "current_ref": 0.02, "torque": 0.002}[at]
    exc = Excitation("chirp", at, amp, (10.0, 1000.0), 0.1, 0.05)
    base = run_scenario(cfg, Scenario(duration_s=0.2, method="pi"))
    run = run_scenario(cfg, Scenario(duration_s=0.2, method="pi", excitation=exc))
    ts = cfg.T_speed_s if at == "speed_ref" else cfg.T_current_s
    g = Generator(exc.c_params(ts))
    t = run.signals["t_s"]
    e = run.signals["excitation"]
    assert not e[t < 0.05 - 1e-9].any()
    active = e[t >= 0.05 - 1e-9]
    want = np.array(g.samples(int(round(0.1 / ts)) + 1))
    if at == "speed_ref":
        active = active[:: cfg.speed_divider]
    assert np.array_equal(active[: want.size - 1], want[: min(want.size - 1, active.size)])
    assert run.metadata["excitation"] == exc.as_dict()
    assert "excitation" not in base.signals and "excitation" not in base.metadata
    assert not np.array_equal(run.signals["omega_rad_s"], base.signals["omega_rad_s"])
    if at == "current_ref":  # the reference in use carries it
        assert np.array_equal(
            run.signals["i_q_ref_A"][t < 0.05 - 1e-9], base.signals["i_q_ref_A"][t < 0.05 - 1e-9]
        )


@pytest.mark.parametrize("at", ["speed_ref", "current_ref", "torque"])
def test_a_zero_amplitude_excitation_gives_the_run_without_one(cfg, at):
    base = run_scenario(cfg, Scenario(duration_s=0.1, method="pi"))
    run = run_scenario(
        cfg,
        Scenario(
            duration_s=0.1, method="pi", excitation=Excitation("multisine", at, 0.0, (10.0, 900.0), 0.1)
        ),
    )
    for name, values in base.signals.items():
        assert np.array_equal(values, run.signals[name]), name


def test_the_parquet_file_round_trips_the_excitation(cfg, tmp_path):
    import json

    import pyarrow.parquet as pq

    exc = Excitation("prbs", "torque", 0.001, (50.0, 3000.0), 0.1)
    run = run_scenario(cfg, Scenario(duration_s=0.1, method="pi", excitation=exc))
    table = pq.read_table(run.to_parquet(tmp_path / "r.parquet"))
    assert np.array_equal(table["excitation"].to_numpy(), run.signals["excitation"])
    meta = json.loads(table.schema.metadata[b"metadata"])
    assert Excitation.from_dict(meta["excitation"]) == exc
