"""What a design's controller takes of a target's memory, from the target's own compiler.

`controller_sizes` compiles a probe of the controller's headers with arm-none-eabi-gcc, the target's
flags and the design's capacities (`mprc.deploy.design_capacities`), and reads the sizes of
``mprc_servo`` (the state, in RAM) and ``mprc_servo_params`` (the design's constant data, in flash)
as that compiler lays them out (its enums are one byte: arm-none-eabi-gcc's short enums).
`check_fits` refuses a design whose state exceeds the RAM allowed for it.
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

from mprc.deploy.c_sources import core_roots
from mprc.errors import InputError

__all__ = ["controller_sizes", "check_fits"]

_PROBE = """#include "mprc/servo.h"
char mprc_probe_state[sizeof(mprc_servo)];
char mprc_probe_params[sizeof(mprc_servo_params)];
"""


def controller_sizes(flags: list[str]) -> dict[str, int]:
    """``{"state_bytes": sizeof(mprc_servo), "params_bytes": sizeof(mprc_servo_params)}`` [bytes] under
    arm-none-eabi-gcc with ``flags`` (the target's, with the capacity -D flags)."""
    includes = [f"-I{root / 'include'}" for root in core_roots()]
    with tempfile.TemporaryDirectory(prefix="mprc-probe-") as tmp:
        src, obj = Path(tmp) / "probe.c", Path(tmp) / "probe.o"
        src.write_text(_PROBE)
        cc = ["arm-none-eabi-gcc", *flags, "-fno-common", *includes, "-c", str(src), "-o", str(obj)]
        run = subprocess.run(cc, capture_output=True, text=True)
        if run.returncode != 0:
            raise InputError(f"the controller's headers do not compile for the target: {run.stderr.strip()}")
        nm = subprocess.run(["arm-none-eabi-nm", "-S", str(obj)], capture_output=True, text=True, check=True)
    sizes = {p[3]: int(p[1], 16) for p in (line.split() for line in nm.stdout.splitlines()) if len(p) == 4}
    return {"state_bytes": sizes["mprc_probe_state"], "params_bytes": sizes["mprc_probe_params"]}


def check_fits(state_bytes: int, ram_bytes: int, what: str) -> None:
    """InputError when the controller's state of ``state_bytes`` exceeds ``ram_bytes`` (``what`` names
    the limit: the board's RAM, or the --ram-bytes given)."""
    if state_bytes > ram_bytes:
        raise InputError(
            f"the design does not fit the target's memory: its controller state (mprc_servo) needs "
            f"{state_bytes} B of RAM, {state_bytes - ram_bytes} B more than the {ram_bytes} B of {what}"
        )
