"""Instructions per 1 ms communication step of the closed-loop FMU, FMI 2 and 3, counted by callgrind.

    python benchmarks/fmu_instructions.py [--python]

Exports the closed-loop FMU of the corrected preset in FMI 2 and 3 and counts, with valgrind's
callgrind (deterministic, unlike the wall clock of a shared machine):

- the FMU's own C per step: ``fmu_dostep.c`` (built here against FMPy's FMI headers) drives the
  binary through its FMI functions, N and 2N doStep calls of 1 ms; the difference over N is the
  cost of one step (the plant's RK4, the kernel and the controller for 20 current periods, and the
  FMI wrapper);
- the plant's share: the FMI 2 FMU's sources rebuilt without ``-flto`` (so that the plant stays a
  function of its own) and counted the same way, with ``mprc_plant_step_torques`` inclusive (its
  RK4 and libm's calls) per 50 us current period;
- with ``--python`` (slow: about a minute per run), FMPy's ``simulate_fmu`` in three ways (from the
  .fmu file recording every output, extracted recording every output, extracted recording the
  speed only), each after a warm-up call, for 0.5 s and 1 s; the difference over 500 steps is the
  cost of one step in FMPy, the rest of the 0.5 s call beyond the warm-up (the ``file`` mode: one
  run with the warm-up only) is the fixed cost of loading.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROTOR = 1047.1975511965977  # 10000 rpm
_PY = (
    """
import sys, tempfile
from fmpy import extract, read_model_description, simulate_fmu
path, mode, T = sys.argv[1], sys.argv[2], float(sys.argv[3])
folder = extract(path, unzipdir=tempfile.mkdtemp())
md = read_model_description(folder, validate=False)
sv = {"rotor_speed_rad_s": %r}
def run(T):
    if mode == "file":
        simulate_fmu(path, stop_time=T, output_interval=1e-3, start_values=sv)
    else:
        simulate_fmu(folder, model_description=md, stop_time=T, output_interval=1e-3, start_values=sv,
                     output=None if mode == "extracted" else ["omega_rad_s"], validate=False)
run(0.01)
if T > 0:
    run(T)
"""
    % ROTOR
)


def instructions(cmd: list[str]) -> int:
    """Instructions callgrind counts for ``cmd`` (the whole process)."""
    r = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *cmd],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(re.search(r"refs:\s+([\d,]+)", r.stderr).group(1).replace(",", ""))


def plant_share(driver: Path, folder: Path, vr: int, n: int) -> tuple[float, float]:
    """(instructions per step, of which the plant's per current period) of the FMU in ``folder`` rebuilt
    from its sources without -flto; callgrind's inclusive count of mprc_plant_step_torques."""
    from fmpy import read_model_description

    from mprc.deploy.fmu.build import compile_binary

    md = read_model_description(str(folder), validate=False)
    files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    binary = folder / "plain.so"
    cmd = compile_binary(folder / "sources", files, {}, binary)
    subprocess.run([c for c in cmd if c != "-flto"], check=True)  # the same command, separate compilation
    totals, plant = [], []
    for k in (n, 2 * n):
        out = folder / f"cg{k}"
        subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                f"--callgrind-out-file={out}",
                str(driver),
                "2",
                str(binary),
                str(k),
                str(vr),
            ],
            capture_output=True,
            check=True,
        )
        text = subprocess.run(
            ["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        totals.append(int(re.search(r"([\d,]+)\s.*PROGRAM TOTALS", text)[1].replace(",", "")))
        plant.append(int(re.search(r"([\d,]+)\s.*mprc_plant_step_torques", text)[1].replace(",", "")))
    return (totals[1] - totals[0]) / n, (plant[1] - plant[0]) / (20 * n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", action="store_true", help="also count FMPy's simulate_fmu (slow)")
    ap.add_argument("--steps", type=int, default=1000, help="N of the C count (default 1000)")
    args = ap.parse_args()

    from fmpy import extract, read_model_description

    from mprc.config import preset
    from mprc.deploy.fmu import export_fmu
    from mprc.deploy.fmu.build import fmi_headers

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        driver = tmp / "fmu_dostep"
        subprocess.run(
            [
                "cc",
                "-std=c99",
                "-O2",
                f"-I{fmi_headers()}",
                str(HERE / "fmu_dostep.c"),
                "-o",
                str(driver),
                "-ldl",
            ],
            check=True,
        )
        print(
            "closed-loop FMU, corrected preset, rotor at 10000 rpm, 1 ms doStep (20 current periods); "
            "callgrind instructions"
        )
        for fmi in (2, 3):
            path = export_fmu(preset("corrected"), "closed-loop", fmi, tmp / f"loop{fmi}.fmu")
            folder = extract(str(path), unzipdir=tmp / f"x{fmi}")
            md = read_model_description(folder, validate=False)
            vr = next(v.valueReference for v in md.modelVariables if v.name == "rotor_speed_rad_s")
            binary = next((Path(folder) / "binaries").rglob("*.so"))
            n = args.steps
            a, b = (instructions([str(driver), str(fmi), str(binary), str(k), str(vr)]) for k in (n, 2 * n))
            print(f"FMI {fmi}: the FMU's C, per step {(b - a) / n:,.0f}")
            if fmi == 2:
                step, plant = plant_share(driver, Path(folder), vr, n)
                print(
                    f"FMI 2 without -flto: per step {step:,.0f}, of which the plant (mprc_plant_step_torques) "
                    f"{plant:,.0f} per 50 us period"
                )
            if args.python:
                script = tmp / "run.py"
                script.write_text(_PY)
                base = instructions([sys.executable, str(script), str(path), "file", "0"])
                for mode in ("file", "extracted", "omega"):
                    half, one = (
                        instructions([sys.executable, str(script), str(path), mode, t])
                        for t in ("0.5", "1.0")
                    )
                    per = (one - half) / 500
                    line = f"FMI {fmi}: simulate_fmu {mode:9} per step {per:,.0f}"
                    if mode == "file":
                        line += f"; the load (a 0.5 s call - 500 steps - the warm-up) {half - base - 500 * per:,.0f}"
                    print(line)


if __name__ == "__main__":
    main()
