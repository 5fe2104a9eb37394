"""mprc draws its figures without matplotlib's global state: importing any of its modules and
writing every one of its figures leave the backend a program (or a notebook) chose as it was,
and pyplot holds none of mprc's figures (so a notebook does not show them a second time)."""

import subprocess
import sys

import matplotlib
import pytest

import mprc
from mprc import RPM, Profile, Scenario

CHOSEN = "svg"  # a backend no module of mprc would pick


def test_importing_any_module_of_mprc_keeps_the_backend():
    code = (
        "import importlib, pathlib, matplotlib, mprc\n"
        f"matplotlib.use({CHOSEN!r})\n"
        "root = pathlib.Path(mprc.__file__).parent\n"
        "names = ['.'.join(('mprc', *p.relative_to(root).with_suffix('').parts)).removesuffix('.__init__')\n"
        "         for p in sorted(root.rglob('*.py')) if p.name != '__main__.py']\n"
        "for name in names:\n"
        "    importlib.import_module(name)\n"
        "print(len(names), matplotlib.get_backend())\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    count, backend = r.stdout.split()
    assert int(count) > 50 and backend == CHOSEN


@pytest.fixture
def chosen_backend():
    """The backend is `CHOSEN` during the test, as it was before after it."""
    before = matplotlib.get_backend()
    matplotlib.use(CHOSEN)
    yield
    matplotlib.use(before)


def _pair(rotor_rpm: float):
    """A short PI-only run and the run with the resonators on from 0.1 s, steady from 0.2 s."""
    scenario = dict(duration_s=0.4, steady_from_s=0.2, rotor_speed=Profile.constant(rotor_rpm * RPM))
    cfg = mprc.preset("corrected")
    return (
        mprc.simulate(cfg, Scenario(**scenario)),
        mprc.simulate(cfg, Scenario(**scenario, speed_compensation_on_s=0.1, current_compensation_on_s=0.1)),
    )


def test_every_figure_mprc_writes_keeps_the_backend_and_stays_out_of_pyplot(tmp_path, chosen_backend):
    import matplotlib.pyplot as plt

    from mprc.studies.comparison.compare import Comparison, _figure
    from mprc.analysis.envelope import default_grid
    from mprc.studies.reproduction import figures
    from mprc.studies.reproduction.cases import CaseRun

    open_before = plt.get_fignums()
    pi, mp = _pair(10000)
    written = [tmp_path / "plot.png"]
    assert pi.plot(written[0]) is not None
    shown = mp.plot(title="shown")  # no path: returned to be shown, once
    assert shown.axes and not (tmp_path / "shown.png").exists()

    freqs = [60.0, 120.0]
    measured = {
        m: figures.amplitude_at(r.t_s, r["omega_rad_s"], r.steady_window_s, freqs)
        for m, r in (("PI", pi), ("MPRC+PI", mp))
    }
    extra = {m: {"id_A": v, "iq_error_A": v} for m, v in measured.items()} | {"rotor_rpm": 10000}
    run = CaseRun("case", pi, mp, freqs, measured, extra)
    written += [
        figures.fig9_case1(run, tmp_path / "fig9.png").path,
        figures.fig_speed_cases([run], tmp_path / "fig10.png", "speed", 10.0).path,
        figures.fig12_case4(run, tmp_path / "fig12.png", 0.1),
        figures.fig_realistic(run, run, tmp_path / "realistic.png", 0.1),
    ]

    runs = {("pi", "case2_10000"): pi, ("mprc", "case2_10000"): mp}
    comparison = Comparison(
        [{"method": "pi"}, {"method": "mprc"}],
        [],
        runs,
        {key: run.steady_window_s for key, run in runs.items()},
        [],
        True,
        60,
    )
    _figure(comparison, tmp_path / "comparison.png")
    written.append(tmp_path / "comparison.png")

    written += mprc.design("corrected", scan_grid=default_grid(2, 3)).figures(tmp_path / "design").values()

    spec = {
        "base": {"preset": "corrected"},
        "scenario": {"controller": "mprc", "speed": 1.0, "duration_s": 0.3, "compensation_on_s": 0.1},
        "vary": {"gimbal.J_kgm2": {"uniform_pct": 10}, "scenario.rotor_rpm": {"range": [6000, 10000]}},
        "plan": {"method": "sobol", "n": 2, "seed": 1},
        "metrics": {"harmonics_rad_s": [60]},
    }
    mprc.sweep(spec, workers=1, progress=False, out=tmp_path / "sweep")
    written += sorted((tmp_path / "sweep").glob("*.png"))

    assert len(written) == 1 + 4 + 1 + 4 + 3, [p.name for p in written]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)
    assert matplotlib.get_backend() == CHOSEN
    assert plt.get_fignums() == open_before


def test_a_figure_shows_itself_as_png_without_pyplot():
    from mprc.plotting import subplots

    fig, ax = subplots(figsize=(2.0, 1.5))
    ax.plot([0.0, 1.0])
    assert fig._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"  # what IPython's display asks for
