"""The FMU's binary for this platform, built from its sources with the host C compiler against FMPy's FMI headers."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from mprc.deploy.c_sources import c_compiler
from mprc.errors import InputError, optional_import

__all__ = ["fmi_headers", "platform_folder", "shared_library_suffix", "compile_binary"]


def _fmpy():
    return optional_import("fmpy", "fmu", "mprc export-fmu (FMPy's FMI headers)")


def fmi_headers() -> Path:
    """The folder of the standard FMI 2 and FMI 3 headers that FMPy ships (``fmpy/c-code``)."""
    folder = Path(_fmpy().__file__).parent / "c-code"
    if not (folder / "fmi3Functions.h").is_file():
        raise InputError(f"FMPy's FMI headers are missing from {str(folder)!r}: reinstall fmpy")
    return folder


def platform_folder(fmi: int) -> str:
    """The binaries/ subfolder of this platform: FMI 2 ``linux64``, FMI 3 ``x86_64-linux``."""
    fmpy = _fmpy()
    if sys.platform.startswith("win"):
        raise InputError("mprc export-fmu builds with a POSIX C compiler (cc): Windows is not supported")
    return fmpy.platform if fmi == 2 else fmpy.platform_tuple


def shared_library_suffix() -> str:
    return _fmpy().sharedLibraryExtension


def compile_binary(source_dir: Path, files: list[str], defines: dict[str, str], out: Path) -> list[str]:
    """Compile ``files`` (under ``source_dir``) into the shared library ``out``; returns the command.

    The compiler is ``$CC`` (default ``cc``), C99, ``-O3 -ffp-contract=off`` as the core's own (Release)
    build, so the FMU computes bit for bit what the simulator does (no contraction into fused
    multiply-adds, no fast math), and ``-flto``: the plant, the kernel and the controller inlined
    across their files, about 5 % fewer instructions per step (benchmarks/README.md); without it
    when the compiler cannot. Only the FMI functions are exported (``-fvisibility=hidden``).

    Raises
    ------
    InputError
        No compiler, or the compilation failed (its first error line).
    """
    cc = c_compiler()
    if shutil.which(cc[0]) is None:
        raise InputError(
            f"no C compiler {cc[0]!r} on PATH: mprc export-fmu builds the FMU's binary with it "
            "(install gcc or clang, or set CC)"
        )
    for lto in (["-flto"], []):  # without link-time optimization where the compiler or linker lacks it
        cmd = [
            *cc,
            "-std=c99",
            "-O3",
            "-ffp-contract=off",
            *lto,
            "-fPIC",
            "-shared",
            "-fvisibility=hidden",
            *[f"-D{k}" + (f"={v}" if v else "") for k, v in defines.items()],
            f"-I{source_dir}",
            f"-I{fmi_headers()}",
            *[str(source_dir / f) for f in files],
            "-o",
            str(out),
            "-lm",
        ]
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode == 0:
            return cmd
    errors = [line for line in result.stderr.splitlines() if "error" in line] or result.stderr.splitlines()
    raise InputError(f"compiling the FMU failed: {errors[0] if errors else 'exit ' + str(result.returncode)}")
