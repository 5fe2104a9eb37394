"""``mprc target-check DIR``: build a firmware folder of ``mprc export-c --target``, run it under QEMU,
compare every output of every tick with the host build, and count its instructions, sizes and stack.

- Build: ``make`` in DIR (its Makefile: arm-none-eabi-gcc, the target's flags).
- Run: ``qemu-system-arm -M <board>`` with semihosting, a time limit (`TIME_LIMIT_S`), and the TCG
  plugin ``templates/target_insn_plugin.c.in`` (built with the host cc), which counts the instructions
  executed outside the driver's code (link.ld's ``__driver_start`` .. ``__driver_end``) and records the
  count at every ``replay_mark`` of the driver: exact counts of executed instructions, the same on every
  run (no cycles: QEMU does not model them).
- Compare: the same replay.c, replay_inputs.c and controller sources built with the host cc
  (`mprc.deploy.cost.FLAGS`: ``-std=c99 -O2 -ffp-contract=off``, and ``-DMPRC_USE_FLOAT`` for float) with
  host_io.c, run, and its outputs compared with the target's: bit for bit, or, for a firmware exported
  with ``--fma`` (-ffp-contract=fast: the target fuses multiply-adds, which the host's x86-64 build
  cannot without -mfma, so its products stay rounded), within `FMA_TOLERANCE` (of the precision) of each
  output's RMS over the run.
- Sizes: ``arm-none-eabi-size`` of the controller's objects (not the driver's): flash = text + data, the
  design's parameters (const data) and the C library's and libgcc's members the controller pulls in (the
  linker map), RAM = data + bss, the state and those members' data. Stack: the worst path of -fstack-usage frames along the -fcallgraph-info call graph
  from the functions the driver calls each tick; the C library functions on the path (sinf, ...) have no
  frame record and are listed apart.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from mprc.deploy.c_sources import CONTROL_SOURCES, c_compiler
from mprc.deploy.c_template import template
from mprc.deploy.cost import FLAGS
from mprc.deploy.target import MANIFEST, OUTPUT, REPLAY, TARGETS, arm_toolchain_missing
from mprc.errors import InputError

__all__ = [
    "TIME_LIMIT_S",
    "TIME_LIMIT_MAX_S",
    "FMA_TOLERANCE",
    "OUTPUTS",
    "TICK_FUNCTIONS",
    "CheckFailed",
    "check",
    "max_differences",
    "within",
    "verdict",
    "markdown",
]

#: QEMU's wall-clock limit for one run [s] (a hang fails the check)
TIME_LIMIT_S = 120.0
#: the longest time limit a run may be given [s] (a day)
TIME_LIMIT_MAX_S = 86400.0
#: per precision, the largest difference between an --fma firmware's outputs and the host build's that
#: passes, relative to that output's RMS over the run. Measured (arm-none-eabi-gcc 12.2.1, QEMU 7.2, the
#: corrected preset's bank and benchmarks/controller_cost.py's BANK_12, on the Cortex-M4F; the M7 and M33
#: gave the same in float): float at most 0.00182 (the preset's u_q_V; BANK_12's u_q_V 0.00145), double
#: at most 2.73e-12 (Cortex-M7, the preset's u_q_V; the single-precision FPUs fuse no double operation:
#: bit identical). The bounds are about five and forty times those.
FMA_TOLERANCE = {"float": 0.01, "double": 1e-10}
#: the outputs of every tick, in the driver's order
OUTPUTS = ("u_d_V", "u_q_V", "i_q_ref_A")
#: the controller's functions the driver calls every tick or speed task (the stack's entry points)
TICK_FUNCTIONS = (
    "mprc_servo_enable",
    "mprc_servo_set_rotor_speed",
    "mprc_servo_set_angle",
    "mprc_servo_speed_step",
    "mprc_servo_current_step",
)


class CheckFailed(RuntimeError):
    """The firmware did not build, crashed, hung, or wrote fewer outputs than expected."""


def _run(cmd, cwd, timeout=None, what: str | None = None) -> subprocess.CompletedProcess:
    """Run cmd; CheckFailed naming ``what`` (else the command) when it fails or outlasts timeout [s]."""
    what = what or " ".join(map(str, cmd[:2]))
    try:
        run = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise CheckFailed(f"{what} did not finish within {timeout:g} s (a hang)") from e
    if run.returncode != 0:
        tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
        raise CheckFailed(f"{what} failed (exit {run.returncode}){': ' if tail else ''}{' | '.join(tail)}")
    return run


def _manifest(folder: Path) -> dict:
    path = folder / MANIFEST
    if not path.is_file():
        raise InputError(
            f"DIR {str(folder)!r} is invalid: expected a folder of mprc export-c --target (no {MANIFEST})"
        )
    try:
        m = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise InputError(
            f"{path} is invalid: expected the JSON that mprc export-c --target writes ({e})"
        ) from e
    if not isinstance(m, dict):
        raise InputError(f"{path} is invalid: expected the JSON object that mprc export-c --target writes")
    for key, kind, what in (("name", str, "a name"), ("method", str, "a method"), ("cflags", list, "a list")):
        if not isinstance(m.get(key), kind) or (
            key == "cflags" and not all(isinstance(f, str) for f in m[key])
        ):
            raise InputError(
                f"{path}: {key} {m.get(key)!r} is invalid: expected {what}"
                + (" of strings" if key == "cflags" else "")
            )
    if not isinstance(m.get("fma", False), bool):
        raise InputError(f"{path}: fma {m['fma']!r} is invalid: expected true or false")
    if m.get("target") not in TARGETS or m.get("precision") not in ("float", "double"):
        raise InputError(
            f"{path}: target {m.get('target')!r}, precision {m.get('precision')!r}: expected one of "
            f"{', '.join(TARGETS)} and float or double"
        )
    return m


def _symbols(elf: Path) -> dict[str, int]:
    out = _run(["arm-none-eabi-nm", str(elf)], elf.parent).stdout
    return {
        parts[2]: int(parts[0], 16)
        for parts in (line.split() for line in out.splitlines())
        if len(parts) == 3
    }


def _plugin(work: Path, cc: str | None) -> Path:
    src = work / "insn_plugin.c"
    src.write_text(template("target_insn_plugin.c.in"))
    lib = work / "insn_plugin.so"
    _run([*c_compiler(cc), "-shared", "-fPIC", "-O2", str(src), "-o", str(lib)], work)
    return lib


def _outputs(path: Path, precision: str) -> np.ndarray:
    dtype = np.float32 if precision == "float" else np.float64
    data = np.fromfile(path, dtype=dtype) if path.is_file() else np.zeros(0, dtype)
    want = REPLAY["ticks"] * len(OUTPUTS)
    if data.size != want:
        raise CheckFailed(
            f"{path.name} holds {data.size} values: expected {want} (the run did not reach its end)"
        )
    return data.reshape(REPLAY["ticks"], len(OUTPUTS))


_MEMBER = re.compile(r"^(\S+\.a\(\S+\))\n\s+(\S+) \(\S+\)$", re.M)
_SECTION = re.compile(r"^ (\.(?:text|rodata|data|bss)\S*)\s+0x[0-9a-f]+\s+0x([0-9a-f]+) (\S+)$", re.M)


def _library_sizes(folder: Path) -> tuple[int, int, list[str]]:
    """The C library's and libgcc's code and data linked for the controller [bytes]: flash (text, rodata,
    data) and RAM (data, bss) of the archive members that the controller's objects pull in, directly or
    through other members (the linker map's "Archive member included" list), and their names."""
    text = (folder / "firmware.map").read_text()
    controller = {Path(s).with_suffix(".o").name for s in CONTROL_SOURCES}
    wanted_by: dict[str, str] = {m[1]: m[2] for m in _MEMBER.finditer(text)}
    pulled: set[str] = set()
    grew = True
    while grew:
        grew = False
        for member, by in wanted_by.items():
            if member not in pulled and (by in controller or by in pulled):
                pulled.add(member)
                grew = True
    flash = ram = 0
    for section, size, member in _SECTION.findall(text.split("Linker script and memory map", 1)[-1]):
        if member in pulled:
            flash += int(size, 16) if not section.startswith(".bss") else 0
            ram += int(size, 16) if section.startswith((".data", ".bss")) else 0
    return flash, ram, sorted(m.split("(")[-1].rstrip(")") for m in pulled)


def _sizes(folder: Path, elf: Path, name: str) -> dict:
    """The controller's memory [bytes]: flash (text + data of its objects, the design's parameters
    ``<name>_params``, const data in the driver's object, and the library code it pulls in) and RAM (its
    objects' data + bss, its state mprc_servo, the driver's ``servo``, and the library data it pulls in),
    with the state, the parameters and the library apart, from arm-none-eabi-size, the ELF's symbol sizes
    and the linker map."""
    objs = [str(folder / Path(s).with_suffix(".o").name) for s in CONTROL_SOURCES]
    out = _run(["arm-none-eabi-size", "-t", *objs], folder).stdout.splitlines()[-1].split()
    text, data, bss = (int(x) for x in out[:3])
    lines = _run(["arm-none-eabi-nm", "-S", str(elf)], folder).stdout.splitlines()
    symbols = {p[3]: int(p[1], 16) for p in (line.split() for line in lines) if len(p) == 4}
    state, params = symbols["servo"], symbols[f"{name}_params"]
    lib_flash, lib_ram, members = _library_sizes(folder)
    return {
        "flash_bytes": text + data + params + lib_flash,
        "ram_bytes": data + bss + state + lib_ram,
        "state_bytes": state,
        "params_bytes": params,
        "library_flash_bytes": lib_flash,
        "library_ram_bytes": lib_ram,
        "library_members": members,
    }


_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*?\\n[^"]*?(?:\\n(\d+) bytes \([^)]*\))?"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def _stack(folder: Path, suffix: str) -> tuple[int, list[str], str]:
    """The worst stack depth [bytes] from the tick functions, the library functions on the graph without a
    frame record, and the worst path."""
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    for src in CONTROL_SOURCES:
        ci = folder / Path(src).with_suffix(".ci").name
        if not ci.is_file():
            raise CheckFailed(f"{ci.name} is missing: the Makefile's CFLAGS need -fcallgraph-info=su")
        text = ci.read_text()
        for title, size in _NODE.findall(text):
            if size:
                frames[title] = int(size)
        for a, b in _EDGE.findall(text):
            calls.setdefault(a, set()).add(b)
    unknown: set[str] = set()

    def depth(fn: str, seen: tuple[str, ...]) -> tuple[int, tuple[str, ...]]:
        if fn not in frames:
            unknown.add(fn)
            return 0, (fn,)
        best = (0, ())
        for callee in calls.get(fn, ()):
            if callee not in seen:
                best = max(best, depth(callee, seen + (fn,)))
        return frames[fn] + best[0], (fn, *best[1])

    entries = [f + suffix for f in TICK_FUNCTIONS if f + suffix in frames]
    if not entries:
        raise CheckFailed(f"the call graph has none of the tick functions ({', '.join(TICK_FUNCTIONS)})")
    worst = max(depth(f, ()) for f in entries)
    return worst[0], sorted(unknown), " -> ".join(worst[1])


def check(
    folder, *, cc: str | None = None, qemu: str = "qemu-system-arm", time_limit_s: float = TIME_LIMIT_S
) -> dict:
    """Build, run and compare the firmware folder (module docstring): the report's dict, whose
    ``passed`` says whether the outputs agree with the host's (bit for bit, or within `FMA_TOLERANCE`
    for an --fma firmware). InputError for a folder that is not a firmware folder or a missing tool;
    CheckFailed for a build, a crash, or a run (QEMU's or the host's) longer than ``time_limit_s``."""
    folder = Path(folder).resolve()
    if not folder.is_dir():
        raise InputError(f"DIR {str(folder)!r} is invalid: expected a folder of mprc export-c --target")
    m = _manifest(folder)
    t = TARGETS[m["target"]]
    host_cc = c_compiler(cc)[0]
    for line in (
        arm_toolchain_missing(),
        None
        if shutil.which(qemu)
        else f"{qemu} not found on PATH: expected the Debian package qemu-system-arm",
        None if shutil.which("make") else "make not found on PATH: expected the Debian package make",
        None
        if shutil.which(host_cc)
        else f"{host_cc} (the host C compiler) not found on PATH: expected the Debian package gcc",
    ):
        if line:
            raise InputError(line)
    _run(["make", "-s", "firmware.elf"], folder)
    elf = folder / "firmware.elf"
    sym = _symbols(elf)
    with tempfile.TemporaryDirectory(prefix="mprc-target-") as tmp:
        work = Path(tmp)
        plugin = _plugin(work, cc)
        marks = work / "marks.bin"
        (folder / OUTPUT).unlink(missing_ok=True)
        _run(
            [
                qemu,
                "-M",
                t.machine,
                "-nographic",
                "-monitor",
                "none",
                "-serial",
                "none",
                "-semihosting-config",
                "enable=on,target=native",
                "-plugin",
                f"{plugin},lo={sym['__driver_start']:#x},hi={sym['__driver_end']:#x},"
                f"mark={sym['replay_mark'] & ~1:#x},out={marks}",
                "-kernel",
                str(elf),
            ],
            folder,
            timeout=time_limit_s,
            what="the firmware under qemu-system-arm (a fault or a failed call ends it with exit 1)",
        )
        target_out = _outputs(folder / OUTPUT, m["precision"])
        counts = np.fromfile(marks, dtype=np.uint64).astype(np.int64)
        if counts.size != 3 * REPLAY["ticks"]:
            raise CheckFailed(f"{counts.size} marks: expected {3 * REPLAY['ticks']}")
        counts = counts.reshape(-1, 3)
        # the library's flags and the firmware's defines (precision, the design's capacities)
        host_flags = [*FLAGS, *(f for f in m["cflags"] if f.startswith("-D")), f"-I{folder}"]
        sources = [str(folder / s) for s in ("replay.c", "replay_inputs.c", "host_io.c", *CONTROL_SOURCES)]
        host = work / "host_replay"
        _run([*c_compiler(cc), *host_flags, *sources, "-lm", "-o", str(host)], work)
        _run([str(host)], work, timeout=time_limit_s, what="the host build of the driver")
        host_out = _outputs(work / OUTPUT, m["precision"])
    bits = np.uint32 if m["precision"] == "float" else np.uint64
    differ = np.argwhere(target_out.view(bits) != host_out.view(bits))
    fma = bool(m.get("fma", False))
    largest = max_differences(target_out, host_out)
    speed = counts[:, 1] - counts[:, 0]
    current = counts[:, 2] - counts[:, 1]
    tick = counts[:, 2] - counts[:, 0]
    speed_ticks = speed[:: _divider(folder, m["name"])]
    sizes = _sizes(folder, elf, m["name"])
    stack, unknown, path = _stack(folder, "_f32" if m["precision"] == "float" else "_f64")
    report = {
        "target": t.name,
        "cpu": t.cpu,
        "qemu_machine": t.machine,
        "precision": m["precision"],
        "method": m["method"],
        "ticks": REPLAY["ticks"],
        "toolchain": _run(["arm-none-eabi-gcc", "--version"], folder).stdout.splitlines()[0],
        "cflags": m["cflags"],
        "host_cc": " ".join(c_compiler(cc)),
        "host_cflags": host_flags[:-1],
        "fma": fma,
        "bit_identical": bool(differ.size == 0),
        "first_difference": None,
        "max_difference": largest,
        "tolerance_relative_to_rms": FMA_TOLERANCE[m["precision"]] if fma else None,
        "passed": bool(differ.size == 0 or fma and within(largest, FMA_TOLERANCE[m["precision"]])),
        "instructions_per_tick_mean": float(tick.mean()),
        "instructions_worst_tick": int(tick.max()),
        "instructions_current_step": int(current.max()),
        "instructions_speed_task": int(speed_ticks.max()),
        **sizes,
        "stack_bytes": stack,
        "stack_path": path,
        "stack_without_frames": unknown,
    }
    if differ.size:
        k, j = (int(x) for x in differ[0])
        report["first_difference"] = {
            "tick": k,
            "output": OUTPUTS[j],
            "target": float(target_out[k, j]),
            "host": float(host_out[k, j]),
            "values_differing": int(differ.shape[0]),
        }
    return report


def max_differences(target_out: np.ndarray, host_out: np.ndarray) -> dict[str, dict]:
    """Per output (`OUTPUTS`): the largest absolute difference over the run (in the output's unit), the
    same relative to the host's RMS of that output over the run, and the tick where it occurs."""
    t, h = target_out.astype(np.float64), host_out.astype(np.float64)
    diff = np.abs(t - h)
    rms = np.sqrt(np.mean(h**2, axis=0))
    out = {}
    for j, name in enumerate(OUTPUTS):
        k = int(np.argmax(diff[:, j]))
        worst = float(diff[k, j])
        out[name] = {
            "absolute": worst,
            "relative_to_rms": worst / float(rms[j]) if rms[j] > 0 else (0.0 if worst == 0 else float("inf")),
            "tick": k,
        }
    return out


def within(largest: dict[str, dict], tolerance: float) -> bool:
    """Every output's largest difference (`max_differences`) at most ``tolerance`` of its RMS (NaN is not)."""
    return all(d["relative_to_rms"] <= tolerance for d in largest.values())


def verdict(r: dict) -> str:
    """One line: why the report did not pass (the first differing tick and output, or the largest
    difference over the tolerance); empty when it passed."""
    if r["passed"]:
        return ""
    diff = r["first_difference"]
    first = (
        f"first at tick {diff['tick']} ({diff['output']}: target {diff['target']!r}, host {diff['host']!r}; "
        f"{diff['values_differing']} values differ)"
    )
    if not r["fma"]:
        return f"the outputs differ from the host build's, {first}"
    name, worst = next(
        (name, d)
        for name, d in r["max_difference"].items()
        if not within({name: d}, r["tolerance_relative_to_rms"])
    )
    return (
        f"the largest difference from the host build, {worst['relative_to_rms']:.3g} of {name}'s RMS at tick "
        f"{worst['tick']}, exceeds the --fma tolerance {r['tolerance_relative_to_rms']:g}; {first}"
    )


def _divider(folder: Path, name: str) -> int:
    text = (folder / f"{name}.h").read_text()
    found = re.search(rf"#define {name.upper()}_SPEED_DIVIDER (\d+)", text)
    if not found:
        raise CheckFailed(f"{name}.h has no {name.upper()}_SPEED_DIVIDER")
    return int(found[1])


def markdown(r: dict) -> str:
    """The report as a Markdown table."""
    diff = r["first_difference"]
    rows = [
        ("target", f"{r['target']} ({r['cpu']}) on qemu-system-arm -M {r['qemu_machine']}"),
        ("toolchain", r["toolchain"]),
        ("flags", " ".join(r["cflags"])),
        ("precision, method", f"{r['precision']}, {r['method']}{', fused multiply-add' if r['fma'] else ''}"),
        (
            "outputs vs host",
            "bit identical"
            if r["bit_identical"]
            else f"differ from tick {diff['tick']} ({diff['output']}: target {diff['target']!r}, host {diff['host']!r}; "
            f"{diff['values_differing']} values differ)",
        ),
        (
            "largest difference vs host (relative to the output's RMS)",
            "; ".join(
                f"{name} {d['absolute']:.3g} ({d['relative_to_rms']:.3g})"
                for name, d in r["max_difference"].items()
            )
            + (
                f"; tolerance {r['tolerance_relative_to_rms']:g} (--fma: the host's x86-64 build, without "
                "-mfma, fuses nothing)"
                if r["fma"]
                else "; bit identical required"
            ),
        ),
        ("result", "pass" if r["passed"] else "FAIL"),
        ("instructions per tick, mean", f"{r['instructions_per_tick_mean']:.1f}"),
        ("instructions, worst tick", str(r["instructions_worst_tick"])),
        ("instructions, current step (worst)", str(r["instructions_current_step"])),
        ("instructions, speed task (worst)", str(r["instructions_speed_task"])),
        ("ticks replayed", str(r["ticks"])),
        (
            "flash [bytes]",
            f"{r['flash_bytes']} (of it the design's parameters {r['params_bytes']}, the C library's code "
            f"{r['library_flash_bytes']}: {', '.join(r['library_members']) or 'none'})",
        ),
        (
            "RAM [bytes]",
            f"{r['ram_bytes']} (of it the state mprc_servo {r['state_bytes']}, the C library's data "
            f"{r['library_ram_bytes']})",
        ),
        (
            "stack [bytes]",
            f"{r['stack_bytes']} ({r['stack_path']}; without frame records: "
            f"{', '.join(r['stack_without_frames']) or 'none'})",
        ),
    ]
    return "\n".join(["| quantity | value |", "|---|---|", *(f"| {a} | {b} |" for a, b in rows)])
