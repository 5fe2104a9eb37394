"""mprc sweep / mprc.sweep: the rows are the runs mprc.simulate makes, whatever runs them; results
survive interruption and resume; bad input stops before any simulation with one line."""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import mprc
import sweep_gate
from figureless import figureless
from mprc.cli import main
from mprc.studies.sweeps import parse_spec
from mprc.studies.sweeps.sampling import plan_points
from sweep_gate import gated_env, open_gate, wait_for, waiting

RPM = mprc.RPM

#: a small sweep: 6 points of 0.4 s, MPRC on at 0.1 s (each with its PI reference)
SPEC = {
    "base": {"preset": "corrected"},
    "scenario": {
        "controller": "mprc",
        "speed": 1.0,
        "rotor_rpm": 10000,
        "duration_s": 0.4,
        "compensation_on_s": 0.1,
    },
    "vary": {"gimbal.J_kgm2": {"uniform_pct": 10}, "mprc.eps_Omega": {"values": [0.1, 0.2]}},
    "plan": {"method": "sobol", "n": 6, "seed": 3, "chunk": 2},
    "metrics": {"harmonics_rad_s": [60, "rotor"]},
}


def spec(**changes) -> dict:
    out = copy.deepcopy(SPEC)
    for path, value in changes.items():
        table, key = path.split("__")
        if value is None:
            out[table].pop(key, None)
        else:
            out[table][key] = value
    return out


def write_spec(path: Path, data: dict) -> Path:
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    return path


#: the small sweep a point a chunk (for the tests that stop it part-way)
BY_POINT = SPEC | {"plan": SPEC["plan"] | {"chunk": 1}}


@pytest.fixture(scope="module")
def serial():
    """The small sweep in this process."""
    return mprc.sweep(SPEC, workers=1)


@pytest.fixture(scope="module")
def by_point():
    """`BY_POINT` in this process."""
    return mprc.sweep(BY_POINT, workers=1)


@pytest.fixture(scope="module")
def cluster():
    """One distributed.LocalCluster of two worker processes for the module's tests (each start
    takes seconds); the test that kills a worker runs last, and its nanny restarts it."""
    pytest.importorskip("distributed")
    import logging

    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as c:
        yield c


def test_a_row_is_the_run_of_mprc_simulate(serial):
    """Each row's metrics are those of mprc.simulate on the point's configuration, bit for bit,
    and its suppression is against a PI run of the same plant (a wrong reference would show)."""
    row = serial.table.iloc[4]
    cfg = mprc.preset("corrected").replace(
        {"gimbal.J_kgm2": row["gimbal.J_kgm2"], "mprc.eps_Omega": row["mprc.eps_Omega"]}
    )
    freqs = [60.0, 10000 * RPM]
    runs = {}
    for name, on in (("mprc", 0.1), ("pi", math.inf)):
        sc = mprc.Scenario(
            duration_s=0.4,
            speed_ref=mprc.Profile.constant(1.0),
            rotor_speed=mprc.Profile.constant(10000 * RPM),
            current_compensation_on_s=on,
            speed_compensation_on_s=on,
        )
        runs[name] = mprc.simulate(cfg, sc)
    s = runs["mprc"].summary(freqs)
    amps = [h["amplitude_rad_s"] for h in s["speed_harmonics"]]
    pi_amps = [h["amplitude_rad_s"] for h in runs["pi"].summary(freqs)["speed_harmonics"]]
    assert row["verdict"] == s["verdict"] == "settled"
    assert row["amplitude_rad_s_60rad_s"] == amps[0] and row["amplitude_rad_s_rotor"] == amps[1]
    assert row["pi_amplitude_rad_s_60rad_s"] == pi_amps[0] and row["pi_amplitude_rad_s_rotor"] == pi_amps[1]
    assert [row["speed_min_rad_s"], row["speed_max_rad_s"]] == s["speed_range_rad_s"]
    assert row["max_tracking_error_rad_s"] == s["max_tracking_error_rad_s"]
    assert row["saturated_voltage"] == s["saturated_fraction"]["voltage"]
    assert row["suppression_dB_rotor"] == pytest.approx(20 * math.log10(pi_amps[1] / amps[1]), rel=1e-12)
    assert row["suppression_dB_60rad_s"] > 20  # MPRC takes the 60 omega ripple out
    # the points differ in J: their PI references too
    assert serial.table["pi_amplitude_rad_s_rotor"].nunique() == len(serial.table)


def reproduce(command: str, out: Path) -> dict:
    """Run a printed `mprc simulate` command line in this process; its summary.json (without
    the figure, `figureless`: the numbers are what is compared)."""
    import json
    import shlex

    words = shlex.split(command)
    assert words[:2] == ["mprc", "simulate"], command
    with figureless():
        code = main(words[1:] + ["--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    assert code == (1 if summary["verdict"] == "diverged" else 0)  # (--allow-unsettled: 0 but diverged)
    return summary


def assert_row_is(row, summary: dict, names=("60rad_s", "rotor")) -> None:
    """The metrics of a sweep's row are those of the summary of `mprc simulate`, bit for bit."""
    assert row["status"] == "ok"
    assert (row["verdict"], row["verdict_message"]) == (summary["verdict"], summary["verdict_message"])
    assert [row["speed_min_rad_s"], row["speed_max_rad_s"]] == summary["speed_range_rad_s"]
    assert row["max_tracking_error_rad_s"] == summary["max_tracking_error_rad_s"]
    assert [row["saturated_voltage"], row["saturated_current"]] == [
        summary["saturated_fraction"]["voltage"],
        summary["saturated_fraction"]["current"],
    ]
    assert [row[f"amplitude_rad_s_{n}"] for n in names] == [
        h["amplitude_rad_s"] for h in summary["speed_harmonics"]
    ]


def test_the_printed_command_line_reproduces_the_worst_point(serial, tmp_path):
    worst = serial.summary["worst_points"][0]
    row = serial.table.set_index("point").loc[worst["point"]]
    assert "--plant-set gimbal.J_kgm2=" in worst["command"] and "--set mprc.eps_Omega=" in worst["command"]
    assert_row_is(row, reproduce(worst["command"], tmp_path / "sim"))


def test_the_command_lines_reproduce_a_mismatched_plant(tmp_path):
    """mismatch = true with the pole pairs and J varied: the controller (its electrical angle, its
    paper schedules) stays on the nominal 10 pole pairs while the plant has 11, which the printed
    line says with --plant-set; every worst point's line gives its row's metrics bit for bit.
    The same line with --set (the controller redesigned for 11 pole pairs) gives other numbers:
    the comparison sees a line that lost the mismatch."""
    data = spec() | {
        "vary": {
            "motor.pole_pairs": {"values": [10, 11]},
            "gimbal.J_kgm2": {"values": [0.022, 0.026]},
            "mprc.eps_Omega": {"values": [0.3]},
        },
        "plan": {"method": "grid"},
    }
    result = mprc.sweep(data, workers=1)
    table = result.table.set_index("point")
    assert set(table["verdict"]) == {
        "settled",
        "limit_cycle",
    }  # p = 11 under the design for 10 does not settle
    assert len(result.summary["worst_points"]) == 4
    for i, worst in enumerate(result.summary["worst_points"]):
        assert (
            f"--plant-set motor.pole_pairs={table.loc[worst['point'], 'motor.pole_pairs']}"
            in worst["command"]
        )
        assert_row_is(table.loc[worst["point"]], reproduce(worst["command"], tmp_path / f"sim{i}"))
    worst = result.summary["worst_points"][0]
    # mprc.simulate(plant, controller=nominal) alike
    nominal = mprc.preset("corrected").replace({"mprc.eps_Omega": 0.3})
    plant = nominal.replace({k: worst["values"][k] for k in ("motor.pole_pairs", "gimbal.J_kgm2")})
    sc = mprc.Scenario(
        duration_s=0.4,
        rotor_speed=mprc.Profile.constant(10000 * RPM),
        current_compensation_on_s=0.1,
        speed_compensation_on_s=0.1,
    )
    direct = mprc.simulate(plant, sc, controller=nominal).harmonics("omega_rad_s", [60.0, 10000 * RPM])
    assert [h.amplitude for h in direct] == [
        table.loc[worst["point"], f"amplitude_rad_s_{n}"] for n in ("60rad_s", "rotor")
    ]
    redesigned = reproduce(worst["command"].replace("--plant-set", "--set"), tmp_path / "redesigned")
    with pytest.raises(AssertionError):
        assert_row_is(table.loc[worst["point"]], redesigned)
    # mismatch = false: the same points redesigned per point, their lines with --set only
    data["plan"] = data["plan"] | {"mismatch": False}
    result = mprc.sweep(data, workers=1)
    worst = result.summary["worst_points"][0]
    assert "--plant-set" not in worst["command"]
    assert_row_is(
        result.table.set_index("point").loc[worst["point"]], reproduce(worst["command"], tmp_path / "own")
    )


def test_plant_set_refuses_a_controller_key(tmp_path, capsys):
    assert main(["simulate", "--plant-set", "mprc.eps_v=100", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plant-set mprc.eps_v is a field of the controller" in err
    assert main(["simulate", "--plant-set", "gimbal.J_kgm2", "--out", str(tmp_path)]) == 2
    assert "--plant-set 'gimbal.J_kgm2' is invalid: expected KEY=VALUE" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_process_pool_and_dask_local_cluster_give_the_same_table(serial, cluster):
    """The same spec and seed give the same rows, bit for bit, in this process, in a pool of two
    processes and on a real distributed.LocalCluster."""
    pooled = mprc.sweep(SPEC, workers=2)
    pd.testing.assert_frame_equal(pooled.table, serial.table, check_exact=True)
    on_dask = mprc.sweep(SPEC, workers=2, dask=cluster.scheduler_address)
    pd.testing.assert_frame_equal(on_dask.table, serial.table, check_exact=True)


def test_designs_sample_what_the_spec_says():
    s = parse_spec(
        spec(vary__x=None)
        | {
            "vary": {
                "gimbal.J_kgm2": {"uniform_pct": 10},
                "motor.K_T_Nm_per_A": {"normal_pct": 3},
                "scenario.rotor_rpm": {"range": [6000, 10000]},
                "mprc.eps_Omega": {"loguniform": [0.05, 0.5]},
                "sampling.speed_delay_ticks": {"values": [0, 1]},
            }
        }
        | {"plan": {"method": "lhs", "n": 400, "seed": 1}}
    )
    pts = pd.DataFrame(plan_points(s))
    assert pts["gimbal.J_kgm2"].between(0.024 * 0.9, 0.024 * 1.1).all()
    assert pts["gimbal.J_kgm2"].std() == pytest.approx(0.024 * 0.2 / math.sqrt(12), rel=0.05)
    assert pts["motor.K_T_Nm_per_A"].mean() == pytest.approx(1.1, rel=0.005)
    assert pts["motor.K_T_Nm_per_A"].std() == pytest.approx(0.033, rel=0.1)
    assert pts["scenario.rotor_rpm"].between(6000, 10000).all()
    assert np.log(pts["mprc.eps_Omega"]).std() == pytest.approx(math.log(10) / math.sqrt(12), rel=0.05)
    assert set(pts["sampling.speed_delay_ticks"]) == {0, 1}
    assert all(isinstance(v, int) for v in pts["sampling.speed_delay_ticks"].tolist())
    # the seed decides the points: the same seed the same, another seed others
    assert plan_points(s) == plan_points(s)
    other = parse_spec(s.data | {"plan": s.data["plan"] | {"seed": 2}})
    assert plan_points(other) != plan_points(s)
    grid = parse_spec(
        spec(vary__x=None)
        | {
            "vary": {
                "gimbal.J_kgm2": {"linspace": [0.02, 0.03, 3]},
                "mprc.eps_Omega": {"values": [0.1, 0.2]},
            },
            "plan": {"method": "grid"},
        }
    )
    assert plan_points(grid) == [
        {"gimbal.J_kgm2": j, "mprc.eps_Omega": e} for j in (0.02, 0.025, 0.03) for e in (0.1, 0.2)
    ]


def test_pi_references_run_once_per_plant_point(monkeypatch):
    """A grid of 2 inertias x 3 gains takes 2 PI runs, not 6."""
    from mprc.studies.sweeps import execute

    calls = []
    real = execute.run_points

    def counting(spec, jobs):
        calls.extend("mprc" if math.isfinite(sc.speed_compensation_on_s) else "pi" for _, sc in jobs)
        return real(spec, jobs)

    monkeypatch.setattr(execute, "run_points", counting)
    data = spec() | {
        "vary": {"gimbal.J_kgm2": {"values": [0.022, 0.026]}, "mprc.eps_Omega": {"values": [0.1, 0.2, 0.3]}},
        "plan": {"method": "grid", "chunk": 1},
    }
    data["scenario"] = data["scenario"] | {"duration_s": 0.3}
    result = mprc.sweep(data, workers=1)
    assert calls.count("pi") == 2 and calls.count("mprc") == 6
    assert result.table.groupby("gimbal.J_kgm2")["pi_amplitude_rad_s_rotor"].nunique().tolist() == [1, 1]


def test_mismatch_designs_on_the_nominal_plant(monkeypatch, tmp_path):
    """With automatic schedules, mismatch designs every point's controller on the nominal plant;
    without it each point gets its own design (and the rows differ); each row is the run of
    mprc.simulate with that design."""
    import mprc.analysis.auto_schedule
    from mprc.controllers.schedule_choice import paper_schedules
    from mprc.config.schedules import Schedule

    designed, asked = {}, []

    def design(cfg, *args, **kwargs):  # a design that depends on J (the real one takes seconds a plant;
        key = cfg["gimbal.J_kgm2"]  # it has its own tests): the paper's phases shifted by 100 (J - 0.024) rad
        asked.append(key)
        designed[key] = {
            name: Schedule(sc.frequency_rad_s, [t + 100 * (key - 0.024) for t in sc.theta_rad])
            for name, sc in paper_schedules(cfg).items()
        }
        return designed[key]

    monkeypatch.setattr(mprc.analysis.auto_schedule, "auto_schedules", design)
    from mprc.studies.sweeps import execute

    monkeypatch.setattr(execute, "_SCHEDULES", {})  # (designs are cached per process)
    data = spec() | {"vary": {"gimbal.J_kgm2": {"values": [0.03]}}, "plan": {"method": "grid"}}
    data["scenario"] = data["scenario"] | {"schedule": "auto", "duration_s": 0.3}
    swept = mprc.sweep(data, workers=1)
    nominal = swept.table.iloc[0]
    assert asked == [0.024]
    # its printed line: --schedule auto with --plant-set designs on the nominal plant, as the sweep did
    line = swept.summary["worst_points"][0]["command"]
    assert "--schedule auto" in line and "--plant-set gimbal.J_kgm2=0.03" in line
    assert_row_is(nominal, reproduce(line, tmp_path / "nominal"))
    assert asked == [0.024, 0.024]
    data["plan"] = data["plan"] | {"mismatch": False}
    swept = mprc.sweep(data, workers=1)
    redesigned = swept.table.iloc[0]
    assert asked == [0.024, 0.024, 0.03]
    assert_row_is(redesigned, reproduce(swept.summary["worst_points"][0]["command"], tmp_path / "own"))
    assert asked == [0.024, 0.024, 0.03, 0.03]
    cfg = mprc.preset("corrected").replace({"gimbal.J_kgm2": 0.03})
    sc = mprc.Scenario(
        duration_s=0.3,
        rotor_speed=mprc.Profile.constant(10000 * RPM),
        current_compensation_on_s=0.1,
        speed_compensation_on_s=0.1,
    )
    for row, design_J in ((nominal, 0.024), (redesigned, 0.03)):
        direct = mprc.simulate(cfg, sc, schedules=designed[design_J])
        assert (
            row["amplitude_rad_s_rotor"] == direct.harmonics("omega_rad_s", [60.0, 10000 * RPM])[1].amplitude
        )
    assert nominal["amplitude_rad_s_rotor"] != redesigned["amplitude_rad_s_rotor"]


def test_metrics_fit_the_runs_on_the_same_samples_together_as_each_alone():
    """`run_metrics` fits the speeds of the runs with the same samples, window and frequencies
    with one design matrix: the amplitudes are those of each run's own summary, bit for bit; a
    run whose fit fails (a NaN speed) fails its point only, with its own error."""
    from mprc.sim.result import Result
    from mprc.studies.sweeps.metrics import run_metrics

    sc = mprc.Scenario(
        duration_s=0.4,
        rotor_speed=mprc.Profile.constant(10000 * RPM),
        current_compensation_on_s=0.1,
        speed_compensation_on_s=0.1,
    )
    cfg = mprc.preset("corrected")
    runs = [mprc.simulate(cfg.replace({"gimbal.J_kgm2": J}), sc) for J in (0.022, 0.024, 0.026)]
    omega = runs[2]["omega_rad_s"].copy()
    omega[-3] = math.nan
    bad = Result(
        {**runs[2].signals, "omega_rad_s": omega}, runs[2].metadata, runs[2].steady_window_s, runs[2].windows
    )
    names, same, other = ["a", "b"], [60.0, 10000 * RPM], [60.0, 6000 * RPM]
    points = [
        ({"pi_": runs[0], "": runs[1]}, same),
        ({"": runs[2]}, other),
        ({"": bad}, same),
        ({"": runs[2]}, same),
    ]
    out = run_metrics(points, names)
    for (results, freqs), metrics in zip(points[:2] + points[3:], out[:2] + out[3:]):
        for prefix, r in results.items():
            amps = [h["amplitude_rad_s"] for h in r.speed_summary(freqs)["speed_harmonics"]]
            assert [metrics[f"{prefix}amplitude_rad_s_{n}"] for n in names] == amps
    assert (
        out[3]["amplitude_rad_s_b"] != out[1]["amplitude_rad_s_b"]
    )  # (6000 rpm's harmonic: a fit of its own)
    assert isinstance(out[2], mprc.InputError) and "is nan" in str(out[2])


def test_a_point_that_raises_is_a_failed_row_and_the_sweep_goes_on():
    data = spec() | {"vary": {"speed.i_q_max_A": {"values": [3.0, 0.001]}}, "plan": {"method": "grid"}}
    data["scenario"] = data["scenario"] | {"duration_s": 0.3}
    table = mprc.sweep(data, workers=1).table
    assert table["status"].tolist() == ["ok", "failed"]
    assert "holding omega_ref(0)" in table["error"][1]
    assert table["verdict"][0] == "settled"


def test_results_are_written_chunk_by_chunk_and_resume_runs_what_is_missing(tmp_path, serial):
    out = tmp_path / "sweep"
    with figureless():  # (the resumed sweep's report below has its figures)
        first = mprc.sweep(SPEC, workers=1, out=out)
    chunks = sorted((out / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 3 and (out / "results.parquet").is_file() and (out / "report.html").is_file()
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), first.table)
    pd.testing.assert_frame_equal(first.table, serial.table, check_exact=True)
    chunks[1].unlink()  # as a sweep killed before that chunk finished
    kept = {p: p.stat().st_mtime_ns for p in (chunks[0], chunks[2])}
    resumed = mprc.sweep(SPEC, workers=1, out=out, resume=True)
    assert {p: p.stat().st_mtime_ns for p in kept} == kept  # not run again
    pd.testing.assert_frame_equal(resumed.table, serial.table, check_exact=True)
    assert "<table>" in resumed._repr_html_() and "6 of 6 points" in repr(resumed)
    page = (out / "report.html").read_text()
    assert "The worst points" in page and "mprc simulate --preset corrected" in page
    assert page.count("data:image/png;base64,") == 3  # the histograms, the verdict map, the suppression map


def test_progress_shows_runs_per_second_and_the_time_left(capsys):
    data = spec() | {
        "vary": {"gimbal.J_kgm2": {"values": [0.024, 0.025]}},
        "plan": {"method": "grid", "chunk": 1},
    }
    data["scenario"] = data["scenario"] | {"duration_s": 0.3}
    mprc.sweep(data, workers=1, progress=True)
    err = capsys.readouterr().err
    assert "4/4" in err and "run/s" in err and "<" in err  # tqdm: done/total [elapsed<left, rate]


def start_sweep(path: Path, out: Path, workers: int, gate: Path) -> subprocess.Popen:
    """`mprc sweep` in a process of its own, whose chunks from the second on wait at a gate in
    ``gate`` (`sweep_gate`) before they run."""
    return subprocess.Popen(
        [sys.executable, "-m", "mprc.cli", "sweep", str(path), "--workers", str(workers), "--out", str(out)],
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=gated_env(gate, 1),
    )


def test_ctrl_c_keeps_the_finished_chunks_and_resume_completes(
    tmp_path, by_point, monkeypatch, capsys, no_figure
):
    """Ctrl-C on `mprc sweep`: exit 130 with one line, the finished chunks kept; --resume runs the rest.
    A real SIGINT to this process comes as the second chunk starts (sent from it: no race with
    the sweep): the chunk running then finishes and is kept, and the sweep stops there."""
    from mprc.studies.sweeps import execute

    path = write_spec(tmp_path / "s.toml", BY_POINT)
    out = tmp_path / "out"
    real = execute.run_chunk

    def pressed(task):
        if task.chunk == 1:
            os.kill(os.getpid(), signal.SIGINT)
        return real(task)

    monkeypatch.setattr(execute, "run_chunk", pressed)
    assert main(["sweep", str(path), "--workers", "1", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "interrupted after 2 of 6 points" in err and "--resume" in err and err.count("\n") == 1, err
    done = sorted(p.name for p in (out / "chunks").glob("chunk-*.parquet"))
    assert done == ["chunk-00000.parquet", "chunk-00001.parquet"]
    assert json.loads((out / "summary.json").read_text())["interrupted"] is True
    monkeypatch.setattr(execute, "run_chunk", real)
    assert main(["sweep", str(path), "--workers", "1", "--out", str(out), "--resume"]) == 0
    table = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(table, by_point.table, check_exact=True)


def test_a_killed_worker_s_chunks_run_again_in_a_new_pool(tmp_path):
    """kill -9 of a pool worker mid-sweep (while it holds a chunk, waiting at a gate): its chunk
    (and those the broken pool held) runs again in a new pool, and the table is the serial one.
    (A grid of 6 inertias, a point a chunk: the command's process imports no scipy.stats.)"""
    data = spec() | {
        "vary": {"gimbal.J_kgm2": {"linspace": [0.021, 0.026, 6]}},
        "plan": {"method": "grid", "chunk": 1},
    }
    path = write_spec(tmp_path / "s.toml", data)
    out, gate = tmp_path / "out", tmp_path / "gate"
    proc = start_sweep(path, out, 2, gate)
    try:
        chunk, pid = wait_for(lambda: waiting(gate), "a worker to hold a chunk at the gate")[0]
        assert pid != proc.pid and proc.poll() is None  # a pool worker, mid-sweep
        os.kill(pid, signal.SIGKILL)
    finally:  # whatever failed, the sweep and its workers do not wait at the gate for the rest of the suite
        open_gate(gate)
    try:
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, stderr
    assert any(
        c == chunk and p != pid for c, p in waiting(gate)
    )  # the killed worker's chunk ran again elsewhere
    table = pd.read_parquet(out / "results.parquet")
    assert len(list((out / "chunks").glob("*.parquet"))) == 6
    pd.testing.assert_frame_equal(table, mprc.sweep(data, workers=1).table, check_exact=True)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"vary": {"gimbal.J_kg": {"uniform_pct": 10}}}, "vary.'gimbal.J_kg': unknown configuration key"),
        (
            {"vary": {"motor.K_T_Nm_per_A": {"normal_pct": -3}}},
            "vary.'motor.K_T_Nm_per_A'.normal_pct = -3 is invalid",
        ),
        (
            {"vary": {"scenario.rotor_rpm": {"range": [10000, 6000]}}},
            "lower bound 10000 is above the upper 6000",
        ),
        ({"vary": {"gimbal.J_kgm2": {"uniform_pct": 10}}, "plan": {"method": "grid"}}, "has no grid"),
        ({"plan": {"method": "halton"}}, "plan.method = 'halton' is invalid"),
        # the sampling plan is [plan]: [design] is the schedule files' record of mprc design
        (
            {"design": {"method": "sobol"}},
            "[design] is unknown: expected the tables base, scenario, vary, plan, metrics",
        ),
        (
            {
                "vary": {
                    "gimbal.J_kgm2": {"values": [0.01, 0.02]},
                    "mprc.eps_Omega": {"linspace": [0.1, 0.3, 6000]},
                },
                "plan": {"method": "grid"},
            },
            "more than plan.max_runs = 10000 (--yes",
        ),
        (
            {"vary": {"gimbal.J_kgm2": {"values": [-1.0]}}},
            "point 0 (gimbal.J_kgm2 = -1.0): gimbal.J_kgm2 = -1.0",
        ),
        ({"scenario": SPEC["scenario"] | {"durations": 1}}, "scenario.durations is unknown"),
        ({"scenario": SPEC["scenario"] | {"duration_s": -1}}, "scenario.duration_s = -1 is invalid"),
    ],
)
def test_bad_input_stops_with_one_line_naming_the_key(tmp_path, capsys, change, message):
    path = write_spec(tmp_path / "bad.toml", SPEC | change)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists()  # before any simulation


def test_a_lost_dask_worker_s_chunks_run_elsewhere(tmp_path, cluster, by_point, no_figure):
    """kill -9 of a LocalCluster's worker process mid-sweep (while it holds a chunk, waiting at a
    gate): the scheduler gives its chunks to the other worker (or the restarted one), and the
    table is the serial one, bit for bit."""
    from distributed import Client

    out, gate = tmp_path / "out", tmp_path / "gate"
    gate.mkdir()
    with Client(cluster) as client:
        client.run(sweep_gate.install, str(gate), 1)
        got = {}
        sweeping = threading.Thread(
            target=lambda: got.setdefault(
                "result", mprc.sweep(BY_POINT, workers=2, dask=cluster.scheduler_address, out=out)
            )
        )
        sweeping.start()
        try:
            chunk, pid = wait_for(lambda: waiting(gate), "a worker to hold a chunk at the gate")[0]
            assert sweeping.is_alive() and pid != os.getpid()  # mid-sweep, in a worker
            os.kill(pid, signal.SIGKILL)
        finally:
            open_gate(gate)
            sweeping.join(timeout=180)
            client.run(sweep_gate.uninstall, on_error="return")  # (the restarted worker has none)
    result = got["result"]
    assert result.summary["completed"] and not result.summary["lost_chunks"]
    assert len(list((out / "chunks").glob("*.parquet"))) == 6
    pd.testing.assert_frame_equal(result.table, by_point.table, check_exact=True)


#: the issue's bad-input rules, each as a change of the finished sweep's spec or extra options, and the line it gives
BAD_INPUT = {
    "unknown field": (
        {"vary": {"gimbal.J_kg": {"values": [0.024]}}},
        [],
        "vary.'gimbal.J_kg': unknown configuration key",
    ),
    "unknown scenario field": (
        {"vary": {"scenario.rotor": {"values": [1.0]}}},
        [],
        "vary.'scenario.rotor' is unknown",
    ),
    "unknown table key": ({"plan": {"method": "grid", "sample": 3}}, [], "plan.sample is unknown"),
    "negative normal_pct": (
        {"vary": {"motor.K_T_Nm_per_A": {"normal_pct": -3}}},
        [],
        "vary.'motor.K_T_Nm_per_A'.normal_pct = -3 is invalid: expected a number >= 0",
    ),
    "negative normal_sigma": (
        {"vary": {"gimbal.J_kgm2": {"normal_sigma": -0.001}}},
        [],
        "vary.'gimbal.J_kgm2'.normal_sigma = -0.001 is invalid: expected a number >= 0",
    ),
    "uniform lower above upper": (
        {"vary": {"gimbal.J_kgm2": {"uniform": [0.03, 0.02]}}},
        [],
        "the lower bound 0.03 is above the upper 0.02",
    ),
    "range lower above upper": (
        {"vary": {"scenario.rotor_rpm": {"range": [10000, 6000]}}, "plan": {"method": "grid"}},
        [],
        "the lower bound 10000 is above the upper 6000",
    ),
    "loguniform lower above upper": (
        {"vary": {"mprc.eps_Omega": {"loguniform": [0.5, 0.05]}}},
        [],
        "the lower bound 0.5 is above the upper 0.05",
    ),
    "loguniform at 0": (
        {"vary": {"mprc.eps_Omega": {"loguniform": [0, 0.5]}}},
        [],
        "expected bounds above 0",
    ),
    "linspace with 0 points": (
        {"vary": {"gimbal.J_kgm2": {"linspace": [0.02, 0.03, 0]}}, "plan": {"method": "grid"}},
        [],
        "n = 0 is invalid: expected an integer >= 1",
    ),
    "a point outside the field's range": (
        {"vary": {"gimbal.J_kgm2": {"values": [-1.0]}}, "plan": {"method": "grid"}},
        [],
        "point 0 (gimbal.J_kgm2 = -1.0): gimbal.J_kgm2 = -1.0",
    ),
    "a grid above max_runs without --yes": (
        {
            "vary": {
                "gimbal.J_kgm2": {"linspace": [0.02, 0.03, 60]},
                "mprc.eps_Omega": {"linspace": [0.1, 0.3, 100]},
            },
            "plan": {"method": "grid", "max_runs": 5000},
        },
        [],
        "the grid of [vary] (60 x 100 values of gimbal.J_kgm2, mprc.eps_Omega) = 6000 points takes at least 6000 "
        "runs (one per point): more than plan.max_runs = 5000 (--yes",
    ),
    "a grid's points and PI references above max_runs without --yes": (
        {
            "vary": {
                "gimbal.J_kgm2": {"linspace": [0.02, 0.03, 60]},
                "mprc.eps_Omega": {"linspace": [0.1, 0.3, 100]},
            },
            "plan": {"method": "grid", "max_runs": 6050},
        },
        [],
        "takes 6060 runs (6000 points and their PI references): more than plan.max_runs = 6050 (--yes",
    ),
    "a plan of 10^9 points, even with --yes": (
        {"vary": {"gimbal.J_kgm2": {"uniform_pct": 10}}, "plan": {"method": "sobol", "n": 10**9}},
        ["--yes"],
        "plan.n = 1000000000 points is invalid: expected at most 1000000",
    ),
    "a list among the values": (
        {"vary": {"gimbal.J_kgm2": {"values": [0.02, [0.02, 0.03]]}}},
        [],
        "vary.'gimbal.J_kgm2'.values = [0.02, [0.02, 0.03]] is invalid: [0.02, 0.03] is not "
        "one value: expected a list of numbers, strings or booleans (one per point)",
    ),
    "a table among the values": (
        {"vary": {"sensors.speed_chain": {"values": [{"chain": "ideal"}]}}},
        [],
        "[{'chain': 'ideal'}] is invalid: {'chain': 'ideal'} is not one value",
    ),
    "--resume on a changed spec": (
        {"scenario": {"duration_s": 0.35}},
        ["--resume"],
        "the spec changed since the results in",
    ),
    "an unreachable Dask scheduler": (
        {},
        ["--resume", "--dask", "tcp://127.0.0.1:9"],
        "cannot reach the Dask scheduler",
    ),
    "another sweep's folder without --resume": (
        {},
        [],
        "holds the results of a sweep: --resume continues it",
    ),
    "no workers": ({}, ["--resume", "--workers", "0"], "--workers = 0 is invalid"),
}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished sweep's spec file and results folder."""
    folder = tmp_path_factory.mktemp("finished")
    data = spec() | {"vary": {"gimbal.J_kgm2": {"values": [0.024]}}, "plan": {"method": "grid"}}
    data["scenario"] = data["scenario"] | {"duration_s": 0.3}
    path = write_spec(folder / "s.toml", data)
    with figureless():
        assert main(["sweep", str(path), "--out", str(folder / "out"), "--workers", "1"]) == 0
    return data, folder / "out"


@pytest.mark.parametrize("rule", BAD_INPUT)
def test_every_bad_input_rule_exits_2_with_one_line_before_any_simulation_and_loses_nothing(
    rule, finished, tmp_path, capsys, monkeypatch
):
    """Each rule of the issue's "Bad input", on a folder that holds a finished sweep's results:
    exit code 2, one line naming what is wrong, no simulation started (the C batch is replaced by
    one that fails the test), every file of the folder as it was, byte for byte."""
    from mprc.studies.sweeps import execute

    data, out = finished
    change, options, message = BAD_INPUT[rule]
    changed = copy.deepcopy(data)
    for table, entries in change.items():
        changed[table] = entries if table == "vary" else changed[table] | entries
    path = write_spec(tmp_path / "s.toml", changed)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    monkeypatch.setattr(execute, "DASK_CONNECT_TIMEOUT_S", 0.1)  # (refused at once: any bound gives it)

    def no_simulation(*args, **kwargs):
        raise AssertionError("a simulation started")

    monkeypatch.setattr(execute, "run_batch", no_simulation)
    capsys.readouterr()
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", *options]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


#: a child that sweeps with its address space bounded to 2 GB (a plan that builds its points fails
#: there at once with a MemoryError, not by filling the machine) and prints the peak of the memory it
#: allocated [bytes] (tracemalloc, numpy's arrays included: ru_maxrss would count the parent's pages
#: from before the exec)
BOUNDED_SWEEP = """
import resource, sys, tracemalloc
resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
tracemalloc.start()
from mprc.cli import main
code = main(sys.argv[1:])
print(tracemalloc.get_traced_memory()[1], code)
"""


@pytest.mark.parametrize(
    "change, message",
    [
        (
            {
                "vary": {"gimbal.J_kgm2": {"uniform_pct": 10}, "motor.K_T_Nm_per_A": {"normal_pct": 3}},
                "plan": {"method": "sobol", "n": 10**9},
            },
            "plan.n = 1000000000 points is invalid: expected at most 1000000",
        ),
        (
            {
                "vary": {
                    "gimbal.J_kgm2": {"linspace": [0.02, 0.03, 10**6]},
                    "mprc.eps_Omega": {"range": [0.1, 0.3], "n": 10**6},
                },
                "plan": {"method": "grid"},
            },
            "(1000000 x 1000000 values of gimbal.J_kgm2, mprc.eps_Omega) = 1000000000000 "
            "points is invalid: expected at most 1000000",
        ),
    ],
)
def test_a_huge_plan_is_refused_from_its_numbers_before_any_point_is_built(tmp_path, change, message):
    """n = 10^9 or a 10^6 x 10^6 grid, even with --yes (which lifts plan.max_runs, not the ceiling): exit
    code 2 and one line, in a process whose peak memory stays below 200 MB (counting the points from the
    spec's numbers; building them took all the memory)."""
    path = write_spec(tmp_path / "huge.toml", SPEC | change)
    env = os.environ | {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            BOUNDED_SWEEP,
            "sweep",
            str(path),
            "--out",
            str(tmp_path / "out"),
            "--workers",
            "1",
            "--yes",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    peak, code = proc.stdout.split()
    assert code == "2" and proc.stderr.count("\n") == 1 and message in proc.stderr, proc.stderr
    assert int(peak) < 200e6
    assert not (tmp_path / "out").exists()


def test_a_huge_plan_is_refused_before_the_heavy_modules_load(tmp_path):
    """The refusal of plan.n = 10^9 loads neither pandas (with pyarrow, 0.7 s of the 1.3 s it took),
    nor scipy, python-control or matplotlib: it needs the spec's numbers only."""
    path = write_spec(tmp_path / "huge.toml", SPEC | {"plan": {"method": "sobol", "n": 10**9}})
    script = (
        "import sys\nfrom mprc.cli import main\ncode = main(sys.argv[1:])\n"
        "print(code, *sorted({m.split('.')[0] for m in sys.modules} & {'pandas', 'pyarrow', 'scipy', "
        "'control', 'matplotlib'}))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script, "sweep", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.stdout.split() == ["2"], proc.stdout
    assert proc.stderr.count("\n") == 1 and "plan.n = 1000000000 points is invalid" in proc.stderr


def test_the_run_limit_is_checked_before_the_points_are_built(monkeypatch):
    """plan.n = 300 000 (sobol) against max_runs = 10 000: refused from the spec's numbers, without
    building a point (3 000 000 points took 12 s and 1.35 GB to be refused)."""
    from mprc.studies.sweeps import sampling

    def no_points(spec):
        raise AssertionError("the plan's points were built")

    monkeypatch.setattr(sampling, "plan_points", no_points)
    data = spec() | {
        "vary": {"gimbal.J_kgm2": {"uniform_pct": 10}},
        "plan": {"method": "sobol", "n": 3 * 10**5},
    }
    with pytest.raises(
        mprc.InputError,
        match=r"^plan.n = 300000 points takes at least 300000 runs \(one per "
        r"point\): more than plan.max_runs = 10000 \(--yes runs it anyway\)$",
    ):
        mprc.sweep(data, workers=1)


def test_yes_runs_a_plan_above_max_runs():
    from mprc.studies.sweeps.sampling import check_size

    s = parse_spec(
        spec()
        | {"vary": {"gimbal.J_kgm2": {"values": [0.02, 0.03]}}, "plan": {"method": "grid", "max_runs": 3}}
    )
    points = plan_points(s)
    with pytest.raises(mprc.InputError, match="takes 4 runs"):
        check_size(s, points, yes=False)
    check_size(s, points, yes=True)


def test_existing_results_are_not_overwritten_and_resume_says_what_changed(tmp_path, capsys, no_figure):
    data = spec() | {"vary": {"gimbal.J_kgm2": {"values": [0.024]}}, "plan": {"method": "grid"}}
    data["scenario"] = data["scenario"] | {"duration_s": 0.3}
    path = write_spec(tmp_path / "s.toml", data)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    assert "holds the results of a sweep: --resume continues it, --force" in capsys.readouterr().err
    data["scenario"]["duration_s"] = 0.35
    write_spec(path, data)
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "the spec changed" in err and "scenario.duration_s: 0.3 -> 0.35" in err and err.count("\n") == 1
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_an_unreachable_dask_scheduler_is_bad_input(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    from mprc.studies.sweeps import execute

    monkeypatch.setattr(execute, "DASK_CONNECT_TIMEOUT_S", 0.1)  # (refused at once: any bound gives it)
    path = write_spec(tmp_path / "s.toml", SPEC)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--dask", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "cannot reach the Dask scheduler" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_the_robustness_study_is_the_issue_s():
    from mprc.studies.sweeps import study

    s = study("robustness")
    assert (s.sampling_method, s.n, s.mismatch, s.goal_dB) == ("sobol", 1000, True, 30.0)
    assert {
        "gimbal.J_kgm2",
        "motor.K_T_Nm_per_A",
        "motor.R_s_ohm",
        "sampling.speed_delay_ticks",
        "scenario.rotor_rpm",
    } <= set(s.keys)
    pts = pd.DataFrame(plan_points(s))
    assert pts["motor.R_s_ohm"].between(7.4 * 0.8, 7.4 * 1.2).all()
    assert pts["scenario.rotor_rpm"].between(6000, 10000).all()


def test_the_sweeps_page_s_spec_file_is_a_valid_spec():
    import re
    import tomllib

    section = (Path(__file__).parents[1] / "docs" / "guide" / "sweeps.md").read_text()
    block = re.search(r"```toml[^\n]*\n(.*?)```", section, flags=re.S)[1]
    s = parse_spec(tomllib.loads(block))
    assert (s.sampling_method, s.n, s.mismatch, s.goal_dB, s.map) == (
        "sobol",
        1000,
        True,
        30.0,
        ("scenario.rotor_rpm", "gimbal.J_kgm2"),
    )
    assert s.base["mprc.eps_v"] == 8000 and len(plan_points(s)) == 1000


def test_the_sweeps_page_documents_every_spec_key():
    from mprc.studies.sweeps.spec import PLAN_DEFAULTS, DISTRIBUTIONS, SCENARIO_DEFAULTS

    section = (Path(__file__).parents[1] / "docs" / "guide" / "sweeps.md").read_text()
    for key in [
        *SCENARIO_DEFAULTS,
        *PLAN_DEFAULTS,
        *DISTRIBUTIONS,
        "preset",
        "config",
        "set",
        "harmonics_rad_s",
        "goal_dB",
        "map",
        "mean",
        "--workers",
        "--dask",
        "--resume",
        "--force",
        "--yes",
        "--study",
    ]:
        assert (
            (key in section) if key.startswith("--") else (f"`{key}`" in section or f"{key} =" in section)
        ), key
