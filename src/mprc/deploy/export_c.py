"""Export a controller design as C: const data for the embeddable library ``mprc_control``.

``export_c(cfg, out_dir)`` writes

- ``<name>.h``: the design as constant data, ``static const mprc_servo_params <name>_params``
  (gains, sampling periods, limits, MPRC gains, enable mask, the four phase-schedule tables)
  and macros for the task rates, each value with a comment saying where it came from (the
  configuration field and its source in the paper, or how it was derived);
- ``main.c``: an example of the 20 kHz PWM interrupt and 1 kHz speed task around the library.

Before writing, ``export_c`` scans the complete discrete loop over the design's envelope
(`mprc.analysis.envelope.stability_scan`, 10 x 45 points, 0.4 s warm) and refuses a design
unstable anywhere in it unless ``allow_unstable``; the header records the verdict, the
envelope and the worst point (``<NAME>_ENVELOPE_STABLE``, ``<NAME>_WORST_SPECTRAL_RADIUS``).

Every number is written as the shortest decimal that reads back as the same double and is
converted to ``mprc_real`` by a cast, so a double build holds exactly the values the Python
simulation uses and a float build rounds them exactly as the simulator's float build does.

``write_testbench(cfg, scenario, out_dir)`` writes a host test bench (``<name>_testbench.h``
and ``testbench.c``) that runs the exported design in closed loop against the simulated plant
of ``core/sim/src/plant.c`` and ``sim.c``; ``tests/test_export_c.py`` compiles it against the
standalone library and compares it with ``mprc.simulate``.

The C text of every file is a template of ``templates/`` (package data: ``design.h.in`` with
``resonator_row.h.in``, ``rc_row.h.in`` and ``verdict_macros.h.in``, ``main.c.in``, ``testbench.h.in``,
``testbench.c.in``), filled by `mprc.deploy.c_template.fill`; this module computes the values and their
comments.
"""

from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

from mprc.sim.binding import BANK_ENUMS, PI_FORM_ENUM
from mprc.config.bank import default_gain
from mprc.config import SCHEMA, Config
from mprc.deploy.c_template import fill, template
from mprc.errors import InputError
from mprc.config.schedules import Schedule, paper_schedule
from mprc.controllers.schedule_choice import method_schedules
from mprc.controllers.methods import method as registered

__all__ = [
    "design_header",
    "envelope_scan",
    "checked_scan",
    "warn_marginal",
    "verdict_text",
    "example_main",
    "export_c",
    "write_testbench",
    "testbench_header",
    "testbench_main",
]

_DEFAULTS = {f.name: f.default for f in SCHEMA}
_DOCS = {f.name: f.doc for f in SCHEMA}

#: where the paper's schedules come from, for the comments of the tables: by loop and angle source
_PAPER_SOURCES = {
    "current": "paper eq. (34): theta = -pi/2 below omega = 6.5 rad/s, 0 above; breakpoints scaled to the "
    "resonant frequency",
    "speed": "paper eq. (35): theta = -pi/2 below omega = 6.3 rad/s, 0 above; breakpoints scaled to the "
    "resonant frequency",
    "external": "paper eq. (36): theta = -pi/2 below Omega = 382 rad/s, 0 up to 910 rad/s, pi/2 above "
    "(in rotor speed: the resonant frequency, for any order)",
}

_C_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _num(x: float) -> str:
    """A C double literal that reads back as exactly ``x``."""
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"value {x!r} cannot be exported: expected a finite number")
    text = repr(x)
    return text if any(c in text for c in ".en") else text + ".0"


def _comment(text: str) -> str:
    return text.replace("*/", "* /")


def _wrapped_comment(text: str, indent: str, width: int = 100) -> list[str]:
    body = textwrap.wrap(_comment(text), width - len(indent) - 6)
    if len(body) == 1:
        return [f"{indent}/* {body[0]} */"]
    return [f"{indent}/* {body[0]}"] + [f"{indent} * {line}" for line in body[1:]] + [f"{indent} */"]


def _table(field: str, items: list[str], unit: str, per_line: int = 4) -> list[str]:
    indent = "            "
    if len(items) <= per_line:
        return [f"{indent}.{field} = {{" + ", ".join(items) + f"}}, /* {unit} */"]
    rows = [", ".join(items[i : i + per_line]) for i in range(0, len(items), per_line)]
    return (
        [f"{indent}.{field} = {{ /* {unit} */"] + [f"{indent}    {row}," for row in rows] + [f"{indent}}},"]
    )


def _shown(value) -> str:
    """A configuration value as the header's comments write it: true/false, %g for a float."""
    if isinstance(value, bool):
        return str(value).lower()
    return f"{value:g}" if isinstance(value, float) else str(value)


def _field(cfg: Config, key: str) -> str:
    """'key = value: doc' and, when the value is not the paper preset's, what the paper has."""
    value, default = cfg[key], _DEFAULTS[key]
    note = f" [set by this design; the paper preset has {_shown(default)}]" if value != default else ""
    return f"{key} = {_shown(value)}{note}: {_DOCS[key]}"


def _check_name(name: str) -> str:
    if not _C_NAME.match(name):
        raise InputError(f"--name {name!r} is invalid: expected a C identifier (letters, digits, _)")
    return name


def _schedule_source(d, sched: Schedule, pole_pairs: int, given: str | None) -> str:
    if sched == paper_schedule(d, pole_pairs):
        return _PAPER_SOURCES["external" if d.external else d.loop]
    return given or "given to the exporter"


def _row_source(cfg: Config, i: int, d) -> str:
    """Where a bank row's gain and fade band come from."""
    row = cfg["resonator"][i]
    if row["gain"] is not None:
        gain = f"resonator[{i + 1}].gain = {d.gain:g}"
    else:
        fields, _ = default_gain(cfg, d.loop, d.angle)
        gain = "; ".join(_field(cfg, f) for f in fields)
        if len(fields) > 1:  # the product of eq. 24
            gain = f"{' '.join(f.split('.')[-1] for f in fields)} (eq. 24), {gain}"
    band = (
        ""
        if d.low_speed == "none"
        else f"; fade band {d.fade_low_rad_s:g} to {d.fade_high_rad_s:g} rad/s"
        + (
            ""
            if row["fade_low_rad_s"] is not None or row["fade_high_rad_s"] is not None
            else " (mprc.fade_low_rad_s, mprc.fade_high_rad_s)"
        )
    )
    return f"resonator[{i + 1}] {d.name}: {d.loop} loop, order {d.order} of the {d.angle} angle; gain {gain}{band}"


def design_header(
    cfg: Config,
    schedules: dict[str, Schedule] | None = None,
    *,
    name: str = "mprc_design",
    origin: str = "the paper preset",
    schedule_sources: dict[str, str] | None = None,
    scan=None,
    saturates: bool | None = None,
    method: str = "mprc",
    analysis: list[str] | None = None,
) -> str:
    """The C header holding the design of ``cfg`` (and ``schedules``; default the paper's).

    Parameters
    ----------
    cfg : Config
        The configuration whose controller is exported.
    schedules : dict of str -> Schedule, optional
        Phase schedule of each resonator; default: the paper's eqs. (34)-(36).
    name : str
        Prefix of the file's symbols: ``<name>_params``, ``<NAME>_*`` macros.
    origin : str
        How the configuration was chosen (for the file's first comment), e.g. ``preset corrected``.
    schedule_sources : dict of str -> str, optional
        Where each non-paper schedule came from (a file, an analysis), for its comment.
    scan : mprc.analysis.envelope.StabilityScan, optional
        The envelope scan of this design: its verdict, envelope and worst point go into the
        header (UNSTABLE in capitals when it is); None: the header says it was not analysed.
    saturates : bool, optional
        ``mprc design``'s saturation verdict over the envelope (a schedule file's ``[design]``),
        when known.
    method : str
        The method exported (of the registry, `mprc.controllers.methods`; its parameters:
        `mprc.controllers.from_config.controller_params`).
    analysis : list of str, optional
        The header's lines on the design's analysis, instead of the envelope scan's (eso, rc).
    """
    from mprc.controllers.from_config import controller_params
    from mprc.analysis.schedule_resolution import choose_schedules

    name = _check_name(name)
    up = name.upper()
    schedules = choose_schedules(cfg, schedules)  # every row's, as the controller runs them
    m = registered(method)
    sp = controller_params(cfg, schedules, m.name)
    sources = schedule_sources or {}
    f_i, f_v = cfg["sampling.f_current_Hz"], cfg["sampling.f_speed_Hz"]
    limit = cfg["inverter.limit"]

    def R(x):
        return f"{up}_R({_num(x)})"

    rows = [
        (
            "ts_current_s",
            R(sp.ts_current_s),
            f"current-loop period [s]: 1 / sampling.f_current_Hz; {_field(cfg, 'sampling.f_current_Hz')}",
        ),
        (
            "ts_speed_s",
            R(sp.ts_speed_s),
            f"speed-loop period [s]: {cfg.speed_divider} current periods = 1 / sampling.f_speed_Hz; "
            f"{_field(cfg, 'sampling.f_speed_Hz')}",
        ),
        ("kp_current_V_per_A", R(sp.kp_current_V_per_A), _field(cfg, "current.K_p_V_per_A")),
        ("ki_current_V_per_As", R(sp.ki_current_V_per_As), _field(cfg, "current.K_i_V_per_As")),
        ("kp_speed_As_per_rad", R(sp.kp_speed_As_per_rad), _field(cfg, "speed.K_p_As_per_rad")),
        ("ki_speed_A_per_rad", R(sp.ki_speed_A_per_rad), _field(cfg, "speed.K_i_A_per_rad")),
        (
            "v_max_V",
            R(sp.v_max_V),
            (
                f"circular voltage limit [V], derived: inverter.V_dc_V / sqrt(3) = {cfg['inverter.V_dc_V']:g} V / sqrt(3) "
                f"(inverter.limit = true); {_field(cfg, 'inverter.V_dc_V')}"
            )
            if limit
            else "0: no voltage limit (inverter.limit = false)",
        ),
        ("iq_max_A", R(sp.iq_max_A), _field(cfg, "speed.i_q_max_A")),
        ("pole_pairs", R(sp.pole_pairs), _field(cfg, "motor.pole_pairs")),
        ("hold_decay_s", R(sp.hold_decay_s), _field(cfg, "mprc.hold_decay_s")),
        ("current_form", PI_FORM_ENUM[sp.current_form], _field(cfg, "current.form")),
        ("speed_form", PI_FORM_ENUM[sp.speed_form], _field(cfg, "speed.form")),
        (
            "n_resonators",
            str(len(sp.resonators)),
            "rows of the bank: the [[resonator]] rows of the configuration",
        ),
    ]
    return fill(
        template("design.h.in"),
        NAME=name,
        NAME_UPPER=up,
        GENERATED=[
            " * " + line
            for line in textwrap.wrap(
                _comment(f"Generated by `mprc export-c` (mprc {_version()}) from {origin}."), 92
            )
        ],
        SET_ANGLE=(
            [
                " *       mprc_servo_set_angle(&servo, theta_m_rad);   (the repetitive controllers' gimbal angle)"
            ]
            if m.reads_angle
            else []
        ),
        ANALYSIS=analysis if analysis is not None else _verdict_comment(cfg, scan, saturates),
        ASSUMPTIONS=[
            f" *   {line}"
            for key in ("sensors.speed_chain", "sampling.speed_delay_ticks", "inverter.delay_periods")
            for line in textwrap.wrap(_comment(_field(cfg, key)), 92, subsequent_indent="  ")
        ],
        F_CURRENT_HZ=_num(f_i),
        F_SPEED_HZ=_num(f_v),
        SPEED_DIVIDER=str(cfg.speed_divider),
        SPEED_DELAY_TICKS=str(cfg["sampling.speed_delay_ticks"]),
        VERDICT_MACROS=_verdict_macros(up, scan),
        PARAMS=[
            line
            for field, value, source in rows
            for line in (*_wrapped_comment(source, "    "), f"    .{field} = {value},")
        ],
        BANK_NOTE=""
        if m.uses_bank or not m.compensates_with
        else f" (none: this design compensates with the {m.compensates_with})",
        RESONATORS=[
            line
            for i, d in enumerate(sp.resonators)
            for line in _resonator_row(cfg, i, d, sp.schedules[d.name], sources.get(d.name), R)
        ],
        ESO_NOTE=(
            ": eso.bandwidth_rad_s, b0 = motor.K_T_Nm_per_A / gimbal.J_kgm2"
            if sp.eso.on
            else ": not part of this design"
        ),
        ESO_ON=str(sp.eso.on),
        ESO_BANDWIDTH=R(sp.eso.bandwidth_rad_s),
        ESO_B0=R(sp.eso.b0_rad_s2_per_A),
        ESO_GAIN=R(sp.eso.gain_As_per_rad),
        ESO_GAIN_NOTE=(
            f": eso.controller_bandwidth_rad_s = {cfg['eso.controller_bandwidth_rad_s']:g} rad/s over b0"
            if sp.eso.on
            else ""
        ),
        ESO_N_HARMONICS=str(len(sp.eso.harmonics)),
        ESO_HARMONICS=", ".join(f"{{{BANK_ENUMS['angle'][a]}, {o}}}" for a, o in sp.eso.harmonics) or "{0}",
        ESO_HARMONICS_NOTE=(
            f": eso.harmonics = {cfg['eso.harmonics']}; w_h = eso.harmonic_bandwidth_rad_s (0: w_o / 25)"
            if sp.eso.harmonics
            else ": none"
        ),
        ESO_HARMONIC_BANDWIDTH=R(sp.eso.harmonic_bandwidth_rad_s),
        ESO_HARMONIC_MIN=R(sp.eso.harmonic_min_rad_s),
        RC_NOTE=": rc.* of the configuration" if sp.rc else ": not part of this design",
        N_RC=str(len(sp.rc)),
        RC_EMPTY="" if sp.rc else "{0}",
        RC_ROWS=[
            line
            for d in sp.rc
            for line in fill(
                template("rc_row.h.in"),
                ANGLE=BANK_ENUMS["angle"][d.angle],
                ORDER=str(d.order),
                N_BINS=str(d.n_bins),
                GAIN=R(d.gain),
                Q=R(d.q),
                LEAD_SAMPLES=R(d.lead_samples),
            ).splitlines()
        ],
        FF_NOTE=": ff.table_A of the configuration (mprc calibrate)"
        if sp.ff.table_A
        else ": not part of this design",
        FF_N_BINS=str(len(sp.ff.table_A)),
        FF_ORDER=str(sp.ff.order),
        FF_TABLE=(
            [line[4:] for line in _table("table_A", [R(v) for v in sp.ff.table_A], "[A]")]
            if sp.ff.table_A
            else ["        .table_A = {0},"]
        ),
    )


def _resonator_row(cfg: Config, i: int, d, sched: Schedule, given_source: str | None, R) -> list[str]:
    """The initializer of bank row ``i`` (definition ``d``, schedule ``sched``), with its comments."""
    src = _schedule_source(d, sched, cfg["motor.pole_pairs"], given_source)
    kind = "linear between points, clamped" if sched.interpolate else "piecewise constant"
    axes = (
        " | ".join(f"MPRC_AXIS_{a.upper()}" for a in ("d", "q") if a in d.axes)
        if d.loop == "current"
        else "0u"
    )
    return fill(
        template("resonator_row.h.in"),
        SOURCE=_wrapped_comment(_row_source(cfg, i, d), "        "),
        LOOP=BANK_ENUMS["loop"][d.loop],
        ANGLE=BANK_ENUMS["angle"][d.angle],
        ORDER=str(d.order),
        AXES=axes,
        LOW_SPEED=BANK_ENUMS["low_speed"][d.low_speed],
        GAIN=R(d.gain),
        FADE_LOW=R(d.fade_low_rad_s),
        FADE_HIGH=R(d.fade_high_rad_s),
        SCHEDULE_SOURCE=_wrapped_comment(f"{d.name}: {src}; {kind}", "            "),
        N_POINTS=str(len(sched.frequency_rad_s)),
        INTERPOLATE=str(int(sched.interpolate)),
        W_TABLE=[
            "    " + line for line in _table("w_rad_s", [R(w) for w in sched.frequency_rad_s], "[rad/s]")
        ],
        THETA_TABLE=["    " + line for line in _table("theta_rad", [R(t) for t in sched.theta_rad], "[rad]")],
    ).splitlines()


def verdict_text(cfg: Config, scan, saturates: bool | None) -> tuple[str, str]:
    """The envelope scan's verdict in words (loud when unstable; marginal: `envelope_verdict`) and the
    saturation sentence, as the exported header and the FMU's description give them."""
    from mprc.analysis.envelope_verdict import envelope_verdict

    w, env = scan.worst, _envelope_text(scan)
    verdict = envelope_verdict(cfg, scan)
    where = (
        f"worst spectral radius {w['spectral_radius']:.6f} (margin 1 - rho = {w['margin']:.2e}) at "
        f"omega {w['omega_rad_s']:.3g} rad/s, Omega {w['Omega_rad_s']:.0f} rad/s ({w['mode']})"
    )
    sat = {
        None: "not predicted here (mprc design predicts it)",
        True: "PREDICTED by mprc design at some "
        "envelope points: the inverter or the current limit clips the MPRC there",
        False: "none predicted by mprc design",
    }[saturates]
    if verdict.verdict == "marginal":
        body = (
            f"Envelope verdict: MARGINAL. The complete discrete loop (PI and every resonator, frozen) is stable "
            f"at all {scan.spectral_radius.size} points of {env}, but slowly; {where}: {verdict.detail()}."
        )
    elif scan.stable:
        body = (
            f"Envelope verdict: STABLE. The complete discrete loop (PI and every resonator, frozen) is stable "
            f"at all {scan.spectral_radius.size} points of {env}; {where}."
        )
    else:
        body = (
            f"UNSTABLE DESIGN, exported with --allow-unstable: the complete discrete loop is UNSTABLE at "
            f"{int((scan.spectral_radius >= 1.0).sum())} of {scan.spectral_radius.size} points of {env}; "
            f"{where}. Do not fly this design: its resonators diverge where it is unstable."
        )
    return body, f"Saturation: {sat}."


def _verdict_comment(cfg: Config, scan, saturates: bool | None) -> list[str]:
    """The header's lines on the envelope scan's verdict (loud when unstable)."""
    if scan is None:
        return [" * Envelope verdict: not analysed (mprc export-c scans the envelope before it writes)."]
    body, sat = verdict_text(cfg, scan, saturates)
    prefix = " * " if scan.stable else " * !!! "
    banner = [] if scan.stable else [" * " + "!" * 88]
    lines = [prefix + line for line in textwrap.wrap(_comment(body), 96 - len(prefix))]
    return banner + lines + banner + [f" * {line}" for line in textwrap.wrap(sat, 92)]


def _envelope_text(scan) -> str:
    w, W = scan.omegas_rad_s, scan.rotor_speeds_rad_s
    return f"the envelope |omega| {w.min():g}-{w.max():g} rad/s x Omega {W.min():g}-{W.max():g} rad/s"


def _verdict_macros(up: str, scan) -> list[str]:
    """The envelope scan's verdict, worst spectral radius and envelope as macros (``verdict_macros.h.in``)."""
    if scan is None:
        return []
    w, W = scan.omegas_rad_s, scan.rotor_speeds_rad_s
    return fill(
        template("verdict_macros.h.in"),
        NAME_UPPER=up,
        STABLE=str(int(scan.stable)),
        WORST_SPECTRAL_RADIUS=_num(scan.worst["spectral_radius"]),
        OMEGA_MIN=_num(w.min()),
        OMEGA_MAX=_num(w.max()),
        ROTOR_MIN=_num(W.min()),
        ROTOR_MAX=_num(W.max()),
    ).splitlines()


def envelope_scan(
    cfg: Config, schedules: dict[str, Schedule] | None = None, omega_range_rad_s=None, rotor_range_rad_s=None
):
    """The stability scan `export_c` makes of a design over its envelope (default the design defaults').

    Parameters
    ----------
    cfg : Config
    schedules : dict of str -> Schedule, optional
        The design's phases by name; a resonator without one has its row's
        (`mprc.analysis.schedule_resolution.choose_schedules`: what the controller runs).
    omega_range_rad_s, rotor_range_rad_s : (float, float), optional
        The envelope (e.g. a schedule file's `mprc.config.schedules.DesignRecord`); default
        ``GIMBAL_RANGE_RAD_S`` and ``ROTOR_RANGE_RAD_S``.

    Returns
    -------
    mprc.analysis.envelope.StabilityScan
        On `mprc.analysis.envelope.default_grid` over the envelope.
    """
    from mprc.analysis.envelope import default_grid, stability_scan
    from mprc.analysis.schedule_resolution import choose_schedules
    from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S

    grid = default_grid(
        omega_range_rad_s=omega_range_rad_s or GIMBAL_RANGE_RAD_S,
        rotor_range_rad_s=rotor_range_rad_s or ROTOR_RANGE_RAD_S,
    )
    return stability_scan(cfg, choose_schedules(cfg, schedules), *grid)


def checked_scan(
    cfg: Config, schedules: dict[str, Schedule] | None = None, record=None, allow_unstable: bool = False
):
    """The envelope scan of the design (`envelope_scan` over the ``record``'s envelope, default the
    design defaults'), refused when unstable anywhere in it unless ``allow_unstable`` (a marginal
    design is exported: `warn_marginal`).

    Raises
    ------
    InputError
        The design is unstable in its envelope (naming the worst point), and not ``allow_unstable``.
    """
    envelope = (
        {}
        if record is None
        else {"omega_range_rad_s": record.omega_range_rad_s, "rotor_range_rad_s": record.rotor_range_rad_s}
    )
    scan = envelope_scan(cfg, schedules, **envelope)
    if not scan.stable and not allow_unstable:
        w = scan.worst
        raise InputError(
            f"the design is unstable in its envelope: spectral radius {w['spectral_radius']:.6f} at "
            f"omega {w['omega_rad_s']:.3g} rad/s, Omega {w['Omega_rad_s']:.0f} rad/s (the worst of "
            f"{int((scan.spectral_radius >= 1).sum())} unstable points of {scan.spectral_radius.size}); "
            "--allow-unstable exports it anyway"
        )
    return scan


def warn_marginal(cfg: Config, scan, warn) -> None:
    """Call ``warn`` (if given) with one line when the scan's verdict is marginal (`mprc.analysis.envelope_verdict`):
    every point is stable but the slowest mode decays more slowly than ``mprc.marginal_time_constant_s``.
    Such a design is exported (its header or description says MARGINAL): the frozen-frequency loop is
    stable there and the slow mode is the undriven difference of two resonators that meet."""
    from mprc.analysis.envelope_verdict import envelope_verdict

    verdict = envelope_verdict(cfg, scan)
    if warn is not None and verdict.verdict == "marginal":
        warn(f"the design is marginal in its envelope: {verdict.detail()}")


def example_main(name: str = "mprc_design") -> str:
    """An example ``main.c``: the 20 kHz PWM interrupt, the 1 kHz speed task, the start-up."""
    name = _check_name(name)
    return fill(template("main.c.in"), NAME=name, NAME_UPPER=name.upper())


def testbench_main(name: str = "mprc_design") -> str:
    """The host test bench ``testbench.c``: the exported design in closed loop against the simulated plant."""
    name = _check_name(name)
    return fill(template("testbench.c.in"), NAME=name, NAME_UPPER=name.upper())


def export_c(
    cfg: Config,
    out_dir,
    schedules: dict[str, Schedule] | None = None,
    *,
    name: str = "mprc_design",
    origin: str = "the paper preset",
    schedule_sources: dict[str, str] | None = None,
    record=None,
    allow_unstable: bool = False,
    method: str = "mprc",
    warn=None,
) -> list[Path]:
    """Write ``<name>.h`` and ``main.c`` to ``out_dir`` (created) if the design is stable; returns the paths.

    Parameters
    ----------
    cfg, schedules, name, origin, schedule_sources
        As `design_header`.
    record : mprc.config.schedules.DesignRecord, optional
        The ``[design]`` table the schedules came with: its envelope is scanned (default the
        design defaults') and its saturation verdict is written.
    allow_unstable : bool
        Write a design unstable somewhere in its envelope (the header says so), instead of
        raising InputError.
    warn : callable, optional
        Called with a line when the design is marginal (`checked_scan`; the header says so too).

    Raises
    ------
    InputError
        The design is unstable in its envelope (naming the worst point), and not ``allow_unstable``;
        nothing is written.
    """
    _check_name(name)
    m = registered(method)
    if m.phase == "zero":  # theta = 0 at every speed, scanned and written as it runs
        schedules = method_schedules(cfg, m, schedules)
        schedule_sources = dict.fromkeys(schedules, f"theta = 0 at every speed ({m.name}: no phase shift)")
        origin = f"{origin}, which {m.name} replaces by theta = 0 at every speed"
    if m.uses_bank:  # its check: the envelope scan
        scan = checked_scan(cfg, schedules, record, allow_unstable)
        warn_marginal(cfg, scan, warn)
        text = design_header(
            cfg,
            schedules,
            name=name,
            origin=origin,
            schedule_sources=schedule_sources,
            scan=scan,
            saturates=None if record is None else record.saturates,
            method=method,
        )
    else:
        text = design_header(
            cfg,
            schedules,
            name=name,
            origin=origin,
            schedule_sources=schedule_sources,
            method=method,
            analysis=alternative_analysis(cfg, method, allow_unstable),
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = out / f"{name}.h"
    header.write_text(text)
    main = out / "main.c"
    main.write_text(example_main(name))
    return [header, main]


def alternative_analysis(cfg: Config, method: str, allow_unstable: bool = False) -> list[str]:
    """The header's lines on the analysis of a design without the bank, by its method's checks
    (`mprc.controllers.methods.Method.checks`): ``eso_loop`` and ``rc_condition`` on the discrete loop
    (`mprc.analysis.alternatives`) at omega 1 rad/s (and rotor 6000 and 10000 rpm), none (the feedforward
    table: open loop); InputError when it is unstable there, unless ``allow_unstable``."""
    from mprc.analysis.alternatives import eso_loops_at_case_2, rc_check
    from mprc.units import RPM

    checks = registered(method).checks
    if not checks:
        return [
            " * The feedforward table is open loop: it leaves the PI loop's stability as it is (no analysis)."
        ]
    if "eso_loop" in checks:
        from mprc.controllers.from_config import eso_harmonics

        # with resonant terms at rotor 6000 and 10000 rpm (the smaller margin, the larger radius)
        loops = eso_loops_at_case_2(cfg)
        e = min(loops, key=lambda x: x.phase_margin_deg)
        rho = max(x.spectral_radius for x in loops)
        placed = all(x.observer_well_placed for x in loops)
        ok = all(x.stable for x in loops) and placed
        where = " and rotor 6000 and 10000 rpm (the smaller margin)" if eso_harmonics(cfg) else ""
        text = (
            f"ESO loop at omega 1 rad/s{where} (lifted discrete model): spectral radius {rho:.4f} "
            f"({'stable' if ok else 'UNSTABLE' if placed else 'the resonant terms crowd: observer poles moved'}), phase margin {e.phase_margin_deg:.1f} deg at {e.crossover_rad_s:.0f} "
            f"rad/s with w_c = {e.controller_bandwidth_rad_s:g} rad/s (0: beside the speed PI, whose margin alone is "
            f"about 29.8 deg) and w_o = {e.bandwidth_rad_s:g} rad/s"
            + (
                f", resonant terms at {', '.join(f'{w:.0f}' for w in e.harmonics_rad_s)} rad/s."
                if where
                else "."
            )
        )
    else:
        parts, ok = [], True
        for rpm in (6000, 10000):
            c = rc_check(cfg, 1.0, rpm * RPM)
            w, f = c.worst
            ok = ok and c.stable
            parts.append(
                f"{' and '.join(c.angles)} table{'s' if len(c.angles) > 1 else ''} at rotor {rpm} rpm: worst "
                f"{f:.4f} at {w:.0f} rad/s"
            )
        text = (
            "Repetitive controllers at omega 1 rad/s (plug-in condition on the lifted discrete loop, every "
            "frequency to Nyquist, the tables as delays of one period; below 1: stable): "
            + "; ".join(parts)
            + "."
        )
    if not ok and not allow_unstable:
        raise InputError(f"the {method} design is unstable: {text} (--allow-unstable writes it anyway)")
    return [" * " + line for line in textwrap.wrap(_comment(text), 92)]


# ---- host test bench: the exported design in closed loop against the simulated plant -------------


def _struct_init(obj, indent: str) -> list[str]:
    """Designated initializers for a ctypes struct of numbers and number arrays."""
    lines = []
    for field, ftype in obj._fields_:
        value = getattr(obj, field)
        if hasattr(ftype, "_length_"):
            lines.append(f"{indent}.{field} = {{" + ", ".join(_num(v) for v in value) + "},")
        else:
            lines.append(f"{indent}.{field} = {_c_value(value)},")
    return lines


def _c_value(value) -> str:
    """A number as C: an int, or a float as `_num` writes it (INFINITY and -INFINITY too)."""
    if not isinstance(value, float):
        return str(int(value))
    return _num(value) if math.isfinite(value) else ("INFINITY" if value > 0 else "-INFINITY")


def testbench_header(cfg: Config, scenario, *, name: str = "mprc_design") -> str:
    """Plant, sensors, timing and initial state of a run, as ``<name>_testbench.h`` (test data)."""
    from mprc.sim.binding import PlantState
    from mprc.analysis.schedule_resolution import choose_schedules
    from mprc.controllers.steady_state import steady_state
    from mprc.sim.kernel import plant_params, sim_config

    name = _check_name(name)
    c = sim_config(cfg, scenario, choose_schedules(cfg), "double")
    omega0 = float(scenario.speed_ref([0.0])[0])
    ss = steady_state(cfg, omega0)
    x0 = PlantState(0.0, ss.i_q_A, ss.omega_rad_s, 0.0, 0.0)
    return fill(
        template("testbench.h.in"),
        NAME=name,
        NAME_UPPER=name.upper(),
        VERSION=_version(),
        PLANT=_struct_init(plant_params(cfg), "    "),
        X0=_struct_init(x0, "    "),
        IQ0_A=_num(ss.i_q_A),
        UD0_V=_num(ss.u_d_V),
        UQ0_V=_num(ss.u_q_V),
        SIM_SETTINGS=[
            f"    c->{field} = {_c_value(getattr(c, field))};"
            for field, _ in c._fields_
            if field not in ("plant", "servo", "excitation", "excitation_at", "excitation_start_s")
        ]
        + ["    c->excitation.kind = MPRC_EXCITE_OFF; /* no excitation (mprc/excitation.h) */"],
    )


def write_testbench(cfg: Config, scenario, out_dir, *, name: str = "mprc_design") -> list[Path]:
    """Write ``<name>_testbench.h`` and ``testbench.c`` (built with ``-DMPRC_DESIGN=<name>``)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = out / f"{_check_name(name)}_testbench.h"
    header.write_text(testbench_header(cfg, scenario, name=name))
    main = out / "testbench.c"
    main.write_text(testbench_main(name))
    return [header, main]


def _version() -> str:
    from mprc.version import __version__

    return __version__
