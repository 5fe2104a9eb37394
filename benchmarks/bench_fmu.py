"""The closed-loop FMU against real time under FMPy, 1 ms communication step.

    python benchmarks/bench_fmu.py [--duration S] [--repeat N] [--fmi 2|3]

Exports the closed-loop FMU of the corrected preset (case 2: 1 rad/s, rotor at 10000 rpm, MPRC on
from the start), then times three ways of running it for --duration simulated seconds (best of N):

- ``simulate_fmu(file.fmu)``: FMPy's whole call from the .fmu file (unzipping, reading the model
  description, loading the binary, the simulation loop, recording every output every 1 ms);
- ``simulate_fmu(extracted)``: the same with the FMU extracted and its model description read once,
  recording the gimbal speed only;
- a bare master: FMPy's FMU class, doStep and one getReal per 1 ms step.

Prints each time and its ratio to real time (simulated seconds per wall-clock second), and the
speed of mprc.simulate on the same run for comparison.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    ap.add_argument("--repeat", type=int, default=5, help="best of N (default 5)")
    ap.add_argument("--fmi", type=int, default=2, choices=(2, 3))
    args = ap.parse_args()

    import fmpy
    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.simulation import instantiate_fmu

    import mprc
    from mprc.config import preset
    from mprc.deploy.fmu import export_fmu
    from mprc.sim.scenario import RPM, Profile, Scenario

    cfg, rotor, step, dur = preset("corrected"), 10000 * RPM, 1e-3, args.duration
    with tempfile.TemporaryDirectory() as tmp:
        path = export_fmu(cfg, "closed-loop", args.fmi, Path(tmp) / "loop.fmu")
        start = {"rotor_speed_rad_s": rotor}
        whole = best(lambda: simulate_fmu(str(path), stop_time=dur, output_interval=step, start_values=start),
                     args.repeat)
        folder = extract(str(path), unzipdir=Path(tmp) / "x")
        md = read_model_description(folder)
        extracted = best(lambda: simulate_fmu(folder, model_description=md, stop_time=dur, output_interval=step,
                                              start_values=start, output=["omega_rad_s"], validate=False),
                         args.repeat)
        vr = {v.name: v.valueReference for v in md.modelVariables}

        def bare():
            fmu = instantiate_fmu(folder, md)
            get = fmu.getReal if args.fmi == 2 else fmu.getFloat64
            put = fmu.setReal if args.fmi == 2 else fmu.setFloat64
            if args.fmi == 2:
                fmu.setupExperiment(startTime=0.0)
                fmu.enterInitializationMode()
            else:
                fmu.enterInitializationMode(startTime=0.0)
            put([vr["rotor_speed_rad_s"]], [rotor])
            fmu.exitInitializationMode()
            n, out, w = int(round(dur / step)), [vr["omega_rad_s"]], np.empty(int(round(dur / step)))
            for i in range(n):
                fmu.doStep(currentCommunicationPoint=i * step, communicationStepSize=step)
                w[i] = get(out)[0]
            fmu.terminate()
            fmu.freeInstance()
        bare_s = best(bare, args.repeat)
        sc = Scenario(duration_s=dur, rotor_speed=Profile.constant(rotor), speed_mprc_on_s=0.0, current_mprc_on_s=0.0,
                      record_every=20)
        native = best(lambda: mprc.simulate(cfg, sc), args.repeat)
    print(f"closed-loop FMU (FMI {args.fmi}), corrected preset, case 2 with MPRC from the start, {dur:g} s simulated, "
          f"1 ms communication step ({int(round(dur / step))} doStep calls of 20 current periods); FMPy "
          f"{fmpy.__version__}; best of {args.repeat}")
    print(f"{'':44}{'seconds':>10}{'x real time':>14}")
    for label, t in (("simulate_fmu(file.fmu), every output", whole),
                     ("simulate_fmu(extracted), omega only", extracted),
                     ("bare FMPy master: doStep + getReal", bare_s),
                     ("mprc.simulate (no FMU), every 20th tick", native)):
        print(f"{label:44}{t:10.4f}{dur / t:14.1f}")


if __name__ == "__main__":
    main()
