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
"""

from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

from mprc.sim.binding import BANK_ENUMS, PI_FORM_ENUM
from mprc.config import SCHEMA, Config
from mprc.errors import InputError
from mprc.config.schedules import Schedule, paper_schedule

__all__ = ["design_header", "envelope_scan", "checked_scan", "verdict_text", "example_main", "export_c",
           "write_testbench", "testbench_header", "TESTBENCH_MAIN"]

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
    rows = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
    return [f"{indent}.{field} = {{ /* {unit} */"] + [f"{indent}    {row}," for row in rows] + [f"{indent}}},"]


def _field(cfg: Config, key: str) -> str:
    """'key = value: doc' and, when the value is not the paper preset's, what the paper has."""
    value, default = cfg[key], _DEFAULTS[key]
    shown = str(value).lower() if isinstance(value, bool) else f"{value:g}" if isinstance(value, float) else str(value)
    note = ""
    if value != default:
        d = str(default).lower() if isinstance(default, bool) else f"{default:g}" if isinstance(default, float) else str(default)
        note = f" [set by this design; the paper preset has {d}]"
    return f"{key} = {shown}{note}: {_DOCS[key]}"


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
    elif d.loop == "current":
        gain = _field(cfg, "mprc.eps_i")
    elif d.external:
        gain = (f"eps_v eps_Omega (eq. 24), {_field(cfg, 'mprc.eps_v')}; {_field(cfg, 'mprc.eps_Omega')}")
    else:
        gain = _field(cfg, "mprc.eps_v")
    band = ("" if d.low_speed == "none" else
            f"; fade band {d.fade_low_rad_s:g} to {d.fade_high_rad_s:g} rad/s"
            + ("" if row["fade_low_rad_s"] is not None or row["fade_high_rad_s"] is not None else
               " (mprc.fade_low_rad_s, mprc.fade_high_rad_s)"))
    return f"resonator[{i + 1}] {d.name}: {d.loop} loop, order {d.order} of the {d.angle} angle; gain {gain}{band}"


def design_header(cfg: Config, schedules: dict[str, Schedule] | None = None, *, name: str = "mprc_design",
                  origin: str = "the paper preset", schedule_sources: dict[str, str] | None = None,
                  scan=None, saturates: bool | None = None, method: str = "mprc",
                  analysis: list[str] | None = None) -> str:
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
    method : {"mprc", "eso", "rc"}
        The compensation exported (`mprc.sim.kernel.controller_params`): the bank, or the disturbance
        observer or the repetitive controllers without it.
    analysis : list of str, optional
        The header's lines on the design's analysis, instead of the envelope scan's (eso, rc).
    """
    from mprc.sim.kernel import controller_params, resolve_schedules

    name = _check_name(name)
    up = name.upper()
    p = cfg["motor.pole_pairs"]
    schedules = resolve_schedules(cfg, schedules)  # every row's, as the controller runs them
    sp = controller_params(cfg, schedules, method)
    sources = schedule_sources or {}
    f_i, f_v = cfg["sampling.f_current_Hz"], cfg["sampling.f_speed_Hz"]
    limit = cfg["inverter.limit"]

    def R(x):
        return f"{up}_R({_num(x)})"

    adrc = bool(sp.eso.on) and cfg["eso.controller_bandwidth_rad_s"] > 0.0
    rows = [
        ("ts_current_s", R(sp.ts_current_s),
         f"current-loop period [s]: 1 / sampling.f_current_Hz; {_field(cfg, 'sampling.f_current_Hz')}"),
        ("ts_speed_s", R(sp.ts_speed_s),
         f"speed-loop period [s]: {cfg.speed_divider} current periods = 1 / sampling.f_speed_Hz; "
         f"{_field(cfg, 'sampling.f_speed_Hz')}"),
        ("kp_current_V_per_A", R(sp.kp_current_V_per_A), _field(cfg, "current.K_p_V_per_A")),
        ("ki_current_V_per_As", R(sp.ki_current_V_per_As), _field(cfg, "current.K_i_V_per_As")),
        ("kp_speed_As_per_rad", R(sp.kp_speed_As_per_rad), _field(cfg, "speed.K_p_As_per_rad") if not adrc else
         f"derived: the ESO loop's w_c / b0 (ADRC; b0 = motor.K_T_Nm_per_A / gimbal.J_kgm2); "
         f"{_field(cfg, 'eso.controller_bandwidth_rad_s')}"),
        ("ki_speed_A_per_rad", R(sp.ki_speed_A_per_rad), _field(cfg, "speed.K_i_A_per_rad") if not adrc else
         "0: the ESO loop has no integral (its disturbance estimate takes its place)"),
        ("v_max_V", R(sp.v_max_V),
         (f"circular voltage limit [V], derived: inverter.V_dc_V / sqrt(3) = {cfg['inverter.V_dc_V']:g} V / sqrt(3) "
          f"(inverter.limit = true); {_field(cfg, 'inverter.V_dc_V')}") if limit else
         "0: no voltage limit (inverter.limit = false)"),
        ("iq_max_A", R(sp.iq_max_A), _field(cfg, "speed.i_q_max_A")),
        ("pole_pairs", R(sp.pole_pairs), _field(cfg, "motor.pole_pairs")),
        ("hold_decay_s", R(sp.hold_decay_s), _field(cfg, "mprc.hold_decay_s")),
        ("current_form", PI_FORM_ENUM[sp.current_form], _field(cfg, "current.form")),
        ("speed_form", PI_FORM_ENUM[sp.speed_form], _field(cfg, "speed.form")),
        ("n_resonators", str(len(sp.resonators)), "rows of the bank: the [[resonator]] rows of the configuration"),
    ]
    lines = [
        f"/* {name}.h: the gimbal servo controller's design as constant data, for mprc_control.",
        " *",
        *[" * " + line for line in
          textwrap.wrap(_comment(f"Generated by `mprc export-c` (mprc {_version()}) from {origin}."), 92)],
        " * Do not edit: change the configuration and export again. Every value says where it",
        " * came from: the configuration field (with its source: the paper's Table 2, an equation,",
        " * or assumed) or how it was derived. Numbers are exact doubles, cast to mprc_real.",
        " *",
        " * Use (see main.c):",
        f" *   mprc_servo servo;  if (mprc_servo_init(&servo, &{name}_params) != MPRC_OK) stop;",
        f" *   every {up}_SPEED_DIVIDER-th current tick (1 / {up}_F_SPEED_HZ):",
        " *       mprc_servo_set_rotor_speed(&servo, Omega_rad_s);",
        *([" *       mprc_servo_set_angle(&servo, theta_m_rad);   (the repetitive controllers' gimbal angle)"]
          if method in ("rc", "ff", "ff+mprc") else []),
        " *       iq_ref_A = mprc_servo_speed_step(&servo, omega_ref_rad_s, omega_meas_rad_s);",
        f" *   every current tick (1 / {up}_F_CURRENT_HZ):",
        " *       mprc_servo_current_step(&servo, iq_ref_A, id_A, iq_A, u_dq_V);",
        " * Compile with -DMPRC_USE_FLOAT for a float build (mprc_real = float), as the library:",
        " * a mismatch fails to link (the library's link names carry the precision, mprc/real.h).",
        " *",
        *(analysis if analysis is not None else _verdict_comment(scan, saturates)),
        " *",
        " * The design was simulated with these measurement assumptions (not part of the data):",
        *[f" *   {line}" for key in ("sensors.speed_chain", "sampling.speed_delay_ticks", "inverter.delay_periods")
          for line in textwrap.wrap(_comment(_field(cfg, key)), 92, subsequent_indent="  ")],
        " */",
        f"#ifndef {up}_H",
        f"#define {up}_H",
        "",
        '#include "mprc/servo.h"',
        "",
        f"#define {up}_R(x) ((mprc_real)(x))",
        "",
        f"#define {up}_F_CURRENT_HZ {_num(f_i)} /* current-loop (PWM interrupt) rate [Hz]: sampling.f_current_Hz */",
        f"#define {up}_F_SPEED_HZ {_num(f_v)} /* speed-task rate [Hz]: sampling.f_speed_Hz */",
        f"#define {up}_SPEED_DIVIDER {cfg.speed_divider} /* current ticks per speed task: f_current / f_speed */",
        f"#define {up}_SPEED_DELAY_TICKS {cfg['sampling.speed_delay_ticks']} "
        "/* ticks from a speed sample to the use of its iq_ref: sampling.speed_delay_ticks */",
        *_verdict_macros(up, scan),
        "",
        f"static const mprc_servo_params {name}_params = {{",
    ]
    for field, value, source in rows:
        lines += _wrapped_comment(source, "    ")
        lines.append(f"    .{field} = {value},")
    lines += ["    /* the bank: one row per [[resonator]] of the configuration, outputs added in this order"
              + (" (none: this design compensates with the " + {"eso": "disturbance observer", "rc": "repetitive "
                 "controllers", "ff": "feedforward table"}[method] + ") */" if method not in ("mprc", "ff+mprc") else " */"),
              "    .resonator = {"]
    for i, d in enumerate(sp.resonators):
        sched = sp.schedules[d.name]
        src = _schedule_source(d, sched, p, sources.get(d.name))
        kind = "linear between points, clamped" if sched.interpolate else "piecewise constant"
        axes = " | ".join(f"MPRC_AXIS_{a.upper()}" for a in ("d", "q") if a in d.axes) if d.loop == "current" else "0u"
        lines += _wrapped_comment(_row_source(cfg, i, d), "        ")
        lines += [
            "        {",
            f"            .loop = {BANK_ENUMS['loop'][d.loop]},",
            f"            .angle = {BANK_ENUMS['angle'][d.angle]},",
            f"            .order = {d.order},",
            f"            .axes = {axes},",
            f"            .low_speed = {BANK_ENUMS['low_speed'][d.low_speed]},",
            f"            .gain = {R(d.gain)},",
            f"            .fade_low_rad_s = {R(d.fade_low_rad_s)},",
            f"            .fade_high_rad_s = {R(d.fade_high_rad_s)},",
            *_wrapped_comment(f"{d.name}: {src}; {kind}", "            "),
            "            .schedule = {",
            f"                .n = {len(sched.frequency_rad_s)},",
            f"                .interpolate = {int(sched.interpolate)},",
            *["    " + line for line in _table("w_rad_s", [R(w) for w in sched.frequency_rad_s], "[rad/s]")],
            *["    " + line for line in _table("theta_rad", [R(t) for t in sched.theta_rad], "[rad]")],
            "            },",
            "        },",
        ]
    lines += ["    },",
              "    /* the disturbance observer (mprc/eso.h)" + (": eso.bandwidth_rad_s, b0 = motor.K_T_Nm_per_A / "
              "gimbal.J_kgm2 */" if sp.eso.on else ": not part of this design */"),
              "    .eso = {",
              f"        .on = {sp.eso.on},",
              f"        .bandwidth_rad_s = {R(sp.eso.bandwidth_rad_s)},",
              f"        .b0_rad_s2_per_A = {R(sp.eso.b0_rad_s2_per_A)},",
              "    },",
              "    /* the repetitive controllers (mprc/rc.h)" + (": rc.* of the configuration */" if sp.rc else
                                                                ": not part of this design */"),
              f"    .n_rc = {len(sp.rc)},",
              "    /* their tables' angles and parameters (mprc_rc_def) */",
              "    .rc = {" + ("{0}" if not sp.rc else ""),
              *[line for d in sp.rc for line in (
                  "        {",
                  f"            .angle = {BANK_ENUMS['angle'][d.angle]},",
                  f"            .order = {d.order},",
                  f"            .n_bins = {d.n_bins},",
                  f"            .gain = {R(d.gain)},",
                  f"            .q = {R(d.q)},",
                  f"            .lead_samples = {R(d.lead_samples)},",
                  "        },")],
              "    },",
              "    /* the feedforward table (mprc_ff_def, mprc/servo.h)" + (": ff.table_A of the configuration (mprc calibrate) */"
                                                                  if sp.ff.table_A else ": not part of this design */"),
              "    .ff = {",
              f"        .n_bins = {len(sp.ff.table_A)},",
              f"        .order = {sp.ff.order},",
              *([line[4:] for line in _table("table_A", [R(v) for v in sp.ff.table_A], "[A]")] if sp.ff.table_A
                else ["        .table_A = {0},"]),
              "    },",
              "};", "", f"#endif /* {up}_H */", ""]
    return "\n".join(lines)


def verdict_text(scan, saturates: bool | None) -> tuple[str, str]:
    """The envelope scan's verdict in words (loud when unstable) and the saturation sentence,
    as the exported header and the FMU's description give them."""
    w, env = scan.worst, _envelope_text(scan)
    where = (f"worst spectral radius {w['spectral_radius']:.6f} (margin 1 - rho = {w['margin']:.2e}) at "
             f"omega {w['omega_rad_s']:.3g} rad/s, Omega {w['Omega_rad_s']:.0f} rad/s ({w['mode']})")
    sat = {None: "not predicted here (mprc design predicts it)", True: "PREDICTED by mprc design at some "
           "envelope points: the inverter or the current limit clips the MPRC there", False: "none predicted by "
           "mprc design"}[saturates]
    if scan.stable:
        body = (f"Envelope verdict: STABLE. The complete discrete loop (PI and every resonator, frozen) is stable "
                f"at all {scan.spectral_radius.size} points of {env}; {where}.")
    else:
        body = (f"UNSTABLE DESIGN, exported with --allow-unstable: the complete discrete loop is UNSTABLE at "
                f"{int((scan.spectral_radius >= 1.0).sum())} of {scan.spectral_radius.size} points of {env}; "
                f"{where}. Do not fly this design: its resonators diverge where it is unstable.")
    return body, f"Saturation: {sat}."


def _verdict_comment(scan, saturates: bool | None) -> list[str]:
    """The header's lines on the envelope scan's verdict (loud when unstable)."""
    if scan is None:
        return [" * Envelope verdict: not analysed (mprc export-c scans the envelope before it writes)."]
    body, sat = verdict_text(scan, saturates)
    prefix = " * " if scan.stable else " * !!! "
    banner = [] if scan.stable else [" * " + "!" * 88]
    lines = [prefix + line for line in textwrap.wrap(_comment(body), 96 - len(prefix))]
    return banner + lines + banner + [f" * {line}" for line in textwrap.wrap(sat, 92)]


def _envelope_text(scan) -> str:
    w, W = scan.omegas_rad_s, scan.rotor_speeds_rad_s
    return f"the envelope |omega| {w.min():g}-{w.max():g} rad/s x Omega {W.min():g}-{W.max():g} rad/s"


def _verdict_macros(up: str, scan) -> list[str]:
    if scan is None:
        return []
    w, W = scan.omegas_rad_s, scan.rotor_speeds_rad_s
    return [
        f"#define {up}_ENVELOPE_STABLE {int(scan.stable)} /* 1: stable over the whole envelope scan; 0: UNSTABLE */",
        f"#define {up}_WORST_SPECTRAL_RADIUS {_num(scan.worst['spectral_radius'])} /* largest closed-loop "
        "|eigenvalue| per speed period over the envelope (below 1: stable) */",
        f"#define {up}_ENVELOPE_OMEGA_MIN_RAD_S {_num(w.min())} /* the envelope: gimbal speed |omega| [rad/s] */",
        f"#define {up}_ENVELOPE_OMEGA_MAX_RAD_S {_num(w.max())}",
        f"#define {up}_ENVELOPE_ROTOR_MIN_RAD_S {_num(W.min())} /* rotor speed Omega [rad/s] */",
        f"#define {up}_ENVELOPE_ROTOR_MAX_RAD_S {_num(W.max())}",
    ]


def envelope_scan(cfg: Config, schedules: dict[str, Schedule] | None = None, omega_range_rad_s=None,
                  rotor_range_rad_s=None):
    """The stability scan `export_c` makes of a design over its envelope (default the design defaults').

    Parameters
    ----------
    cfg : Config
    schedules : dict of str -> Schedule, optional
        The design's phases by name; a resonator without one has its row's (`mprc.sim.kernel.resolve_schedules`:
        what the controller runs).
    omega_range_rad_s, rotor_range_rad_s : (float, float), optional
        The envelope (e.g. a schedule file's `mprc.config.schedules.DesignRecord`); default
        ``GIMBAL_RANGE_RAD_S`` and ``ROTOR_RANGE_RAD_S``.

    Returns
    -------
    mprc.analysis.envelope.StabilityScan
        On `mprc.analysis.envelope.default_grid` over the envelope.
    """
    from mprc.analysis.envelope import default_grid, stability_scan
    from mprc.sim.kernel import resolve_schedules
    from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S

    grid = default_grid(omega_range_rad_s=omega_range_rad_s or GIMBAL_RANGE_RAD_S,
                        rotor_range_rad_s=rotor_range_rad_s or ROTOR_RANGE_RAD_S)
    return stability_scan(cfg, resolve_schedules(cfg, schedules), *grid)


def checked_scan(cfg: Config, schedules: dict[str, Schedule] | None = None, record=None,
                 allow_unstable: bool = False):
    """The envelope scan of the design (`envelope_scan` over the ``record``'s envelope, default the
    design defaults'), refused when unstable anywhere in it unless ``allow_unstable``.

    Raises
    ------
    InputError
        The design is unstable in its envelope (naming the worst point), and not ``allow_unstable``.
    """
    envelope = {} if record is None else {"omega_range_rad_s": record.omega_range_rad_s,
                                          "rotor_range_rad_s": record.rotor_range_rad_s}
    scan = envelope_scan(cfg, schedules, **envelope)
    if not scan.stable and not allow_unstable:
        w = scan.worst
        raise InputError(f"the design is unstable in its envelope: spectral radius {w['spectral_radius']:.6f} at "
                         f"omega {w['omega_rad_s']:.3g} rad/s, Omega {w['Omega_rad_s']:.0f} rad/s (the worst of "
                         f"{int((scan.spectral_radius >= 1).sum())} unstable points of {scan.spectral_radius.size}); "
                         "--allow-unstable exports it anyway")
    return scan


def example_main(name: str = "mprc_design") -> str:
    """An example ``main.c``: the 20 kHz PWM interrupt, the 1 kHz speed task, the start-up."""
    name = _check_name(name)
    return _EXAMPLE_MAIN.replace("@NAME@", name).replace("@UP@", name.upper())


def export_c(cfg: Config, out_dir, schedules: dict[str, Schedule] | None = None, *, name: str = "mprc_design",
             origin: str = "the paper preset", schedule_sources: dict[str, str] | None = None,
             record=None, allow_unstable: bool = False, method: str = "mprc") -> list[Path]:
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

    Raises
    ------
    InputError
        The design is unstable in its envelope (naming the worst point), and not ``allow_unstable``;
        nothing is written.
    """
    _check_name(name)
    if method in ("mprc", "ff+mprc"):
        scan = checked_scan(cfg, schedules, record, allow_unstable)
        text = design_header(cfg, schedules, name=name, origin=origin, schedule_sources=schedule_sources, scan=scan,
                             saturates=None if record is None else record.saturates, method=method)
    else:
        text = design_header(cfg, schedules, name=name, origin=origin, schedule_sources=schedule_sources,
                             method=method, analysis=alternative_analysis(cfg, method, allow_unstable))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = out / f"{name}.h"
    header.write_text(text)
    main = out / "main.c"
    main.write_text(example_main(name))
    return [header, main]


def alternative_analysis(cfg: Config, method: str, allow_unstable: bool = False) -> list[str]:
    """The header's lines on an eso or rc design's analysis on the discrete loop
    (`mprc.analysis.alternatives`) at omega 1 rad/s (and, for rc, rotor 6000 and 10000 rpm);
    InputError when it is unstable there, unless ``allow_unstable``."""
    from mprc.analysis.alternatives import eso_loop, rc_check
    from mprc.sim.scenario import RPM

    if method == "ff":
        return [" * The feedforward table is open loop: it leaves the PI loop's stability as it is (no analysis)."]
    if method == "eso":
        e = eso_loop(cfg, 1.0)
        ok = e.stable
        text = (f"ESO loop at omega 1 rad/s (lifted discrete model): spectral radius {e.spectral_radius:.4f} "
                f"({'stable' if ok else 'UNSTABLE'}), phase margin {e.phase_margin_deg:.1f} deg at {e.crossover_rad_s:.0f} "
                f"rad/s with w_c = {e.controller_bandwidth_rad_s:g} rad/s (0: beside the speed PI, whose margin alone is "
                f"about 29.8 deg) and w_o = {e.bandwidth_rad_s:g} rad/s.")
    else:
        parts, ok = [], True
        for rpm in (6000, 10000):
            c = rc_check(cfg, 1.0, rpm * RPM)
            w, f = c.worst
            ok = ok and c.stable
            parts.append(f"{' and '.join(c.angles)} table{'s' if len(c.angles) > 1 else ''} at rotor {rpm} rpm: worst "
                         f"{f:.4f} at {w:.0f} rad/s")
        text = ("Repetitive controllers at omega 1 rad/s (plug-in condition on the lifted discrete loop, every "
                "frequency to Nyquist, the tables as delays of one period; below 1: stable): " + "; ".join(parts) + ".")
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
        elif isinstance(value, float):
            lines.append(f"{indent}.{field} = {_num(value) if math.isfinite(value) else ('INFINITY' if value > 0 else '-INFINITY')},")
        else:
            lines.append(f"{indent}.{field} = {int(value)},")
    return lines


def testbench_header(cfg: Config, scenario, *, name: str = "mprc_design") -> str:
    """Plant, sensors, timing and initial state of a run, as ``<name>_testbench.h`` (test data)."""
    from mprc.sim.binding import PlantState
    from mprc.sim.kernel import plant_params, sim_config, steady_state

    name = _check_name(name)
    up = name.upper()
    c = sim_config(cfg, scenario, None, "double")
    omega0 = float(scenario.speed_ref([0.0])[0])
    ss = steady_state(cfg, omega0)
    x0 = PlantState(0.0, ss.i_q_A, ss.omega_rad_s, 0.0, 0.0)
    lines = [
        f"/* {name}_testbench.h: the simulated plant, sensors, timing and initial state of one run,",
        " * for testbench.c and the FMUs of mprc export-fmu (host only: not for the target).",
        f" * Generated by mprc {_version()}. */",
        f"#ifndef {up}_TESTBENCH_H",
        f"#define {up}_TESTBENCH_H",
        "#include <math.h>",
        '#include "mprc/sim.h"',
        "",
        f"static const mprc_plant_params {name}_plant = {{",
        *_struct_init(plant_params(cfg), "    "),
        "};",
        "",
        f"static const mprc_plant_state {name}_x0 = {{",
        *_struct_init(x0, "    "),
        "};",
        "",
        f"#define {up}_IQ0_A {_num(ss.i_q_A)}",
        f"#define {up}_UD0_V {_num(ss.u_d_V)}",
        f"#define {up}_UQ0_V {_num(ss.u_q_V)}",
        "",
        "/* every mprc_sim_config field but plant and servo */",
        f"static void {name}_sim_settings(mprc_sim_config *c)",
        "{",
    ]
    for field, _ in c._fields_:
        if field in ("plant", "servo"):
            continue
        value = getattr(c, field)
        text = (_num(value) if math.isfinite(value) else ("INFINITY" if value > 0 else "-INFINITY")) \
            if isinstance(value, float) else str(int(value))
        lines.append(f"    c->{field} = {text};")
    lines += ["}", "", "#endif", ""]
    return "\n".join(lines)


def write_testbench(cfg: Config, scenario, out_dir, *, name: str = "mprc_design") -> list[Path]:
    """Write ``<name>_testbench.h`` and ``testbench.c`` (built with ``-DMPRC_DESIGN=<name>``)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = out / f"{_check_name(name)}_testbench.h"
    header.write_text(testbench_header(cfg, scenario, name=name))
    main = out / "testbench.c"
    main.write_text(TESTBENCH_MAIN.replace("@NAME@", name).replace("@UP@", name.upper()))
    return [header, main]


def _version() -> str:
    from mprc import __version__

    return __version__


TESTBENCH_MAIN = r"""/* testbench.c: the exported design (@NAME@.h) in closed loop against the simulated plant
 * (core/sim/src/plant.c, sim.c) on the host, with the controller from the standalone library.
 *
 *   testbench INPUT OUTPUT
 * INPUT: int64 n, then n doubles omega_ref [rad/s] and n + 1 doubles rotor speed [rad/s].
 * OUTPUT: int64 ticks run, int64 records, uint32 fault flags, uint32 init status, then
 * MPRC_N_CH x records doubles (channel-major, the channels of mprc/sim.h). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "@NAME@.h"
#include "@NAME@_testbench.h"

static mprc_sim sim;

int main(int argc, char **argv)
{
    FILE *f;
    int64_t n = 0, ran, rec;
    double *ref, *rotor, *out;
    mprc_sim_config cfg;
    mprc_status st;
    uint32_t fault, status;
    if (argc != 3) {
        fprintf(stderr, "usage: testbench INPUT OUTPUT\n");
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (!f || fread(&n, sizeof n, 1, f) != 1 || n < 1) return 3;
    ref = malloc((size_t)n * sizeof *ref);
    rotor = malloc((size_t)(n + 1) * sizeof *rotor);
    out = calloc((size_t)n * MPRC_N_CH, sizeof *out);
    if (!ref || !rotor || !out) return 4;
    if (fread(ref, sizeof *ref, (size_t)n, f) != (size_t)n ||
        fread(rotor, sizeof *rotor, (size_t)(n + 1), f) != (size_t)(n + 1)) return 3;
    fclose(f);

    cfg.plant = @NAME@_plant;
    cfg.servo = @NAME@_params; /* the exported design */
    @NAME@_sim_settings(&cfg);
    st = mprc_sim_init(&sim, &cfg, &@NAME@_x0, @UP@_IQ0_A, @UP@_UD0_V, @UP@_UQ0_V);
    ran = st == MPRC_OK ? (int64_t)mprc_sim_run(&sim, (long)n, ref, rotor, out, (long)n, 1) : 0;
    rec = ran;
    fault = mprc_sim_fault(&sim);
    status = (uint32_t)st;

    f = fopen(argv[2], "wb");
    if (!f) return 5;
    fwrite(&ran, sizeof ran, 1, f);
    fwrite(&rec, sizeof rec, 1, f);
    fwrite(&fault, sizeof fault, 1, f);
    fwrite(&status, sizeof status, 1, f);
    {
        int ch;
        for (ch = 0; ch < MPRC_N_CH; ++ch) fwrite(out + (size_t)ch * (size_t)n, sizeof *out, (size_t)rec, f);
    }
    fclose(f);
    free(ref);
    free(rotor);
    free(out);
    return st == MPRC_OK ? 0 : 1;
}
"""

_EXAMPLE_MAIN = r"""/* main.c: the exported controller (@NAME@.h) on a drive: the structure of its two tasks.
 *
 *   pwm_isr()     the PWM-synchronous interrupt, at @UP@_F_CURRENT_HZ (20 kHz in the paper):
 *                 currents in, voltages out
 *   speed_task()  every @UP@_SPEED_DIVIDER-th interrupt, at @UP@_F_SPEED_HZ (1 kHz), before
 *                 that interrupt's current step: speeds in, iq_ref out
 *
 * Timing as simulated (mprc's docs/loop-structure.md): the speed is sampled in the same interrupt as
 * the currents, and its iq_ref is used from @UP@_SPEED_DELAY_TICKS interrupts later
 * (0: at once).
 * The speed task runs inside the interrupt because mprc_servo_speed_step and
 * mprc_servo_current_step share state (the speed step retunes the current resonators): they
 * must not preempt each other. To run the speed task at a lower priority instead, mask the
 * PWM interrupt around mprc_servo_speed_step.
 *
 * The controller reads no clock (the periods are in @NAME@_params) and allocates
 * nothing: its whole state is one mprc_servo.
 *
 * The board_* functions are the drive's: put its ADC, resolver, PWM and fault drivers there.
 * Built with -DMPRC_EXAMPLE_HOST, stubs stand in for them and main() runs one second of
 * interrupts on a PC (a smoke test of the structure, not a simulation; the closed-loop host
 * test bench is mprc.deploy.export_c.write_testbench's).
 *
 * Build against the library installed by `cmake --install` to PREFIX (its pkg-config file
 * carries -DMPRC_USE_FLOAT when the library is float):
 *   cc -std=c99 -O2 -DMPRC_EXAMPLE_HOST -I. main.c $(pkg-config --cflags --libs PREFIX/lib/pkgconfig/mprc.pc)
 * A float/double mismatch between this file and the library fails to link (undefined
 * mprc_servo_init_f32 or mprc_servo_init_f64): the link names carry the precision. */
#include <stdbool.h>
#include <stdint.h>

#include "@NAME@.h"

/* speed periods of PI alone before the resonators switch on (the paper: 0.25 s) */
#define MPRC_ON_SPEED_PERIODS ((uint32_t)(0.25 * @UP@_F_SPEED_HZ))

/* ---- board support (the drive's drivers) ---------------------------------------------------- */
void board_init(void);                                         /* clocks, ADC, PWM interrupt */
void board_read_currents_dq(mprc_real *id_A, mprc_real *iq_A); /* phase currents, Park at the resolver angle */
mprc_real board_read_speed_rad_s(void);                        /* gimbal speed (e.g. resolver-to-digital) */
mprc_real board_read_rotor_speed_rad_s(void);                  /* high-speed rotor speed, from its drive */
mprc_real board_speed_reference_rad_s(void);                   /* the commanded gimbal speed */
void board_write_voltage_dq(const mprc_real u_V[2]);           /* inverse Park + space-vector PWM */
void board_stop(uint32_t reason);                              /* open the inverter, report */
void pwm_isr(void);

static mprc_servo servo;        /* the whole controller state */
static mprc_real iq_ref_A;      /* the q current reference in use [A] */
static uint32_t tick;           /* interrupts since the last speed sample */
static uint32_t speed_periods;  /* speed periods since the start, up to MPRC_ON_SPEED_PERIODS */
#if @UP@_SPEED_DELAY_TICKS > 0
static mprc_real iq_ref_next_A; /* the speed task's result, used after the delay */
static uint32_t delay_left;
#endif

/* 1 kHz: switch the resonators on when it is time, retune them to the measured speeds and
 * compute iq_ref from the speed error. */
static void speed_task(void)
{
    mprc_real iq;
    if (speed_periods < MPRC_ON_SPEED_PERIODS && ++speed_periods == MPRC_ON_SPEED_PERIODS)
        mprc_servo_enable(&servo, true, true); /* from a cleared state: no bump */
    mprc_servo_set_rotor_speed(&servo, board_read_rotor_speed_rad_s());
    iq = mprc_servo_speed_step(&servo, board_speed_reference_rad_s(), board_read_speed_rad_s());
#if @UP@_SPEED_DELAY_TICKS == 0
    iq_ref_A = iq;
#else
    iq_ref_next_A = iq;
    delay_left = @UP@_SPEED_DELAY_TICKS;
#endif
}

/* 20 kHz, at the PWM period start. */
void pwm_isr(void)
{
    mprc_real id_A, iq_A, u_V[2];
    board_read_currents_dq(&id_A, &iq_A);
#if @UP@_SPEED_DELAY_TICKS > 0
    if (delay_left > 0u && --delay_left == 0u) iq_ref_A = iq_ref_next_A;
#endif
    if (tick == 0u) speed_task();
    if (++tick == @UP@_SPEED_DIVIDER) tick = 0u;
    mprc_servo_current_step(&servo, iq_ref_A, id_A, iq_A, u_V);
    board_write_voltage_dq(u_V);
    if (mprc_servo_fault(&servo) != 0u) board_stop(mprc_servo_fault(&servo)); /* a non-finite input */
}

static int start(void)
{
    const mprc_status st = mprc_servo_init(&servo, &@NAME@_params);
    if (st != MPRC_OK) {
        board_stop(0x100u + (uint32_t)st); /* the design's parameters were rejected */
        return 1;
    }
    iq_ref_A = MPRC_R(0.0); /* from rest; mprc_servo_preload starts from a known steady state */
    return 0;
}

#ifndef MPRC_EXAMPLE_HOST
int main(void)
{
    if (start() != 0) return 1;
    board_init(); /* starts the PWM interrupt */
    for (;;) {
        /* background: communication, monitoring */
    }
}
#else
/* ---- host stubs: a constant operating point, so the example builds and runs on a PC ---------- */
#include <stdio.h>
static uint32_t stopped;
void board_init(void) {}
void board_read_currents_dq(mprc_real *id_A, mprc_real *iq_A) { *id_A = MPRC_R(0.0); *iq_A = iq_ref_A; }
mprc_real board_read_speed_rad_s(void) { return MPRC_R(1.0); }
mprc_real board_read_rotor_speed_rad_s(void) { return (mprc_real)1047.1975511965977; }
mprc_real board_speed_reference_rad_s(void) { return MPRC_R(1.0); }
void board_write_voltage_dq(const mprc_real u_V[2]) { (void)u_V; }
void board_stop(uint32_t reason) { stopped = reason; }

int main(void)
{
    long k;
    if (start() != 0) return 1;
    board_init();
    for (k = 0; k < (long)@UP@_F_CURRENT_HZ; ++k) pwm_isr(); /* one second of interrupts */
    printf("iq_ref %.6g A, resonators %s, faults %u\n", (double)iq_ref_A,
           servo.current_on && servo.speed_on ? "on" : "off", (unsigned)stopped);
    return stopped != 0u;
}
#endif
"""
