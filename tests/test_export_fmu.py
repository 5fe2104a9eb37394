"""`mprc export-fmu`: the controller, the plant and the closed loop as co-simulation FMUs.

Every FMU (3 units x FMI 2 and 3) is built once per session and checked by an independent
importer, FMPy: `fmpy.validation.validate_fmu` finds no problem, and FMPy's simulations
reproduce `mprc.simulate` on the paper's cases 2 (1 rad/s, rotor at 10000 rpm) and 4
(omega_ref = sin(2 pi 3 t)) to REL_TOL relative (the largest difference over the run against the
signal's largest value):

- the closed-loop FMU under `fmpy.simulate_fmu` with a 1 ms communication step, with the MPRC
  switched on as in the paper (0.25 s, 0.5 s) and run 50 ms past it (`CASES`);
- the controller FMU and the plant FMU coupled by a master written here with FMPy's FMU
  classes, exchanging values every current period (50 us): without event mode the Jacobi
  exchange gives the configuration's one period of inverter delay; with FMI 3 clocks in event
  mode the master activates speed_task and current_task and holds the voltage one period. That
  master is a Python loop over every current period, so it runs the cases with the MPRC switched
  on earlier (`MASTER_CASES`: the same code paths, listed there).
A perturbed tunable parameter is reproduced too (against the simulator with the same change), and
its effect is far above the tolerance, so the comparisons can fail. The FMU's own sources, compiled
alone from the file list of its description, run the same loop.

The compiler is what costs here (1-2 s of CPU an FMU, `-O3 -flto`), so each FMU is built once: the
session's `fmus`, and one CLI export shared by the tests that read it (`cli_fmu`).
"""

import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.simulation import instantiate_fmu
from fmpy.validation import validate_fmu

import mprc
from mprc.cli import main as cli
from mprc.config import SCHEMA, preset
from mprc.deploy.fmu import export_fmu
from mprc.controllers.steady_state import steady_state
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario

CFG = preset("corrected")
ROTOR = 10000 * RPM
TI = CFG.T_current_s
#: the issue's bound on the relative difference to mprc.simulate in double
REL_TOL = 1e-12
#: case -> (speed reference, MPRC on [s], initial speed [rad/s], duration [s]): the paper's switch-on
#: times, run 50 ms past them
CASES = {
    "case2": (Profile.constant(1.0), 0.25, 1.0, 0.30),
    "case4": (Profile.sinusoid(1.0, 3.0), 0.5, 0.0, 0.55),
}
#: the same cases for the controller-plant master (20 Python steps a millisecond), switched on earlier. Each
#: still runs every code path of the full case: the speed task (100 and 200 speed periods), the voltage limit
#: (case 2: 11 ticks at V_dc/sqrt(3) from 16 ms on, all under PI alone as the full case's 46; case 4: 30 ticks,
#: 2 of them after the switch-on), the resonators' switch-on and 50 and 100 ms with all of them on, and in
#: case 4 the speed through zero (at 0.17 s, the friction's sign) with the resonators on; the speed PI's
#: current limit (3 A) is reached in no case (1.38 and 1.62 A at most), full or short
MASTER_CASES = {
    "case2": (Profile.constant(1.0), 0.05, 1.0, 0.10),
    "case4": (Profile.sinusoid(1.0, 3.0), 0.10, 0.0, 0.20),
}
STATES = ("omega_rad_s", "theta_rad", "i_d_A", "i_q_A", "rotor_angle_rad")


class SharedFMUs:
    """The FMUs of the corrected preset, each built on first use: ``fmus(kind, fmi, precision)`` -> path.

    They hold the same design, so its envelope scan (`export_fmu` makes one per export, 0.4 s) is made
    once for all of them; ``commands`` keeps the compiler command each binary was built with."""

    def __init__(self, root: Path):
        self.root, self.built, self.commands, self._scan = root, {}, {}, None

    def __call__(self, kind, fmi, precision="double"):
        from mprc.deploy.fmu import export

        key = kind, fmi, precision
        if key not in self.built:

            def scan_once(cfg, schedules, record, allow_unstable):
                assert cfg is CFG and schedules is None and record is None
                if self._scan is None:
                    self._scan = checked_scan(cfg, schedules, record, allow_unstable)
                return self._scan

            def recorded_compile(*args, **kwargs):
                self.commands[key] = compile_binary(*args, **kwargs)
                return self.commands[key]

            checked_scan, compile_binary = export.checked_scan, export.compile_binary
            with pytest.MonkeyPatch.context() as mp:
                mp.setattr(export, "checked_scan", scan_once)
                mp.setattr(export, "compile_binary", recorded_compile)
                self.built[key] = export_fmu(
                    CFG,
                    kind,
                    fmi,
                    self.root / f"{kind}-{fmi}-{precision}.fmu",
                    precision=precision,
                    origin="tests/test_export_fmu.py",
                )
        return self.built[key]


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    return SharedFMUs(tmp_path_factory.mktemp("fmu"))


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def reference(case, cfg=CFG, precision="double", schedules=None):
    """mprc.simulate on ``case`` (a `CASES` or `MASTER_CASES` entry)."""
    ref, on, _, duration = case
    sc = Scenario(
        duration_s=duration,
        speed_ref=ref,
        rotor_speed=Profile.constant(ROTOR),
        speed_compensation_on_s=on,
        current_compensation_on_s=on,
    )
    return mprc.simulate(cfg, sc, precision=precision, schedules=schedules)


def start_values(case, cfg=CFG, **extra):
    _, on, w0, _ = case
    ss = steady_state(cfg, w0)
    return {
        "initial.i_q_A": ss.i_q_A,
        "initial.u_d_V": ss.u_d_V,
        "initial.u_q_V": ss.u_q_V,
        "current_compensation_on_s": on,
        "speed_compensation_on_s": on,
        **extra,
    }


def closed_loop_run(path, case, cfg=CFG, **extra):
    """The closed-loop FMU under fmpy.simulate_fmu, 1 ms communication step; -> (result, ticks)."""
    ref, on, w0, duration = case
    t = np.arange(int(round(duration / 1e-3)) + 1) * (CFG.speed_divider * TI)
    signals = np.zeros(
        t.size, dtype=[("time", float), ("omega_ref_rad_s", float), ("rotor_speed_rad_s", float)]
    )
    signals["time"], signals["omega_ref_rad_s"], signals["rotor_speed_rad_s"] = t, ref(t), ROTOR
    res = simulate_fmu(
        str(path),
        stop_time=duration,
        output_interval=1e-3,
        input=signals,
        start_values={"initial.omega_rad_s": w0, **start_values(case, cfg, **extra)},
        output=[*STATES, "u_d_V", "u_q_V", "i_q_ref_A"],
    )
    return res, np.round(res["time"] / TI).astype(int)


@pytest.mark.parametrize("fmi", (2, 3))
@pytest.mark.parametrize("kind", ("controller", "plant", "closed-loop"))
def test_every_fmu_validates_with_fmpy_and_carries_sources_and_a_binary(fmus, kind, fmi):
    path = fmus(kind, fmi)
    assert validate_fmu(str(path)) == []
    names = zipfile.ZipFile(path).namelist()
    assert any(n.startswith("binaries/") and n.endswith(".so") for n in names)
    for f in (
        "sources/mprc/servo.h",
        "sources/mprc_fmu.c",
        f"sources/fmi{fmi}.c",
        "sources/mprc_fmu_model.h",
    ):
        assert f in names
    md = read_model_description(str(path))
    assert (md.coSimulation is not None) and md.modelExchange is None


@pytest.mark.parametrize("fmi", (2, 3))
@pytest.mark.parametrize("case", CASES)
def test_closed_loop_fmu_reproduces_mprc_simulate(fmus, fmi, case):
    r = reference(CASES[case])
    res, k = closed_loop_run(fmus("closed-loop", fmi), CASES[case])
    assert k[-1] == len(r.t_s)  # the state after the last tick
    for ch in STATES:
        assert rel(res[ch][:-1], r[ch][k[:-1]]) <= REL_TOL, ch
    for ch in ("u_d_V", "u_q_V", "i_q_ref_A"):  # of the period that ended at the communication point
        assert rel(res[ch][1:], r[ch][k[1:] - 1]) <= REL_TOL, ch


@pytest.mark.parametrize(
    "key, factor", [("mprc.eps_i", 1.5), ("cogging[1].T_Nm", 0.5), ("motor.K_T_Nm_per_A", 1.1)]
)
def test_a_tunable_parameter_set_in_fmpy_is_the_simulators_change(fmus, key, factor):
    cell = key.split("[")
    base = CFG[key] if len(cell) == 1 else CFG[cell[0]][int(cell[1][0]) - 1][key.split(".")[-1]]
    changed = CFG.replace({key: base * factor})
    res, k = closed_loop_run(fmus("closed-loop", 2), CASES["case2"], changed, **{key: base * factor})
    same, other = reference(CASES["case2"], changed), reference(CASES["case2"])
    assert rel(res["omega_rad_s"][:-1], same["omega_rad_s"][k[:-1]]) <= REL_TOL
    assert (
        rel(res["omega_rad_s"][:-1], other["omega_rad_s"][k[:-1]]) > 1e6 * REL_TOL
    )  # the comparison can fail


def test_closed_loop_float_build_equals_the_simulators_float_build(fmus):
    """--precision float, FMI 2 (FMI 3's float closed loop is the CLI's export, `cli_fmu`)."""
    path = fmus("closed-loop", 2, "float")
    assert validate_fmu(str(path)) == []
    res, k = closed_loop_run(path, CASES["case2"])
    r = reference(CASES["case2"], precision="float")
    assert rel(res["omega_rad_s"][:-1], r["omega_rad_s"][k[:-1]]) <= REL_TOL
    assert (
        rel(res["omega_rad_s"][:-1], reference(CASES["case2"])["omega_rad_s"][k[:-1]]) > 1e3 * REL_TOL
    )  # not double


@pytest.fixture(scope="module")
def cli_fmu(tmp_path_factory):
    """`mprc export-fmu --what closed-loop --fmi 3 --config FILE --set mprc.eps_Omega=0.15 --schedule auto
    --precision float`: (path, stdout, the configuration it should hold, the automatic schedules of it)."""
    import contextlib
    import io

    from mprc.analysis.auto_schedule import auto_schedules

    folder = tmp_path_factory.mktemp("cli-fmu")
    cfg_file, out = folder / "servo.toml", folder / "auto.fmu"
    assert cli(["params", "--save", str(cfg_file)]) == 0
    with contextlib.redirect_stdout(io.StringIO()) as stdout:
        assert (
            cli(
                [
                    "export-fmu",
                    "--what",
                    "closed-loop",
                    "--fmi",
                    "3",
                    "--config",
                    str(cfg_file),
                    "--set",
                    "mprc.eps_Omega=0.15",
                    "--schedule",
                    "auto",
                    "--precision",
                    "float",
                    "--out",
                    str(out),
                ]
            )
            == 0
        )
    changed = CFG.replace({"mprc.eps_Omega": 0.15})
    return out, stdout.getvalue(), changed, auto_schedules(changed)


def test_the_clis_config_set_schedule_and_precision_options_reach_the_fmu(cli_fmu):
    """`mprc export-fmu --config FILE --set K=V --schedule auto`, as `export-c` takes them, and `--precision
    float`: a valid FMU (FMI 3: its buildDescription.xml lists MPRC_USE_FLOAT) that runs case 2 as
    mprc.simulate does in float on that configuration with the automatic schedules, and not as the default
    configuration does in float."""
    out, stdout, changed, schedules = cli_fmu
    assert stdout.strip() == f"wrote {out}"
    assert validate_fmu(str(out)) == []
    md = read_model_description(str(out))
    assert "config file servo.toml with --set mprc.eps_Omega=0.15, automatic schedules" in md.description
    assert "controller in float" in md.description
    assert [d.name for d in md.buildConfigurations[0].sourceFileSets[0].preprocessorDefinitions] == [
        "MPRC_USE_FLOAT"
    ]
    res, k = closed_loop_run(out, CASES["case2"], changed)
    r = reference(CASES["case2"], changed, "float", schedules)
    default = reference(CASES["case2"], precision="float")
    assert rel(res["omega_rad_s"][:-1], r["omega_rad_s"][k[:-1]]) <= REL_TOL
    assert (
        rel(res["omega_rad_s"][:-1], default["omega_rad_s"][k[:-1]]) > 1e6 * REL_TOL
    )  # the options changed the run


class Unit:
    """An FMU instance under FMPy's FMU classes, with Float64 access by name."""

    def __init__(self, path, name, event_mode=False):
        self.dir = extract(str(path))
        self.md = read_model_description(self.dir)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmi = int(self.md.fmiVersion[0])
        self.fmu = instantiate_fmu(self.dir, self.md, event_mode_used=event_mode)
        self.fmu.instanceName = name

    def init(self, values):
        if self.fmi == 2:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.set(values)
        self.fmu.exitInitializationMode()

    def set(self, values):
        vrs, vals = [self.vr[k] for k in values], list(values.values())
        (self.fmu.setReal if self.fmi == 2 else self.fmu.setFloat64)(vrs, vals)

    def get(self, *names):
        return (self.fmu.getReal if self.fmi == 2 else self.fmu.getFloat64)([self.vr[n] for n in names])

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def master_run(controller_path, plant_path, case, clocks=False, cfg=CFG):
    """The controller FMU and the plant FMU in a master, one current period per step, on ``case`` (a
    `MASTER_CASES` entry) from ``cfg``'s steady state; -> omega at every tick."""
    ref, on, w0, duration = case
    n = int(round(duration / TI))
    sv = start_values(case, cfg)
    ctrl, plant = Unit(controller_path, "controller", clocks), Unit(plant_path, "plant")
    ctrl.init(sv)
    plant.init({"initial.omega_rad_s": w0, "initial.i_q_A": sv["initial.i_q_A"], "rotor_speed_rad_s": ROTOR})
    # the voltage delay line starts from the steady state, in double as the simulator's (a float controller's
    # initial output is that voltage rounded to float)
    u_prev = sv["initial.u_d_V"], sv["initial.u_q_V"]
    clock = [ctrl.vr.get("speed_task"), ctrl.vr.get("current_task")]
    omega = np.empty(n)
    for k in range(n):
        t = k * TI
        i_d, i_q, omega[k] = plant.get("i_d_A", "i_q_A", "omega_rad_s")
        inputs = {
            "omega_ref_rad_s": float(ref(np.array([t]))[0]),
            "omega_meas_rad_s": omega[k],
            "i_d_meas_A": i_d,
            "i_q_meas_A": i_q,
            "rotor_speed_rad_s": ROTOR,
        }
        if clocks:  # event mode: the master activates the clocks of this instant and holds u one period
            if k > 0:
                ctrl.fmu.enterEventMode()
            ctrl.set(inputs)
            active = clock if k % CFG.speed_divider == 0 else clock[1:]
            ctrl.fmu.setClock(active, [True] * len(active))
            ctrl.fmu.updateDiscreteStates()
            u_now = ctrl.get("u_d_V", "u_q_V")
            ctrl.fmu.enterStepMode()
            plant.set({"u_d_V": u_prev[0], "u_q_V": u_prev[1], "rotor_speed_rad_s": ROTOR})
            ctrl.step(t, TI)
            plant.step(t, TI)
            u_prev = u_now
        else:  # a Jacobi exchange: the plant gets the controller's output of the previous step
            ctrl.set(inputs)
            plant.set({"u_d_V": u_prev[0], "u_q_V": u_prev[1], "rotor_speed_rad_s": ROTOR})
            ctrl.step(t, TI)
            plant.step(t, TI)
            u_prev = ctrl.get("u_d_V", "u_q_V")
    for u in (ctrl, plant):
        u.fmu.terminate()
        u.fmu.freeInstance()
    return omega


@pytest.mark.parametrize("fmi, clocks", [(2, False), (3, False), (3, True)])
@pytest.mark.parametrize("case", MASTER_CASES)
def test_controller_fmu_driven_by_the_plant_fmu_reproduces_mprc_simulate(fmus, fmi, clocks, case):
    omega = master_run(fmus("controller", fmi), fmus("plant", fmi), MASTER_CASES[case], clocks)
    assert rel(omega, reference(MASTER_CASES[case])["omega_rad_s"]) <= REL_TOL


def test_the_float_controller_fmu_with_clocks_driven_by_the_plant_fmu_is_the_simulators_float_build(fmus):
    """--precision float, FMI 3 with the clocks in event mode: the controller in float (mprc_real), the plant
    FMU in double, as mprc.simulate(precision="float") runs them; the double run differs by far more than the
    tolerance. (FMI 2's float controller is the paper preset's export, below.)"""
    path = fmus("controller", 3, "float")
    assert validate_fmu(str(path)) == []
    omega = master_run(path, fmus("plant", 3), MASTER_CASES["case2"], clocks=True)
    assert rel(omega, reference(MASTER_CASES["case2"], precision="float")["omega_rad_s"]) <= REL_TOL
    assert rel(omega, reference(MASTER_CASES["case2"])["omega_rad_s"]) > 1e3 * REL_TOL


def test_allow_unstable_exports_the_paper_preset_says_unstable_and_runs_it_in_float(fmus, tmp_path, capsys):
    """`--preset paper --allow-unstable` (unstable at Omega 910-955 rad/s) with `--precision float`, FMI 2: the
    description says UNSTABLE, the FMU validates, and driven by the plant FMU (the presets' plants are the
    same) at 10000 rpm, where the paper's design is stable, it is mprc.simulate(precision="float") of the
    paper preset; the double run differs by far more than the tolerance."""
    from mprc.sim.kernel import plant_params

    paper, out = preset("paper"), tmp_path / "paper.fmu"
    assert (
        cli(
            [
                "export-fmu",
                "--what",
                "controller",
                "--fmi",
                "2",
                "--preset",
                "paper",
                "--allow-unstable",
                "--precision",
                "float",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert "UNSTABLE DESIGN" in read_model_description(str(out)).description
    assert validate_fmu(str(out)) == []
    assert (
        bytes(plant_params(paper)) == bytes(plant_params(CFG))
        and paper["mprc.eps_Omega"] != CFG["mprc.eps_Omega"]
    )
    omega = master_run(out, fmus("plant", 2), MASTER_CASES["case2"], cfg=paper)
    assert rel(omega, reference(MASTER_CASES["case2"], paper, "float")["omega_rad_s"]) <= REL_TOL
    assert rel(omega, reference(MASTER_CASES["case2"], paper)["omega_rad_s"]) > 1e3 * REL_TOL
    assert (
        rel(omega, reference(MASTER_CASES["case2"], CFG, "float")["omega_rad_s"]) > 1e3 * REL_TOL
    )  # not corrected


def test_the_model_description_holds_the_schema_and_the_design_verdict(fmus):
    root = ET.fromstring(zipfile.ZipFile(fmus("controller", 3)).read("modelDescription.xml"))
    assert "Envelope verdict: STABLE" in root.get("description")
    assert "Omega 0-1100 rad/s" in root.get("description")
    var = {v.get("name"): v for v in root.find("ModelVariables")}
    field = next(f for f in SCHEMA if f.name == "current.K_p_V_per_A")
    kp = var["current.K_p_V_per_A"]
    assert (kp.get("causality"), kp.get("variability"), kp.get("unit")) == ("parameter", "tunable", "V/A")
    assert float(kp.get("start")) == CFG["current.K_p_V_per_A"] and field.doc in kp.get("description")
    assert var["mprc.eps_i"].get("unit") == "V/(A s)" and float(var["mprc.eps_Omega"].get("start")) == 0.2
    clocks = {
        v.get("name"): float(v.get("intervalDecimal"))
        for v in root.find("ModelVariables")
        if v.tag == "Clock"
    }
    assert clocks == {"speed_task": 1e-3, "current_task": 5e-5}
    # the switch times name what they switch: every method's compensation, not only resonators
    for loop in ("current", "speed"):
        switch = var[f"{loop}_compensation_on_s"].get("description")
        assert f"{loop} loop's compensation" in switch and "resonators switch on" not in switch
    # the plant's disturbance amplitudes, and nothing of the controller
    plant = {
        v.get("name")
        for v in ET.fromstring(zipfile.ZipFile(fmus("plant", 3)).read("modelDescription.xml")).find(
            "ModelVariables"
        )
    }
    assert {"cogging[1].T_Nm", "flux[1].psi_d_Wb", "rotor.JrAr_kgm2", "gimbal.J_kgm2"} <= plant
    assert "mprc.eps_i" not in plant and "sampling.f_current_Hz" not in plant


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--what", "observer"], "invalid choice: 'observer'"),
        (["--fmi", "4"], "invalid choice: 4"),
        (["--preset", "paper"], "the design is unstable in its envelope"),
        (["--out", "{tmp}/a-file/x.fmu"], "is not a writable folder"),
        (["--out", "{tmp}/x.zip"], "expected a file name ending in .fmu"),
        (["--set", "mprc.eps_i=-1"], "mprc.eps_i = '-1' is invalid"),
        (["--initial-speed", "nan"], "--initial-speed nan is invalid"),
        (["--on", "-1"], "--on -1.0 is invalid"),
    ],
)
def test_bad_input_is_one_line_exit_code_2_and_leaves_no_fmu(tmp_path, capsys, argv, message):
    (tmp_path / "a-file").write_text("")
    args = {"--what": "closed-loop", "--out": str(tmp_path / "x.fmu")}
    for i in range(0, len(argv), 2):
        args[argv[i]] = argv[i + 1].replace("{tmp}", str(tmp_path))
    try:
        code = cli(["export-fmu", *[x for kv in args.items() for x in kv]])
    except SystemExit as exc:  # argparse's choices (one line, exit 2: mprc.cli._Parser)
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def _unwritable_folder(kind, tmp_path):
    """A folder no file can be made in, even by root: an immutable one (chattr +i), or /sys, whose mode
    bits say writable to root (os.access) while sysfs refuses new files."""
    import os
    import subprocess
    import tempfile

    if kind == "sysfs":
        folder = Path("/sys")
        try:
            os.close(tempfile.mkstemp(dir=folder)[0])
        except OSError:
            return folder, None
        pytest.skip("/sys takes files here")
    folder = tmp_path / "immutable"
    folder.mkdir()
    if subprocess.run(["chattr", "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available on this file system")
    return folder, lambda: subprocess.run(["chattr", "-i", str(folder)], check=True)


@pytest.mark.parametrize("kind", ["immutable", "sysfs"])
def test_an_unwritable_folder_is_refused_before_any_work(tmp_path, capsys, monkeypatch, kind):
    """--out in a folder that refuses files: one line naming --out, exit 2, nothing written; and before the
    envelope scan and the compiler (refused even with a compiler that does not exist)."""
    folder, undo = _unwritable_folder(kind, tmp_path)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    try:
        before = sorted(p.name for p in folder.iterdir())
        code = cli(["export-fmu", "--what", "closed-loop", "--out", str(folder / "x.fmu")])
        after = sorted(p.name for p in folder.iterdir())
    finally:
        if undo:
            undo()
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"--out {str(folder / 'x.fmu')!r} cannot be written" in err and "no C compiler" not in err
    assert after == before


@pytest.mark.parametrize(
    "cc, message", [("false", "compiling the FMU failed"), ("no-such-cc", "no C compiler")]
)
def test_a_compiler_that_fails_or_is_missing_is_one_line_and_leaves_no_fmu(
    tmp_path, capsys, monkeypatch, cc, message
):
    monkeypatch.setenv("CC", cc)
    code = cli(["export-fmu", "--what", "plant", "--out", str(tmp_path / "x.fmu")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_during_the_build_leaves_the_previous_fmu_and_nothing_else(tmp_path):
    """A real SIGINT while the compiler runs (a $CC that interrupts mprc, its parent): one line, exit 130,
    the FMU that was there unchanged, no staged file beside it, no build folder left in $TMPDIR."""
    import os
    import signal
    import subprocess
    import sys

    cc = tmp_path / "cc-interrupting"
    cc.write_text('#!/bin/sh\nkill -INT $PPID\nsleep 10\nexec cc "$@"\n')
    cc.chmod(0o755)
    out, tmp = tmp_path / "out", tmp_path / "tmp"
    out.mkdir()
    tmp.mkdir()
    (out / "x.fmu").write_bytes(b"the previous FMU")
    # SIGINT's default disposition in the child, so that Python turns it into KeyboardInterrupt as in a
    # terminal (a shell that starts pytest in the background, `pytest &`, hands it SIGINT ignored)
    proc = subprocess.run(
        [sys.executable, "-m", "mprc.cli", "export-fmu", "--what", "plant", "--out", str(out / "x.fmu")],
        env={**os.environ, "CC": str(cc), "TMPDIR": str(tmp)},
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip().splitlines() == ["mprc export-fmu: interrupted"]
    assert [p.name for p in out.iterdir()] == ["x.fmu"] and (
        out / "x.fmu"
    ).read_bytes() == b"the previous FMU"
    assert list(tmp.iterdir()) == []


def test_an_interrupt_while_the_fmu_is_zipped_leaves_no_partial_fmu(tmp_path, capsys, monkeypatch):
    """Ctrl-C after the compiler, while the zip is being written: the staged file is removed, no .fmu. (The
    compiler is replaced by a binary written at once: what is compiled plays no part here.)"""
    from mprc.deploy.fmu import export

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    def compiled(source_dir, files, defines, out):
        assert all((source_dir / f).is_file() for f in files)
        out.write_bytes(b"a binary")
        return ["cc"]

    monkeypatch.setattr(export, "compile_binary", compiled)
    monkeypatch.setattr(zipfile.ZipFile, "write", interrupted)
    code = cli(["export-fmu", "--what", "plant", "--out", str(tmp_path / "x.fmu")])
    assert code == 130 and capsys.readouterr().err.strip() == "mprc export-fmu: interrupted"
    assert list(tmp_path.iterdir()) == []


def test_a_plant_parameter_tuned_during_the_run_takes_effect_at_the_next_step(fmus):
    """The plant FMU with gimbal.J_kgm2 doubled at 0.1 s against mprc.sim.plant.Plant run in two stretches."""
    from mprc.sim.plant import Plant

    n, u = 2000, (-0.5, 8.0)
    changed = CFG.replace({"gimbal.J_kgm2": 2 * CFG["gimbal.J_kgm2"]})
    first = Plant(CFG, omega_rad_s=1.0)
    a = first.run(np.full(n, u[0]), np.full(n, u[1]), TI, ROTOR)
    state = first.state
    b = Plant(changed, **state).run(np.full(n, u[0]), np.full(n, u[1]), TI, ROTOR)
    unchanged = Plant(CFG, **state).run(np.full(n, u[0]), np.full(n, u[1]), TI, ROTOR)
    plant = Unit(fmus("plant", 2), "plant")
    plant.init(
        {
            "initial.omega_rad_s": 1.0,
            "initial.i_q_A": 0.0,
            "u_d_V": u[0],
            "u_q_V": u[1],
            "rotor_speed_rad_s": ROTOR,
        }
    )
    omega = []
    for k in range(2 * n):
        if k == n:
            plant.set({"gimbal.J_kgm2": changed["gimbal.J_kgm2"]})
        plant.step(k * TI, TI)
        omega.append(plant.get("omega_rad_s")[0])
    expected = np.concatenate([a.omega_rad_s, b.omega_rad_s])
    assert rel(omega, expected) <= REL_TOL
    assert rel(omega[n:], unchanged.omega_rad_s) > 1e6 * REL_TOL  # the change shows


@pytest.mark.parametrize(
    "value, same", [(None, True), (CFG["mprc.eps_i"], True), (2 * CFG["mprc.eps_i"], False)]
)
def test_a_controller_gain_tuned_during_the_run_retunes_it_without_a_bump(fmus, value, same):
    """Set in step mode, mprc.eps_i is applied at the next step: re-initialized and preloaded with the
    present outputs (the resonators restart). Its present value changes nothing; another changes the run."""

    def run(value):
        cl = Unit(fmus("closed-loop", 2), "loop")
        cl.init(
            {
                **start_values(CASES["case2"]),
                "current_compensation_on_s": 0.0,
                "speed_compensation_on_s": 0.0,
                "initial.omega_rad_s": 1.0,
                "omega_ref_rad_s": 1.0,
                "rotor_speed_rad_s": ROTOR,
            }
        )
        omega, u = [], []
        for k in range(200):
            if k == 100 and value is not None:
                cl.set({"mprc.eps_i": value})
            cl.step(k * 1e-3, 1e-3)
            omega.append(cl.get("omega_rad_s")[0])
            u.append(cl.get("u_q_V")[0])
        return np.array(omega), np.array(u)

    base, (omega, u) = run(None)[0], run(value)
    assert np.all(np.isfinite(omega)) and np.array_equal(omega[:100], base[:100])
    assert np.array_equal(omega, base) == same
    # no bump: the voltage moves at the retune no more than the ripple moves it between samples before
    assert np.max(np.abs(np.diff(u[99:102]))) <= np.max(np.abs(np.diff(u[50:100])))


def _unzipped_without_binary(path, folder):
    """The FMU at ``path`` extracted to ``folder`` with its binary removed: (description, the binary's path)."""
    from mprc.deploy.fmu.build import platform_folder, shared_library_suffix

    zipfile.ZipFile(path).extractall(folder)
    md = read_model_description(str(folder))
    fmi = int(md.fmiVersion[0])
    binary = (
        folder
        / "binaries"
        / platform_folder(fmi)
        / f"{md.coSimulation.modelIdentifier}{shared_library_suffix()}"
    )
    binary.unlink()
    return md, binary


def test_the_fmi3_sources_build_on_their_own_with_the_build_description(cli_fmu, tmp_path):
    """buildDescription.xml's files, definitions (the float build's MPRC_USE_FLOAT) and include folders,
    compiled by a plain `cc -O2` from the FMU's sources/ alone with the FMI headers: a binary that runs
    case 2 as mprc.simulate does in float (the CLI's export: its configuration and automatic schedules)."""
    import shutil
    import subprocess

    from mprc.deploy.fmu.build import fmi_headers

    out, _, changed, schedules = cli_fmu
    folder = tmp_path / "unzipped"
    md, binary = _unzipped_without_binary(out, folder)
    (files,) = md.buildConfigurations[0].sourceFileSets
    defines = [f"-D{d.name}" + (f"={d.value}" if d.value else "") for d in files.preprocessorDefinitions]
    includes = [f"-I{folder / 'sources' / d}" for d in files.includeDirectories]
    subprocess.run(
        [
            shutil.which("cc"),
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            "-shared",
            "-fPIC",
            "-fvisibility=hidden",
            *defines,
            *includes,
            f"-I{fmi_headers()}",
            *[str(folder / "sources" / f) for f in files.sourceFiles],
            "-o",
            str(binary),
            "-lm",
        ],
        check=True,
        capture_output=True,
    )
    assert binary.is_file() and defines == ["-DMPRC_USE_FLOAT"]
    res, k = closed_loop_run(folder, CASES["case2"], changed)
    r = reference(CASES["case2"], changed, "float", schedules)
    assert rel(res["omega_rad_s"][:-1], r["omega_rad_s"][k[:-1]]) <= REL_TOL


def test_the_fmi2_sources_build_on_their_own_without_link_time_optimization_and_compute_the_same(
    fmus, tmp_path, monkeypatch
):
    """The files FMI 2's description lists (SourceFiles), compiled from the FMU's sources/ alone with the FMI
    headers by a compiler that refuses -flto (as clang without its linker plugin does): the export's build
    falls back to separate compilation, and that binary runs the closed loop as mprc.simulate does, and bit
    for bit as the exported binary, which the host's cc (gcc) built with -flto."""
    from mprc.deploy.fmu.build import compile_binary

    path = fmus("closed-loop", 2)
    assert "-flto" in fmus.commands["closed-loop", 2, "double"]
    cc = tmp_path / "cc-without-lto"
    cc.write_text('#!/bin/sh\nfor a in "$@"; do [ "$a" = -flto ] && exit 1; done\nexec cc "$@"\n')
    cc.chmod(0o755)
    folder = tmp_path / "src"
    md, binary = _unzipped_without_binary(path, folder)

    def run(fmu):
        return simulate_fmu(
            str(fmu), stop_time=0.1, output_interval=1e-3, start_values={"rotor_speed_rad_s": ROTOR}
        )

    lto_run = run(path)
    monkeypatch.setenv("CC", str(cc))
    cmd = compile_binary(
        folder / "sources", md.buildConfigurations[0].sourceFileSets[0].sourceFiles, {}, binary
    )
    assert "-flto" not in cmd and cmd[0] == str(cc)
    plain_run = run(folder)
    for name in ("omega_rad_s", "i_q_A", "u_q_V"):
        assert np.array_equal(plain_run[name], lto_run[name]), name
    r = mprc.simulate(
        CFG,
        Scenario(
            duration_s=0.1,
            rotor_speed=Profile.constant(ROTOR),
            current_compensation_on_s=0.0,
            speed_compensation_on_s=0.0,
        ),
    )
    k = np.round(plain_run["time"] / TI).astype(int)[:-1]
    assert rel(plain_run["omega_rad_s"][:-1], r["omega_rad_s"][k]) <= REL_TOL
    assert np.ptp(plain_run["omega_rad_s"]) > 0  # a run that moves


def test_tunable_parameters_are_found_as_monomials_of_the_configuration():
    """`mprc.deploy.fmu.parameters.tunables` on a made-up struct: a copy, a scale, a product of two keys (as a
    resonator gain eps_v eps_Omega would be) and a field that is not a monomial (a period 1/f)."""
    import ctypes as C

    from mprc.deploy.fmu.parameters import tunables

    class S(C.Structure):
        _fields_ = [
            ("gain", C.c_double),
            ("v_max", C.c_double),
            ("rotor_gain", C.c_double),
            ("ts", C.c_double),
            ("rows", C.c_double * 2),
        ]

    def build(cfg):
        return S(
            cfg["mprc.eps_i"],
            cfg["inverter.V_dc_V"] / 3**0.5,
            cfg["mprc.eps_v"] * cfg["mprc.eps_Omega"],
            1 / cfg["sampling.f_current_Hz"],
            (cfg["cogging"][0]["T_Nm"], 0.0),
        )

    params, assignments = tunables(CFG, build)
    assert [p.key for p in params] == [
        "cogging[1].T_Nm",
        "inverter.V_dc_V",
        "mprc.eps_i",
        "mprc.eps_v",
        "mprc.eps_Omega",
    ]
    by_path = {a.path: a for a in assignments}
    assert set(by_path) == {"gain", "v_max", "rotor_gain", "rows[0]"}  # not ts: 1/f is no monomial
    product = by_path["rotor_gain"]
    assert sorted(params[k].key for k in product.keys) == ["mprc.eps_Omega", "mprc.eps_v"]
    assert product.coef == CFG["mprc.eps_v"] * CFG["mprc.eps_Omega"] and product.scaled


@pytest.mark.parametrize("kind", ("controller", "closed-loop"))
def test_the_tunable_assignments_come_in_the_structs_order_whatever_the_string_hashing(kind):
    """Two exports of one design write the same mprc_fmu_model.h (and so the same token and binary): the
    assignments of `tunables` are in the struct's order, in processes of different PYTHONHASHSEED."""
    import os
    import subprocess
    import sys

    code = (
        "from mprc.config import preset; from mprc.deploy.fmu.export import _builders; "
        "from mprc.deploy.fmu.parameters import flatten, tunables; from mprc.sim.scenario import Scenario; "
        f"build = _builders({kind!r}, None, Scenario()); cfg = preset('corrected'); "
        "order = [p for p, _, _ in flatten(build(cfg))]; paths = [a.path for a in tunables(cfg, build)[1]]; "
        "print(paths == sorted(paths, key=order.index), *paths)"
    )
    runs = [
        subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "PYTHONHASHSEED": str(seed)},
        ).stdout
        for seed in range(4)
    ]
    assert runs[0].startswith("True ") and runs == runs[:1] * 4, runs


def test_flatten_reads_every_scalar_as_getattr_does():
    """`parameters.flatten` (one struct.unpack_from over a layout made once per struct type) gives what
    walking the struct member by member gives: the units' structs in both precisions, a struct of every
    plain scalar type, and one with members unpack cannot read (a union, an array of arrays: walked)."""
    import ctypes as C

    from mprc.deploy.fmu.export import _builders
    from mprc.deploy.fmu.parameters import _layout, _walk, flatten

    def same(obj, values=True):
        a, b = list(flatten(obj)), list(_walk(obj))
        assert [(p, t) for p, t, _ in a] == [(p, t) for p, t, _ in b]
        assert not values or (a == b and [type(v) for *_, v in a] == [type(v) for *_, v in b])
        return a

    scenario = Scenario(
        speed_ref=Profile.constant(1.0), current_compensation_on_s=0.1, speed_compensation_on_s=0.1
    )
    for kind in ("controller", "plant", "closed-loop"):
        for precision in ("double", "float"):
            assert len(same(_builders(kind, None, scenario)(CFG, precision))) > 50

    class Row(C.Structure):
        _fields_ = [("b", C.c_bool), ("x", C.c_float)]

    class Plain(C.Structure):
        _fields_ = [
            ("d", C.c_double),
            ("c", C.c_char),
            ("u8", C.c_uint8),
            ("i16", C.c_int16),
            ("u", C.c_uint),
            ("l", C.c_long),
            ("ul", C.c_ulonglong),
            ("rows", Row * 2),
            ("f", C.c_float * 3),
        ]

    class Mixed(C.Structure):
        _fields_ = [
            ("d", C.c_double),
            ("u", type("U", (C.Union,), {"_fields_": [("i", C.c_int), ("f", C.c_float)]})),
            ("m", (C.c_double * 2) * 2),
        ]

    plain = Plain(
        -0.0,
        b"z",
        255,
        -7,
        4000000000,
        -(2**40),
        2**63,
        (Row(True, 0.1), Row(False, -1e30)),
        (1.5, float("inf"), float("-inf")),
    )
    assert same(plain)[0] == ("d", C.c_double, -0.0) and _layout(Plain)[1] is not None
    mixed = same(
        Mixed(2.5), values=False
    )  # the union and the inner arrays are objects (compared by identity)
    assert (
        [p for p, *_ in mixed] == ["d", "u", "m[0]", "m[1]"]
        and mixed[0][2] == 2.5
        and _layout(Mixed)[1] is None
    )
