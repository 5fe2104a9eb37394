"""Firmware folders for Cortex-M targets: ``mprc export-c --target``.

`write_firmware` adds to an exported design (``<name>.h``, `mprc.deploy.export_c.export_c`) what a
bare-metal build needs for QEMU's MPS2 board of the target (`TARGETS`): the controller's C sources and
headers, ``startup.c`` (vector table; reset handler: .data copied, .bss zeroed, FPU enabled through
CPACR), ``semihost.c``, ``link.ld`` (the board's memory map), the tick driver ``replay.c`` with the
recorded inputs ``replay_inputs.c`` (`replay_inputs`: case 2's sensor inputs from a `mprc.simulate`
run, as constant mprc_real data), a ``Makefile``, and ``CMakeLists.txt`` with
``toolchain-<target>.cmake`` for CMake: both with the compile line (`target_flags`) written out.
``host_io.c`` lets the same driver build on the host (`mprc.deploy.target_check`).
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path

from mprc.config import Config
from mprc.deploy.c_sources import CONTROL_SOURCES, control_sources, core_roots
from mprc.deploy.c_template import fill, template
from mprc.deploy.cost import FLAGS
from mprc.errors import InputError
from mprc.units import RPM

__all__ = [
    "Target",
    "TARGETS",
    "DOUBLE_COST_FACTORS",
    "REPLAY",
    "DRIVER_SOURCES",
    "OUTPUT",
    "MANIFEST",
    "arm_toolchain_missing",
    "replay_scenario",
    "replay_inputs",
    "real_literal",
    "copy_headers",
    "write_firmware",
    "target_flags",
]


@dataclass(frozen=True)
class Target:
    """A Cortex-M core on one of QEMU's MPS2 boards.

    Memory maps: QEMU's hw/arm/mps2.c (AN386, AN500: ZBT SSRAM1 at 0x00000000, 4 MiB; SSRAM2/3 at
    0x20000000, 4 MiB) and hw/arm/mps2-tz.c (AN505, secure aliases: SSRAM1 at 0x10000000, 4 MiB; SSRAM2
    at 0x38000000, 2 MiB; the boot vector table at 0x10000000), as QEMU 7.2's ``info mtree -f`` shows
    them."""

    name: str
    cpu: str
    fpu: str
    machine: str
    code_origin: int
    code_bytes: int
    ram_origin: int
    ram_bytes: int
    code_name: str
    ram_name: str
    source: str
    #: the FPU computes in single precision only (double arithmetic is libgcc's software routines)
    single_precision_fpu: bool

    @property
    def default_precision(self) -> str:
        return "float" if self.single_precision_fpu else "double"


_MIB = 1 << 20
TARGETS = {
    t.name: t
    for t in (
        Target(
            "cortex-m4f",
            "cortex-m4",
            "fpv4-sp-d16",
            "mps2-an386",
            0x0,
            4 * _MIB,
            0x20000000,
            4 * _MIB,
            "ZBT SSRAM1",
            "SSRAM2/3",
            "QEMU hw/arm/mps2.c, AN386",
            True,
        ),
        Target(
            "cortex-m7",
            "cortex-m7",
            "fpv5-d16",
            "mps2-an500",
            0x0,
            4 * _MIB,
            0x20000000,
            4 * _MIB,
            "ZBT SSRAM1",
            "SSRAM2/3",
            "QEMU hw/arm/mps2.c, AN500",
            False,
        ),
        Target(
            "cortex-m33",
            "cortex-m33",
            "fpv5-sp-d16",
            "mps2-an505",
            0x10000000,
            4 * _MIB,
            0x38000000,
            2 * _MIB,
            "SSRAM1 (secure alias)",
            "SSRAM2 (secure alias)",
            "QEMU hw/arm/mps2-tz.c, AN505",
            True,
        ),
    )
}

#: the mean tick of ``--precision double`` over that of float on the targets whose FPU computes in single
#: precision only (double arithmetic in libgcc's software routines), measured with mprc target-check
#: for the corrected preset (arm-none-eabi-gcc 12.2.1, -O2 -ffp-contract=off, QEMU 7.2): Cortex-M4F
#: 4639.1 / 217.2 instructions, Cortex-M33 4642.5 / 216.0 (benchmarks/target_cost.py measures them again)
DOUBLE_COST_FACTORS = {"cortex-m4f": 21.4, "cortex-m33": 21.5}

#: the replayed run: case 2 of the paper (omega 1 rad/s, the rotor at 10000 rpm, the compensation on
#: from 0.25 s), 20000 ticks
REPLAY = {"omega_rad_s": 1.0, "rotor_rpm": 10000.0, "compensation_on_s": 0.25, "ticks": 20000}
#: the driver's files (link.ld places their code apart from the controller's)
DRIVER_SOURCES = ("replay.c", "replay_inputs.c", "startup.c", "semihost.c")
#: the file of the outputs the firmware writes
OUTPUT = "replay_outputs.bin"
#: the folder's record of what it was exported for (read by mprc target-check)
MANIFEST = "mprc_target.json"
_FMA_OFF, _FMA_ON = "-ffp-contract=off", "-ffp-contract=fast"
_DEBIAN = "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"


def arm_toolchain_missing() -> str | None:
    """None when arm-none-eabi-gcc is on PATH, else the line saying what to install."""
    if shutil.which("arm-none-eabi-gcc") is None:
        return f"arm-none-eabi-gcc not found on PATH: expected the Debian packages ({_DEBIAN})"
    return None


def target_flags(target: Target, precision: str, fma: bool = False, params=None) -> list[str]:
    """The firmware's compile flags: the core, its FPU and the hard-float ABI, Thumb, the library's
    flags (`mprc.deploy.cost.FLAGS`; with ``fma``, -ffp-contract=fast in place of its
    -ffp-contract=off, so that the compiler fuses multiply-adds into the FPU's VFMA), -fno-math-errno
    (sqrt as the FPU's instruction: IEEE 754 rounds it correctly, the host's call gives the same bits),
    -fstack-usage and -fcallgraph-info=su (each function's frame and calls, for
    `mprc.deploy.target_check`),
    -DMPRC_USE_FLOAT for float, and with ``params`` (`mprc.controllers.params.ServoParams`) the
    controller's capacities sized to that design (`mprc.deploy.design_capacities.capacity_flags`)."""
    from mprc.deploy.design_capacities import capacity_flags

    return [
        f"-mcpu={target.cpu}",
        f"-mfpu={target.fpu}",
        "-mfloat-abi=hard",
        "-mthumb",
        *(_FMA_ON if fma and flag == _FMA_OFF else flag for flag in FLAGS),
        # sqrt as the FPU's instruction, without the C library's errno (and its 1 KB of reentrancy data)
        "-fno-math-errno",
        "-fstack-usage",
        "-fcallgraph-info=su",
        *(["-DMPRC_USE_FLOAT"] if precision == "float" else []),
        *(capacity_flags(params) if params is not None else []),
        "-I.",
    ]


def replay_scenario(method: str):
    """The `mprc.sim.scenario.Scenario` of the replayed run (`REPLAY`) for ``method``."""
    from mprc.sim.scenario import Scenario

    return Scenario(
        duration_s=1.0,
        speed_ref=REPLAY["omega_rad_s"],
        rotor_speed=REPLAY["rotor_rpm"] * RPM,
        current_compensation_on_s=REPLAY["compensation_on_s"],
        speed_compensation_on_s=REPLAY["compensation_on_s"],
        method=method,
    )


def real_literal(value: float, precision: str) -> str:
    """``value`` as an exact C literal of mprc_real in ``precision``: for float, the float nearest it
    (round to nearest, as a C cast from double and numpy's float32 conversion round) in hexadecimal with
    an ``f`` suffix and without the trailing zeros of its 24-bit significand, so that the target
    converts nothing at run time; for double, its hexadecimal."""
    import numpy as np

    if precision != "float":
        return float(value).hex()
    significand, exponent = float(np.float32(value)).hex().split("p")
    return f"{significand.rstrip('0').rstrip('.')}p{exponent}f"


def _table(name: str, values, precision: str) -> list[str]:
    hexes = [real_literal(v, precision) for v in values]
    return (
        [f"const mprc_real {name}[{len(hexes)}] = {{"]
        + [f"    {', '.join(hexes[i : i + 6])}," for i in range(0, len(hexes), 6)]
        + ["};"]
    )


def _describe(method: str, precision: str) -> str:
    return (
        f"{method}, omega_ref {REPLAY['omega_rad_s']:g} rad/s, rotor {REPLAY['rotor_rpm']:g} rpm, "
        f"compensation on at {REPLAY['compensation_on_s']:g} s, {REPLAY['ticks']} ticks, {precision}"
    )


def replay_inputs(cfg: Config, method: str, precision: str, schedules=None) -> tuple[str, str]:
    """``replay_inputs.h`` and ``replay_inputs.c``: the sensor inputs of `mprc.simulate` of the replayed
    run (`replay_scenario`, ``REPLAY['ticks']`` ticks at cfg's current rate) in ``precision``, as exact
    literals of mprc_real (`real_literal`: rounded as the simulator's cast from double rounds its
    controller's inputs): the currents i_d, i_q of every tick and, at every speed task, the measured
    and reference speeds, the rotor speed and the angle; with the run's preload (its PI steady state,
    `mprc.sim.kernel.start_state`) and the ticks at which the compensation switched on."""
    import numpy as np

    from mprc import simulate
    from mprc.sim.kernel import start_state

    scenario = replay_scenario(method)
    ticks, div = REPLAY["ticks"], cfg.speed_divider
    scenario = type(scenario)(**{**scenario.__dict__, "duration_s": ticks * cfg.T_current_s})
    run = simulate(cfg, scenario, schedules, precision=precision)
    if not run.completed or run["i_d_A"].size < ticks:
        raise InputError(f"the replayed run of {method} did not complete its {ticks} ticks")
    _, ss, _ = start_state(cfg, scenario)
    k = np.arange(0, ticks, div)
    text = _describe(method, precision)
    on = {
        loop: math.ceil(getattr(scenario, f"{loop}_compensation_on_s") / cfg.T_current_s)
        if math.isfinite(getattr(scenario, f"{loop}_compensation_on_s"))
        else ticks
        for loop in ("current", "speed")
    }
    header = fill(
        template("target_replay_inputs.h.in"),
        SCENARIO=text,
        TICKS=str(ticks),
        SPEED_TICKS=str(k.size),
        CURRENT_ON_TICK=str(on["current"]),
        SPEED_ON_TICK=str(on["speed"]),
        PRELOAD_IQ_A=real_literal(ss.i_q_A, precision),
        PRELOAD_UD_V=real_literal(ss.u_d_V, precision),
        PRELOAD_UQ_V=real_literal(ss.u_q_V, precision),
    )
    lines = [
        f"/* replay_inputs.c: {text} (mprc.deploy.target.replay_inputs) */",
        '#include "replay_inputs.h"',
        "",
    ]
    for name, values in (
        ("replay_i_d_A", run["i_d_A"][:ticks]),
        ("replay_i_q_A", run["i_q_A"][:ticks]),
        ("replay_omega_meas_rad_s", run["omega_meas_rad_s"][k]),
        ("replay_omega_ref_rad_s", run["omega_ref_rad_s"][k]),
        ("replay_rotor_speed_rad_s", run["rotor_speed_rad_s"][k]),
        ("replay_theta_rad", np.mod(run["theta_rad"][k], 2 * math.pi)),
    ):
        lines += _table(name, values, precision)
    return header, "\n".join(lines) + "\n"


def _in_source_folder(flag: str) -> str:
    """A Makefile flag that names the firmware folder (-I., link.ld) as CMakeLists.txt writes it."""
    return {"-I.": "-I${CMAKE_CURRENT_SOURCE_DIR}", "link.ld": "${CMAKE_CURRENT_SOURCE_DIR}/link.ld"}.get(
        flag, flag
    )


def copy_headers(out: Path) -> list[Path]:
    """Copy the controller's headers (include/mprc/*.h) into ``out/mprc``: their paths. Apart from
    `write_firmware`, whose flat files a `mprc.outputs.Staging` folder moves into place."""
    include = next(root / "include" / "mprc" for root in core_roots() if (root / "include" / "mprc").is_dir())
    (Path(out) / "mprc").mkdir(exist_ok=True)
    return [Path(shutil.copy(h, Path(out) / "mprc" / h.name)) for h in sorted(include.glob("*.h"))]


def write_firmware(
    out: Path,
    cfg: Config,
    *,
    target: str,
    precision: str,
    method: str,
    name: str,
    schedules=None,
    fma: bool = False,
) -> list[Path]:
    """Write the firmware files of ``target`` (a key of `TARGETS`) to ``out``, which holds ``<name>.h``
    already: their paths (all in ``out`` itself; the headers come with `copy_headers`). ``fma``
    compiles with -ffp-contract=fast (`target_flags`). The controller's capacities are the design's
    (`mprc.deploy.design_capacities`)."""
    from mprc.controllers.from_config import controller_params
    from mprc.controllers.methods import method as registered

    t = TARGETS[target]
    out = Path(out)
    written = []
    for src in control_sources():
        written.append(Path(shutil.copy(src, out / src.name)))
    header, inputs = replay_inputs(cfg, method, precision, schedules)
    angle = registered(method).reads_angle
    flags = target_flags(t, precision, fma, controller_params(cfg, schedules, method))
    variant = f"{precision}, -ffp-contract=fast" if fma else precision
    ldflags = ["-nostartfiles", "-T", "link.ld", "-Wl,-Map=firmware.map"]
    build = {
        "CPU": t.cpu,
        "TARGET": t.name,
        "PRECISION": variant,
        "MACHINE": t.machine,
    }
    files = {
        "replay_inputs.h": header,
        "replay_inputs.c": inputs,
        "replay.c": fill(
            template("target_replay.c.in"),
            CPU=t.cpu,
            TARGET=t.name,
            NAME=name,
            NAME_UPPER=name.upper(),
            SCENARIO=_describe(method, precision),
            OUTPUT=OUTPUT,
            TICKS=str(REPLAY["ticks"]),
            ANGLE_NOTE=", mprc_servo_set_angle" if angle else "",
            SET_ANGLE=template("target_set_angle.c.in").splitlines() if angle else [],
        ),
        "startup.c": fill(template("target_startup.c.in"), CPU=t.cpu),
        "semihost.h": template("target_semihost.h.in"),
        "semihost.c": template("target_semihost.c.in"),
        "host_io.c": template("target_host_io.c.in"),
        "link.ld": fill(
            template("target_link.ld.in"),
            CPU=t.cpu,
            MACHINE=t.machine,
            TARGET=t.name,
            MEMORY_SOURCE=t.source,
            CODE_NAME=t.code_name,
            CODE_ORIGIN=f"0x{t.code_origin:08X}",
            CODE_LENGTH=f"0x{t.code_bytes:X}",
            RAM_NAME=t.ram_name,
            RAM_ORIGIN=f"0x{t.ram_origin:08X}",
            RAM_LENGTH=f"0x{t.ram_bytes:X}",
        ),
        "Makefile": fill(
            template("target_Makefile.in"),
            **build,
            OUTPUT=OUTPUT,
            CFLAGS=" ".join(flags),
            LDFLAGS=" ".join(ldflags),
            CONTROLLER_SOURCES=" ".join(CONTROL_SOURCES),
        ),
        f"toolchain-{t.name}.cmake": fill(
            template("target_toolchain.cmake.in"),
            **build,
            CORE_FLAGS=" ".join(f for f in flags if f.startswith("-m")),
        ),
        "CMakeLists.txt": fill(
            template("target_CMakeLists.txt.in"),
            **build,
            # the Makefile's -I. and link.ld are the folder's, and CMake compiles in its build folder
            CFLAGS=" ".join(_in_source_folder(f) for f in flags),
            LDFLAGS=" ".join(_in_source_folder(f) for f in ldflags),
            CONTROLLER_SOURCES=" ".join(CONTROL_SOURCES),
            DRIVER_SOURCES=" ".join(DRIVER_SOURCES),
        ),
    }
    files[MANIFEST] = json.dumps(
        {
            "target": t.name,
            "precision": precision,
            "fma": fma,
            "method": method,
            "name": name,
            "cflags": flags,
        },
        indent=2,
    )
    for fname, text in files.items():
        path = out / fname
        path.write_text(text if text.endswith("\n") else text + "\n")
        written.append(path)
    return written
