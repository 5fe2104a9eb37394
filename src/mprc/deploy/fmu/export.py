"""`export_fmu`: the controller, the plant or the closed loop of a configuration as an FMI 2 or 3 co-simulation FMU."""

from __future__ import annotations

import math
import os
import tempfile
import zipfile
from pathlib import Path

from mprc.config import Config
from mprc.errors import InputError
from mprc.deploy.export_c import (
    _check_name,
    _version,
    checked_scan,
    design_header,
    testbench_header,
    verdict_text,
    warn_marginal,
)
from mprc.deploy.fmu.build import compile_binary, platform_folder, shared_library_suffix
from mprc.deploy.fmu.model_description import Description, build_description, model_description
from mprc.deploy.fmu.parameters import flatten, tunables
from mprc.deploy.fmu.sources import C_FILES, core_sources, model_header, wrapper_sources
from mprc.deploy.fmu.variables import KINDS, clocks, variables
from mprc.outputs import atomic_path
from mprc.sim.scenario import Profile, Scenario
from mprc.config.schedules import Schedule

__all__ = ["export_fmu", "KINDS", "FMI_VERSIONS", "check_out_path"]

FMI_VERSIONS = (2, 3)
_WHAT = {
    "controller": "the gimbal servo controller (speed PI at the speed rate over d/q current PIs at the current rate, "
    "with the phase-shift resonators): speeds and currents in, voltages and iq_ref out",
    "plant": "the gimbal PMSM with its periodic disturbances (cogging, flux harmonics, load and rotor torques, "
    "friction): voltages and rotor speed in, currents, speed and angles out",
    "closed-loop": "the whole mprc simulate loop (plant, sensors, inverter, controller): speed reference and "
    "rotor speed in, the loop's signals out",
}


def check_out_path(out) -> Path:
    """``out`` as the FMU to write: a ``.fmu`` name in a folder that exists and can be written (InputError).

    Writable means a file can be made there: the check makes one and removes it, since the mode bits
    (``os.access``) say yes to root where the file system refuses files anyway (``/sys``, ``/proc``),
    and the FMU would otherwise be built in full before the write fails."""
    out = Path(out)
    if out.suffix != ".fmu":
        raise InputError(f"--out {str(out)!r} is invalid: expected a file name ending in .fmu")
    if out.is_dir():
        raise InputError(f"--out {str(out)!r} is a directory: expected a file name ending in .fmu")
    parent = out.parent
    refused = f"--out {str(out)!r} cannot be written: {str(parent)!r} is not a writable folder"
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(refused)
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{out.name}.", dir=parent)
    except OSError as exc:
        raise InputError(f"{refused} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return out


def _builders(kind: str, schedules, scenario: Scenario):
    """Config -> the unit's ctypes struct as the simulator builds it, in the given precision;
    ``schedules`` resolved (`mprc.analysis.schedule_resolution.choose_schedules`)."""
    from mprc.sim.kernel import c_servo_params, plant_params, sim_config
    from mprc.controllers.from_config import controller_params

    if kind == "controller":
        return lambda cfg, precision="double": c_servo_params(controller_params(cfg, schedules), precision)
    if kind == "plant":
        return lambda cfg, precision="double": plant_params(cfg)
    return lambda cfg, precision="double": sim_config(cfg, scenario, schedules, precision)


def export_fmu(
    cfg: Config,
    kind: str,
    fmi: int,
    out,
    schedules: dict[str, Schedule] | None = None,
    *,
    precision: str = "double",
    name: str | None = None,
    origin: str = "the corrected preset",
    schedule_sources: dict[str, str] | None = None,
    record=None,
    allow_unstable: bool = False,
    initial_speed_rad_s: float = 1.0,
    compensation_on_s: float = 0.0,
    warn=None,
) -> Path:
    """Write the ``kind`` unit of ``cfg`` as a co-simulation FMU to ``out`` (complete, or nothing).

    Parameters
    ----------
    cfg : Config
    kind : {"controller", "plant", "closed-loop"}
    fmi : {2, 3}
        FMI version.
    out : path
        The ``.fmu`` file; replaced only when the whole FMU is built.
    schedules, origin, schedule_sources, record, allow_unstable
        As `mprc.deploy.export_c.export_c`: the design is scanned over its envelope (the ``record``'s)
        and refused when unstable anywhere unless ``allow_unstable`` (not for the plant, which
        holds no controller).
    precision : {"double", "float"}
        The controller's scalar (the plant integrates in double).
    name : str, optional
        The model identifier (the binary's name); default ``mprc_<kind>``.
    initial_speed_rad_s : float
        The start values of the initial state: the PI loop's steady state at this gimbal speed.
    compensation_on_s : float
        The start value of the times the method's compensation of the current and the speed loop
        switches on [s from the start].
    warn : callable, optional
        Called with a line when the design is marginal (`mprc.deploy.export_c.warn_marginal`; the
        description says so too).

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    InputError
        A bad kind, FMI version, precision, name or output path, an unstable design, no compiler.
    """
    from mprc.analysis.schedule_resolution import choose_schedules
    from mprc.controllers.steady_state import steady_state

    if kind not in KINDS:
        raise InputError(f"--what {kind!r} is invalid: expected one of {', '.join(KINDS)}")
    if fmi not in FMI_VERSIONS:
        raise InputError(f"--fmi {fmi!r} is invalid: expected 2 or 3")
    if precision not in ("double", "float"):
        raise InputError(f"--precision {precision!r} is invalid: expected double or float")
    if not math.isfinite(initial_speed_rad_s):
        raise InputError(
            f"--initial-speed {initial_speed_rad_s!r} is invalid: expected a finite speed [rad/s]"
        )
    if not compensation_on_s >= 0:  # inf: never
        raise InputError(f"--on {compensation_on_s!r} is invalid: expected a time >= 0 s (inf: never)")
    identifier = _check_name(name or "mprc_" + kind.replace("-", "_"))
    out = check_out_path(out)
    scan = None if kind == "plant" else checked_scan(cfg, schedules, record, allow_unstable)
    if scan is not None:
        warn_marginal(cfg, scan, warn)
    scenario = Scenario(
        speed_ref=Profile.constant(initial_speed_rad_s),
        current_compensation_on_s=compensation_on_s,
        speed_compensation_on_s=compensation_on_s,
    )
    build = _builders(kind, schedules if kind == "plant" else choose_schedules(cfg, schedules), scenario)
    params, assignments = tunables(cfg, build)
    ss = steady_state(cfg, initial_speed_rad_s)
    initial = {"omega_rad_s": ss.omega_rad_s, "i_q_A": ss.i_q_A, "u_d_V": ss.u_d_V, "u_q_V": ss.u_q_V}
    vars_ = variables(kind, params, initial, compensation_on_s)
    clock_list = clocks(kind, cfg["sampling.f_speed_Hz"], cfg["sampling.f_current_Hz"]) if fmi == 3 else []
    settings = {
        "TS_S": cfg.T_current_s,
        "SPEED_DIVIDER": cfg.speed_divider,
        "SPEED_DELAY_TICKS": cfg["sampling.speed_delay_ticks"],
        "RK4_SUBSTEPS": cfg["sampling.rk4_substeps"],
    }
    ctypes_of = {p: t.__name__ for p, t, _ in flatten(build(cfg, precision))}
    header, token = model_header(kind, vars_, params, assignments, ctypes_of, settings, bool(clock_list))
    files = {**core_sources(kind), **wrapper_sources(kind, fmi), "mprc_fmu_model.h": header}
    if kind != "controller":
        files["mprc_design_testbench.h"] = testbench_header(cfg, scenario)
    if kind != "plant":
        files["mprc_design.h"] = design_header(
            cfg,
            schedules,
            origin=origin,
            schedule_sources=schedule_sources,
            scan=scan,
            saturates=None if record is None else record.saturates,
        )
    compile_list = [*C_FILES[kind][0], "mprc_fmu.c", *C_FILES[kind][1], f"fmi{fmi}.c"]
    defines = {"MPRC_USE_FLOAT": ""} if precision == "float" else {}
    if scan is None:
        verdict = "The plant holds no controller: no design to check."
    else:
        verdict = " ".join(verdict_text(cfg, scan, None if record is None else record.saturates))
    fixed = (
        "integers and switches" if kind == "plant" else "integers, switches, sampling rates and the schedules"
    )
    description = (
        f"mprc {kind}: {_WHAT[kind]}. From {origin}; FMI {fmi} co-simulation, "
        f"{'' if kind == 'plant' else f'controller in {precision}, '}"
        f"advancing in whole current periods of {cfg.T_current_s:g} s. {len(params)} configuration fields "
        f"are tunable parameters (the others, {fixed}, are as exported). {verdict}"
    )
    # the closed loop is exact at any step (1 ms: one speed period); the others exchange every current period
    default_step = cfg.T_speed_s if kind == "closed-loop" else cfg.T_current_s
    d = Description(
        identifier, token, description, _version(), cfg.T_current_s, default_step, compile_list, clock_list
    )
    xml = model_description(vars_, d, fmi)
    if fmi == 3:
        files["buildDescription.xml"] = build_description(d, defines).decode()
    with tempfile.TemporaryDirectory(prefix="mprc-fmu-") as tmp:
        src = Path(tmp) / "sources"
        for rel, text in files.items():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            (src / rel).write_text(text)
        binary = Path(tmp) / f"{identifier}{shared_library_suffix()}"
        compile_binary(src, compile_list, defines, binary)
        with atomic_path(out) as staged:
            with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", xml)
                z.write(binary, f"binaries/{platform_folder(fmi)}/{binary.name}")
                for rel in sorted(files):
                    z.write(src / rel, f"sources/{rel}")
    return out
