"""Instructions per 20 kHz controller tick of an exported design, counted by callgrind.

`instructions_per_tick(cfg, method, precision)` exports the method's controller as ``mprc export-c``
does (`mprc.deploy.export_c.design_header`: the data only, without the envelope scan), fills the tick
driver ``templates/ticks.c.in`` (`ticks_main`: case 2's operating point, omega 1 rad/s and the rotor at
10000 rpm, the compensation switched on as asked), compiles it with the controller's C sources
(`mprc.deploy.c_sources`) at the library's flags, ``-std=c99 -O2 -ffp-contract=off`` (and
``-DMPRC_USE_FLOAT`` for float), linked ``-static`` where the C library allows it (`LINK_STATIC`), runs it
under ``valgrind --tool=callgrind`` for N1 and N2 ticks and
returns ``(Ir(N2) - Ir(N1)) / (N2 - N1)``: the mean instructions of one tick, the speed task every
divider-th tick included, the driver's setup cancelled. ``benchmarks/controller_cost.py``'s mean tick
is this function's count (with ``core`` the repository's core/ and ``work`` a folder that keeps the
driver and the callgrind outputs for the benchmark's other columns).

4000 and 12000 ticks give the same per-tick numbers as 20000 and 60000 to 0.1 instruction; one
callgrind run of 12000 ticks takes about 0.6 s (measured on a busy 2-core machine) linked dynamically,
0.2 CPU-s linked statically: most of a dynamic run is callgrind translating the dynamic loader's start
(0.39 CPU-s of a 1-tick run; 0.06 static, glibc 2.36, valgrind 3.19). The per-tick counts are the same
either way (measured for pi, mprc, rc and eso+res in double and float: float identical, double within
0.002 instruction, the spread between processes of one build). The driver's input sines are constant data
(`inputs_source`, compiled once per folder and rates by `compile_inputs`), so that the driver's start
computes no sine.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import shutil
import subprocess
import tempfile
from pathlib import Path

from mprc.config import Config
from mprc.deploy.c_sources import c_compiler, control_sources, core_roots
from mprc.deploy.c_template import fill, template

__all__ = [
    "N1",
    "N2",
    "FLAGS",
    "TABLE_TICKS",
    "missing_tools",
    "inputs_source",
    "compile_inputs",
    "ticks_main",
    "compile_controller",
    "build_ticks",
    "callgrind_ir",
    "callgrind_total",
    "instructions_per_tick",
]

#: the tick counts of `instructions_per_tick` (the same per-tick numbers as 20000 / 60000 to 0.1)
N1, N2 = 4000, 12000
#: the library's compile flags (core/CMakeLists.txt's C99 and -ffp-contract=off, -O2)
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off")
_NAME = "mprc_design"
#: link the tick driver with ``-static`` (False for a compiler whose static link failed where the
#: dynamic one succeeded: no static C library, e.g. glibc-static not installed)
LINK_STATIC: dict[tuple[str, ...], bool] = {}


def missing_tools(cc: str | None = None) -> str | None:
    """None when valgrind and the C compiler (``cc``, default ``$CC`` or ``cc``) are on PATH; else one
    line saying which is missing."""
    missing = [
        what
        for what, tool in (
            ("valgrind", "valgrind"),
            (f"a C compiler ({c_compiler(cc)[0]})", c_compiler(cc)[0]),
        )
        if shutil.which(tool) is None
    ]
    return None if not missing else f"{' and '.join(missing)} not found on PATH"


def ticks_main(current_on: bool, speed_on: bool, uses_angle: bool, name: str = _NAME) -> str:
    """The tick driver's C (``templates/ticks.c.in``) for the design header ``<name>.h``: the current-loop
    and speed-loop compensation switched on as given and, with ``uses_angle``, the gimbal angle integrated
    from the measured speed given to the servo every speed task (``ticks_angle_state.c.in``,
    ``ticks_set_angle.c.in``)."""
    c = {True: "true", False: "false"}
    return fill(
        template("ticks.c.in"),
        NAME=name,
        NAME_UPPER=name.upper(),
        CURRENT_ON=c[current_on],
        SPEED_ON=c[speed_on],
        TABLE_TICKS=str(TABLE_TICKS),
        ANGLE_NOTE=", mprc_servo_set_angle" if uses_angle else "",
        ANGLE_INPUT_NOTE=(
            " The gimbal angle is the measured speed integrated in double, reduced mod 2 pi as the "
            "simulator does."
            if uses_angle
            else ""
        ),
        ANGLE_STATE=(
            fill(template("ticks_angle_state.c.in"), NAME_UPPER=name.upper()).splitlines()
            if uses_angle
            else []
        ),
        SET_ANGLE=template("ticks_set_angle.c.in").splitlines() if uses_angle else [],
    )


#: the tick driver's input tables: one second of 20 kHz ticks (ticks.c.in's TABLE_TICKS)
TABLE_TICKS = 20000
_TWO_PI = 6.28318530717958647692  # ticks.c.in's TWO_PI: the double nearest 2 pi
#: the input sinusoids' frequencies [Hz] and whether they are sampled at every current tick (else at
#: every speed sample): ticks.c.in's i_d, i_q - iq_ref and omega
_INPUT_SINES = (
    ("ticks_sin_230hz", 230.0, True),
    ("ticks_sin_170hz", 170.0, True),
    ("ticks_sin_3hz", 3.0, False),
)


def inputs_source(f_current_hz: float, speed_divider: int) -> str:
    """The C of ``ticks_inputs.c`` (``templates/ticks_inputs.c.in``, a ``ticks_input_table.c.in`` per
    sine): the tick driver's sines as constant data, ``sin(2 pi f t_k)`` at
    ``t_k = k Ts``, ``Ts = 1 / f_current_hz``, for k = 0 .. TABLE_TICKS - 1 (230 and 170 Hz) and for every
    ``speed_divider``-th k (3 Hz), computed as the driver computed them at its start before (``(double)k * ts``,
    ``TWO_PI * f * t``, libm's ``sin`` through Python's ``math.sin``) and written as hexadecimal double
    literals, exact (and quicker for the compiler to read than decimal ones): the same tables to the bit,
    checked against the C computation for both precisions, without the 41000 calls of ``sin`` at every
    start (4.4M of the driver's 4.5M instructions of set-up). ``ticks_sin(table, k)`` reads an entry, out of
    line as ``sin`` was (ticks.c.in)."""
    ts = 1.0 / f_current_hz
    t = [k * ts for k in range(TABLE_TICKS)]
    tables = []
    for name, f_hz, every_tick in _INPUT_SINES:
        values = [math.sin(_TWO_PI * f_hz * x) for x in (t if every_tick else t[::speed_divider])]
        tables += fill(
            template("ticks_input_table.c.in"),
            STEP="1" if every_tick else str(speed_divider),
            NAME=name,
            N=str(len(values)),
            VALUES=[f"    {', '.join(map(float.hex, values[i : i + 6]))}," for i in range(0, len(values), 6)],
        ).splitlines()
    return fill(template("ticks_inputs.c.in"), F_CURRENT_HZ=repr(f_current_hz), TABLES=tables)


def compile_inputs(folder: Path, f_current_hz: float, speed_divider: int, cc: str | None = None) -> Path:
    """``ticks_inputs.c`` (`inputs_source`) of these rates compiled by ``cc`` into an object file in
    ``folder``, or the one compiled there before for the same rates and compiler: its path (a driver's
    set-up data, the same for every design, method and precision of these rates)."""
    compiler = c_compiler(cc)
    key = hashlib.sha256(repr((compiler, float(f_current_hz), int(speed_divider))).encode()).hexdigest()[:12]
    obj = Path(folder) / f"ticks_inputs_{key}.o"
    if not obj.exists():
        src = obj.with_suffix(".c")
        src.write_text(inputs_source(f_current_hz, speed_divider))
        part = obj.with_suffix(".o.part")
        subprocess.run(
            [*compiler, *FLAGS, "-c", str(src), "-o", str(part)], check=True, capture_output=True, text=True
        )
        part.replace(obj)
    return obj


def _flags(precision: str, core: Path | None) -> list[str]:
    """The compile flags of a ``precision`` build against ``core``'s headers (default the package's)."""
    if precision not in ("double", "float"):
        raise ValueError(f"precision = {precision!r}: expected 'double' or 'float'")
    includes = (
        [core / "control" / "include"] if core is not None else [root / "include" for root in core_roots()]
    )
    return [
        *FLAGS,
        "-g",
        *(["-DMPRC_USE_FLOAT"] if precision == "float" else []),
        *[f"-I{d}" for d in includes],
    ]


def compile_controller(
    work: Path, precision: str = "double", cc: str | None = None, core: Path | None = None
) -> list[Path]:
    """The controller's C sources (``core``'s control/src when given, a checkout's core/; else the
    package's) compiled in ``precision`` into object files in ``work``: the part of every tick driver
    that does not depend on the design (`build_ticks` links them)."""
    objects = []
    for src in control_sources(core):
        obj = Path(work) / f"{src.stem}_{precision}.o"
        subprocess.run(
            [*c_compiler(cc), *_flags(precision, core), "-c", str(src), "-o", str(obj)],
            check=True,
            capture_output=True,
            text=True,
        )
        objects.append(obj)
    return objects


def build_ticks(
    cfg: Config,
    work: Path,
    method: str = "mprc",
    precision: str = "double",
    *,
    current_on: bool = True,
    speed_on: bool = True,
    schedules=None,
    cc: str | None = None,
    core: Path | None = None,
    objects: list[Path] | None = None,
    origin: str = "mprc.deploy.cost",
) -> Path:
    """Write ``mprc_design.h`` (``method``'s controller of ``cfg``, `design_header`) and ``ticks.c``
    (`ticks_main`) to ``work`` and compile them with the controller (``objects`` of `compile_controller`
    in the same ``precision``, ``core`` and ``cc``, else its sources: ``core``'s control/src when given,
    else the package's) and the input tables (`compile_inputs`, in the folder of ``objects`` when given, else
    in ``work``) into ``work/ticks_<precision>``; its path. ``method``: a method of the registry
    (`mprc.controllers.methods`); ``schedules`` as `design_header`."""
    from mprc.controllers.methods import method as registered
    from mprc.deploy.export_c import design_header

    flags = _flags(precision, core)
    work = Path(work)
    (work / f"{_NAME}.h").write_text(design_header(cfg, schedules, name=_NAME, origin=origin, method=method))
    src = work / "ticks.c"
    src.write_text(ticks_main(current_on, speed_on, registered(method).reads_angle))
    exe = work / f"ticks_{precision}"
    controller = objects if objects is not None else control_sources(core)
    # the input tables' object beside the controller's objects (shared by the drivers that link them), else in work
    inputs = compile_inputs(
        Path(objects[0]).parent if objects else work, cfg["sampling.f_current_Hz"], cfg.speed_divider, cc
    )
    compiler = tuple(c_compiler(cc))
    cmd = [
        *compiler,
        *flags,
        f"-I{work}",
        str(src),
        str(inputs),
        *map(str, controller),
        "-lm",
        "-o",
        str(exe),
    ]
    if LINK_STATIC.get(compiler, True):
        try:
            subprocess.run([*cmd, "-static"], check=True, capture_output=True, text=True)
            LINK_STATIC[compiler] = True
            return exe
        except subprocess.CalledProcessError:
            pass  # no static C library (or the sources fail: the dynamic link below says so)
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    if compiler not in LINK_STATIC:
        LINK_STATIC[compiler] = False  # the dynamic link works where the static one did not
    return exe


def callgrind_total(path: Path) -> int:
    """Ir of a callgrind output file (its ``totals:`` or ``summary:`` line)."""
    for line in path.read_text().splitlines():
        if line.startswith(("totals:", "summary:")):
            return int(line.split()[1])
    raise RuntimeError(f"{path} has no totals line")


def callgrind_ir(exe: Path, n: int, divider: int | None = None, out: Path | None = None) -> int:
    """Ir of the driver ``exe`` running ``n`` ticks (and the speed task every ``divider``-th, default
    the design's) under callgrind, its output in ``out`` (default beside ``exe``). RuntimeError when a
    limit was active (the driver's saturation flags not 0 0: not the settled loop's work)."""
    exe = Path(exe)
    out = out or exe.parent / (f"cg.{exe.name}.{n}" + ("" if divider is None else f".d{divider}"))
    run = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            str(exe),
            str(n),
            *([] if divider is None else [str(divider)]),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    if " saturated 0 0" not in run.stdout or " faults 0," not in run.stdout:
        raise RuntimeError(
            f"{exe.name} {n}: a limit or a fault was active, the run is not the settled loop: {run.stdout}"
        )
    return callgrind_total(out)


def instructions_per_tick(
    cfg: Config,
    method: str = "mprc",
    precision: str = "double",
    *,
    current_on: bool = True,
    speed_on: bool = True,
    schedules=None,
    n1: int = N1,
    n2: int = N2,
    cc: str | None = None,
    objects: list[Path] | None = None,
    core: Path | None = None,
    work: Path | None = None,
    origin: str = "mprc.deploy.cost",
) -> float:
    """Mean instructions per 20 kHz tick of ``method``'s controller of ``cfg`` in ``precision``
    (``double`` or ``float``), the speed task included: ``(Ir(n2) - Ir(n1)) / (n2 - n1)`` of the tick
    driver under callgrind (module docstring), with the current-loop and speed-loop compensation
    switched on as ``current_on`` and ``speed_on`` say. ``objects``: the package's controller compiled
    by `compile_controller` in this ``precision`` and ``cc`` (saves compiling it for each count);
    ``core``, ``origin``: as `build_ticks`. ``work``: the folder to build and count in, which then keeps
    the driver ``work/ticks_<precision>`` and its callgrind outputs ``work/cg.ticks_<precision>.<n1>`` and
    ``.<n2>`` (`callgrind_ir`); default a temporary folder. Needs valgrind and a C compiler (`missing_tools`)."""
    if not 0 < n1 < n2:
        raise ValueError(f"n1 = {n1}, n2 = {n2}: expected 0 < n1 < n2")
    with contextlib.ExitStack() as stack:
        folder = (
            Path(work)
            if work is not None
            else Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="mprc-cost-")))
        )
        exe = build_ticks(
            cfg,
            folder,
            method,
            precision,
            current_on=current_on,
            speed_on=speed_on,
            schedules=schedules,
            cc=cc,
            core=core,
            objects=objects,
            origin=origin,
        )
        return (callgrind_ir(exe, n2) - callgrind_ir(exe, n1)) / (n2 - n1)
