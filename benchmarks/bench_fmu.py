"""The closed-loop FMU against real time under FMPy, 1 ms communication step.

    python benchmarks/bench_fmu.py [--duration S] [--repeat N] [--fmi 2 3]

Exports the closed-loop FMU of the corrected preset (case 2: 1 rad/s, rotor at 10000 rpm, MPRC on
from the start) in each FMI version asked for (default both, in one process, so that their ratios
compare), then times, best of N, for --duration simulated seconds:

- ``simulate_fmu(file.fmu), every output``: FMPy's whole call from the .fmu file as a user makes it
  (opening the zip, reading and validating the model description, extracting the binary, loading
  and instantiating it, the loop, recording every output every 1 ms, freeing and deleting);
- ``  of which the load``: the same call with stop_time = 0 (everything but the loop), and the
  load's stages one by one;
- ``simulate_fmu(extracted), every output`` and ``..., omega only``: the FMU extracted and its model
  description read once, recording every output or the gimbal speed only;
- a bare master (FMPy's FMU class: doStep and one get per step) and the FMI doStep function called
  through ctypes alone (the FMU's C and one foreign call a step);
- mprc.simulate of the same run, no FMU.

Prints seconds, times real time (simulated seconds per wall-clock second) and microseconds per 1 ms
step, and what the issue's goal (at least 50 times real time, i.e. at most 20 us per 1 ms step)
reads against each. Wall-clock time: on a shared machine report the load average with the numbers.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import tempfile
import time
from pathlib import Path

import numpy as np

GOAL_X_REAL_TIME = 50.0  # the issue's: at least 50 times faster than real time, 1 ms communication step


def reads(x_real_time: float) -> str:
    """What the goal reads against a ratio to real time."""
    return "met" if x_real_time >= GOAL_X_REAL_TIME else "NOT met"


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def initialized(folder, md, fmi: int, rotor: float):
    """An instance of the extracted FMU in step mode with the rotor speed set, and its value references."""
    from fmpy.simulation import instantiate_fmu

    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = instantiate_fmu(folder, md)
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["rotor_speed_rad_s"]], [rotor])
    else:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([vr["rotor_speed_rad_s"]], [rotor])
    fmu.exitInitializationMode()
    return fmu, vr


def bench_version(fmi: int, cfg, rotor: float, step: float, dur: float, repeat: int, tmp: Path) -> list:
    """[(label, seconds, steps or None)] of the FMI ``fmi`` closed-loop FMU; steps None: not a loop."""
    from fmpy import extract, read_model_description, simulate_fmu, supported_platforms
    from fmpy.simulation import instantiate_fmu

    from mprc.deploy.fmu import export_fmu

    n = int(round(dur / step))
    path = str(export_fmu(cfg, "closed-loop", fmi, tmp / f"loop{fmi}.fmu"))
    start = {"rotor_speed_rad_s": rotor}
    rows = [
        (
            "simulate_fmu(file.fmu), every output",
            best(lambda: simulate_fmu(path, stop_time=dur, output_interval=step, start_values=start), repeat),
            n,
        )
    ]
    load = best(lambda: simulate_fmu(path, stop_time=0.0, output_interval=step, start_values=start), repeat)
    rows.append(("  of which the load (stop_time = 0)", load, None))
    folder = extract(path, unzipdir=tmp / f"x{fmi}")
    md = read_model_description(folder)
    stages = [
        ("open the zip: platforms", lambda: supported_platforms(path)),
        ("read + validate modelDescription", lambda: read_model_description(path, validate=True)),
        (
            "extract binaries/",
            lambda: extract(
                path,
                unzipdir=tempfile.mkdtemp(dir=tmp),
                include=lambda name: name.startswith(("resources", "binaries/")),
            ),
        ),
        ("dlopen, instantiate, free", lambda: instantiate_fmu(folder, md).freeInstance()),
    ]
    rows += [(f"    {label}", best(fn, repeat), None) for label, fn in stages]
    for label, output in (("every output", None), ("omega only", ["omega_rad_s"])):
        rows.append(
            (
                f"simulate_fmu(extracted), {label}",
                best(
                    lambda output=output: simulate_fmu(
                        folder,
                        model_description=md,
                        stop_time=dur,
                        output_interval=step,
                        start_values=start,
                        output=output,
                        validate=False,
                    ),
                    repeat,
                ),
                n,
            )
        )

    def bare():
        fmu, vr = initialized(folder, md, fmi, rotor)
        get, out, w = (fmu.getReal if fmi == 2 else fmu.getFloat64), [vr["omega_rad_s"]], np.empty(n)
        for i in range(n):
            fmu.doStep(currentCommunicationPoint=i * step, communicationStepSize=step)
            w[i] = get(out)[0]
        fmu.terminate()
        fmu.freeInstance()

    rows.append(("bare FMPy master: doStep + get", best(bare, repeat), n))

    def raw():  # the FMU's doStep through ctypes, none of FMPy's Python per step
        fmu, _ = initialized(folder, md, fmi, rotor)
        c, h = fmu.component, ctypes.c_double(step)
        if fmi == 2:
            do = fmu.dll["fmi2DoStep"]  # a function object of its own: FMPy's keeps its argtypes
            do.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
            for i in range(n):
                do(c, i * step, h, 1)
        else:
            do = fmu.dll["fmi3DoStep"]
            flag, last = ctypes.c_bool(), ctypes.c_double()
            do.argtypes = [
                ctypes.c_void_p,
                ctypes.c_double,
                ctypes.c_double,
                ctypes.c_bool,
                *[ctypes.c_void_p] * 4,
            ]
            f, t_last = ctypes.addressof(flag), ctypes.addressof(last)
            for i in range(n):
                do(c, i * step, h, True, f, f, f, t_last)
        fmu.terminate()
        fmu.freeInstance()

    rows.append(("the FMU's doStep through ctypes alone", best(raw, repeat), n))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    ap.add_argument("--repeat", type=int, default=5, help="best of N (default 5)")
    ap.add_argument("--fmi", type=int, nargs="+", default=[2, 3], choices=(2, 3))
    args = ap.parse_args()

    import fmpy

    import mprc
    from mprc.config import preset
    from mprc.units import RPM
    from mprc.sim.scenario import Profile, Scenario

    cfg, rotor, step, dur = preset("corrected"), 10000 * RPM, 1e-3, args.duration
    n = int(round(dur / step))
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        results = {fmi: bench_version(fmi, cfg, rotor, step, dur, args.repeat, Path(tmp)) for fmi in args.fmi}
    sc = Scenario(
        duration_s=dur,
        rotor_speed=Profile.constant(rotor),
        speed_compensation_on_s=0.0,
        current_compensation_on_s=0.0,
        record_every=20,
    )
    native = best(lambda: mprc.simulate(cfg, sc), args.repeat)
    print(
        f"closed-loop FMU, corrected preset, case 2 with MPRC from the start, {dur:g} s simulated, 1 ms "
        f"communication step ({n} doStep calls of 20 current periods); FMPy {fmpy.__version__}; best of "
        f"{args.repeat}; wall clock, load average {load_before:.2f} before, {os.getloadavg()[0]:.2f} after"
    )
    goal_us = step / GOAL_X_REAL_TIME * 1e6
    for fmi, rows in results.items():
        print(f"\nFMI {fmi}{'':39}{'seconds':>10}{'x real time':>13}{'us/step':>10}")
        for label, t, steps in rows:
            if steps is None:
                print(f"{label:46}{t:10.4f}")
            else:
                print(f"{label:46}{t:10.4f}{dur / t:13.1f}{t / steps * 1e6:10.2f}")
        whole, load = rows[0][1], rows[1][1]
        print(
            f"{'from the file, the loop alone (the call - load)':46}{whole - load:10.4f}{dur / (whole - load):13.1f}"
            f"{(whole - load) / n * 1e6:10.2f}"
        )
    print(
        f"\n{'mprc.simulate (no FMU), every 20th tick':46}{native:10.4f}{dur / native:13.1f}{native / n * 1e6:10.2f}"
    )
    print(
        f"\nThe goal: at least {GOAL_X_REAL_TIME:g} x real time under FMPy with a 1 ms step, i.e. at most "
        f"{goal_us:g} us per step."
    )
    for fmi, rows in results.items():
        whole, load, extracted = (
            rows[0][1],
            rows[1][1],
            next(t for label, t, _ in rows if "extracted), every" in label),
        )
        print(
            f"FMI {fmi}: from the file over {dur:g} s {dur / whole:.1f} x ({reads(dur / whole)}); its loop "
            f"without the {load * 1e3:.0f} ms load {dur / (whole - load):.1f} x ({reads(dur / (whole - load))}); "
            f"extracted, every output {dur / extracted:.1f} x ({reads(dur / extracted)})"
        )


if __name__ == "__main__":
    main()
