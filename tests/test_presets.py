"""What the presets' documentation claims, computed."""

import control as ct
import pytest

import mprc
from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.envelope import stability_scan
from mprc.config import DEFAULT_PRESET, _schema
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario


def test_the_default_preset_is_stable_over_the_whole_envelope_and_the_papers_is_not():
    """Every command defaults to DEFAULT_PRESET, with the paper's schedules unless told otherwise."""
    assert DEFAULT_PRESET == "corrected"
    assert stability_scan(mprc.preset(DEFAULT_PRESET)).stable
    scan = stability_scan(mprc.preset("paper"))
    assert not scan.stable and 910 <= scan.worst_apart["Omega_rad_s"] <= 955


def _pi_pp(rpm):
    r = mprc.simulate("paper", Scenario(duration_s=2.0, rotor_speed=Profile.constant(rpm * RPM)))
    return [2 * h.amplitude for h in r.harmonics("omega_rad_s", [60.0, rpm * RPM])]


def test_disturbance_amplitudes_give_the_ripple_their_docs_state():
    p6000, p10000 = _pi_pp(6000), _pi_pp(10000)
    origins = " ".join(
        _schema.__doc__.split()
    )  # the defaults' origins: the schema's docstring, not the fields'
    assert "p-p 0.014 rad/s at omega = 1 rad/s" in origins
    assert p6000[0] == pytest.approx(0.014, rel=0.02) and p10000[0] == pytest.approx(0.014, rel=0.02)
    assert "p-p 0.0089 rad/s at 6000 rpm and 0.026 at 10000 rpm" in origins
    assert p6000[1] == pytest.approx(0.0089, rel=0.01) and p10000[1] == pytest.approx(0.026, rel=0.02)


def test_the_realistic_observer_keeps_a_15_degree_speed_loop_margin():
    """config.PRESETS: the tracking observer at 6000 rad/s leaves about 15 degrees (3000: unstable)."""
    cfg = mprc.preset("realistic")
    _, pm, *_ = ct.stability_margins(DiscreteLoop(cfg, 1.0).speed_open_loop_ss())
    assert pm == pytest.approx(15, abs=1.0)
    slow = DiscreteLoop(cfg.replace({"sensors.observer_bandwidth_rad_s": 3000.0}), 1.0)
    assert not slow.is_stable()
