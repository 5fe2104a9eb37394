"""`mprc identify` on the simulator against its own plant: G' at the resonators and J, at 20 dB SNR.

    python benchmarks/identify_accuracy.py [--seconds 30] [--rotor-rpm 1000] [--band 30-300] [--out DIR]

Runs `mprc simulate` of the corrected preset at 1 rad/s with the rotor at ``--rotor-rpm`` and a chirp
of 0.3 A over ``--band`` (rad/s, the resonators' frequencies) added at current_ref for ``--seconds``
s, recorded every 20 kHz tick (so that the currents are averaged over each speed period); adds white
noise to the logged measured speed at 20 dB SNR (its standard deviation a tenth of the speed's,
ripple and response to the excitation included: the noise is added to the log, the run's sensors
are as configured); then `mprc identify` with 2 s segments. Prints, at each resonator of the bank
at that operating point (6p omega, 12p omega, 60 omega, Omega) and at the rotor's orders 1 and 2
(Omega, 2 Omega: the ripple rows), the gain and phase error of G' against
`DiscreteLoop.speed_prime` (the model the simulator's plant is), the coherence and the 95 % phase
interval; the cogging torque identified from the ripple; J against the configured value; each
against the goal (0.5 dB, 2 deg, 3 %), stamped with the commit, the date and the machine.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from run_stamp import stamp

from mprc.cli import main
from mprc.config import preset

GOALS = {"gain_db": 0.5, "phase_deg": 2.0, "J_percent": 3.0}
SNR_DB = 20.0


def add_noise(path: Path, seed: int = 0) -> None:
    """White noise on omega_meas_rad_s at SNR_DB (std of the speed's variation / 10^(SNR/20))."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    # the run's metadata: the file's key-value metadata (a long run's is added there after its schema)
    metadata = {k: v for k, v in (pq.read_metadata(path).metadata or {}).items() if k != b"ARROW:schema"}
    w = table.column("omega_meas_rad_s").to_numpy()
    noise = np.random.default_rng(seed).standard_normal(w.size) * np.std(w - w.mean()) * 10 ** (-SNR_DB / 20)
    i = table.schema.get_field_index("omega_meas_rad_s")
    import pyarrow as pa

    table = table.set_column(i, table.schema.field(i), pa.array(w + noise))
    pq.write_table(table.replace_schema_metadata(metadata), path)


def run(seconds: float, rotor_rpm: float, band: str, out: Path) -> int:
    spec = f"chirp:at=current_ref,amplitude=0.3,band={band},duration={seconds:g},start=0.5"
    sim = out / "run"
    args = ["simulate", "--duration", f"{seconds + 0.5:g}", "--rotor-rpm", f"{rotor_rpm:g}", "--excite", spec]
    if (
        main([*args, "--record-every", "1", "--format", "parquet", "--allow-unsettled", "--out", str(sim)])
        != 0
    ):
        return 1
    log = sim / "timeseries.parquet"
    add_noise(log)
    if main(["identify", str(log), "--segment-s", "2", "--out", str(out / "identify")]) not in (0, 1):
        return 1
    result = json.loads((out / "identify" / "identify.json").read_text())
    print(
        f"identify_accuracy: {seconds:g} s chirp 0.3 A {band} rad/s at current_ref, {SNR_DB:g} dB SNR on the speed"
    )
    print(f"operating point: omega 1 rad/s, rotor {rotor_rpm:g} rpm; {stamp('numpy ' + np.__version__)}")
    print(
        f"{'resonator':<16} {'w rad/s':>9} {'gain dB':>8} {'phase deg':>9} {'coh':>7} {'phase 95%':>9}  goal"
    )
    ok = True
    rows = list(result["resonators"].items())
    rows += [
        (f"rotor order {r['order']:g}", r)
        for r in result["ripple"]
        if r["angle"] == "rotor" and "model_gain" in r
    ]
    for name, p in rows:
        w = p["frequency_rad_s"]
        coherence = p.get("coherence", p.get("speed_plant_coherence"))
        phase_ci = p.get("phase_ci_rad", p.get("speed_plant_phase_ci_rad"))
        gain = p.get("gain", p.get("speed_plant_gain"))
        phase = p.get("phase_rad") if "gain" in p else p["speed_plant_phase_rad"]
        gain_db = 20 * math.log10(gain / p["model_gain"])
        phase_deg = math.degrees(math.remainder(phase - p["model_phase_rad"], 2 * math.pi))
        met = abs(gain_db) <= GOALS["gain_db"] and abs(phase_deg) <= GOALS["phase_deg"]
        ok &= met
        print(
            f"{name:<16} {w:9.4g} {gain_db:+8.3f} {phase_deg:+9.3f} {coherence:7.4f} "
            f"{math.degrees(phase_ci):+9.3f}  {'met' if met else 'MISSED'} (0.5 dB, 2 deg)"
        )
    cogging = [r for r in result["ripple"] if r["table"].startswith("cogging") and "torque_Nm" in r]
    for r in cogging:
        print(
            f"{r['table']}: T_d {r['torque_Nm']:.4g} +- {r['torque_std_Nm']:.2g} N m at "
            f"{r['torque_phase_rad']:+.3f} +- {r['torque_phase_std_rad']:.2g} rad (configured: "
            f"{preset('corrected')['cogging'][0]['T_Nm']:g} N m at 0 rad)"
        )
    J = result["parameters"]["gimbal.J_kgm2"]
    J0 = preset("corrected")["gimbal.J_kgm2"]
    err = 100 * (J["value"] / J0 - 1)
    ok &= abs(err) <= GOALS["J_percent"]
    print(
        f"J {J['value']:.5g} +- {J['std']:.2g} kg m^2 against {J0:g}: {err:+.2f} % "
        f"{'met' if abs(err) <= GOALS['J_percent'] else 'MISSED'} (3 %)"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--rotor-rpm", type=float, default=1000.0)
    parser.add_argument("--band", default="30-300", metavar="LO-HI", help="the chirp's band [rad/s]")
    parser.add_argument("--out", type=Path, default=Path("mprc-out/identify_accuracy"))
    a = parser.parse_args()
    sys.exit(run(a.seconds, a.rotor_rpm, a.band, a.out))
