# %% [markdown]
# # From a rig to a design: does a design made from a measured response hold on the true plant?
# The datasheet says the corrected preset; the true servo has 17 % more inertia, twice the friction, one
# more current tick of delay in the speed loop, a second cogging row and quantized sensors. Excite the
# true plant (a chirp added to the current reference, `mprc simulate --excite`), identify its response
# (`mprc identify`), design the schedules from it (`mprc design --frf`), simulate that design and the
# datasheet's on the true plant (J at the true value and +-20 % around it), and export the measured one
# as C data (`mprc export-c`). `FULL = True` (benchmarks/rig_to_design.py) runs the rig for 30 s and the
# checks for 2 s; the default is a short run of each.

# %%
import contextlib
import io
import json
from pathlib import Path

import numpy as np

import mprc
from mprc import RPM, Profile, Scenario
from mprc.cli import main
from mprc.config.schedules import load_schedules

FULL = globals().get("FULL", False)
RIG_S, CHECK_S = (30.0, 2.0) if FULL else (12.0, 1.0)
datasheet = mprc.preset("corrected")
TRUE = {
    "gimbal.J_kgm2": 1.17 * datasheet["gimbal.J_kgm2"],
    "gimbal.B_Nms_per_rad": 2 * datasheet["gimbal.B_Nms_per_rad"],
    "gimbal.T_coulomb_Nm": 2 * datasheet["gimbal.T_coulomb_Nm"],
    "sampling.speed_delay_ticks": datasheet["sampling.speed_delay_ticks"] + 1,
    "cogging[2].n": 2,
    "cogging[2].T_Nm": 0.3,
    "sensors.current_quantization": True,
    "sensors.resolver_quantization": True,
}
true_plant = datasheet.replace(TRUE)
plant_args = [a for k, v in TRUE.items() for a in ("--plant-set", f"{k}={str(v).lower()}")]
ROTOR_RPM_MAX = 6000  # the design envelope's top: the rotor resonator inside the band measured with coherence


def run(*argv) -> int:
    """One `mprc` command, its report kept out of this page (the files it writes hold it)."""
    with contextlib.redirect_stdout(io.StringIO()):
        return main(list(argv))


# %% the rig: PI alone, a chirp on the current reference, the 1 kHz log
chirp = f"chirp:at=current_ref,amplitude=0.45,band=3-1200,duration={RIG_S:g}"
sim = ["simulate", "--preset", "corrected", *plant_args, "--speed", "1", "--duration", f"{RIG_S:g}"]
assert (
    run(*sim, "--excite", chirp, "--allow-unsettled", "--out", "rig") == 0
)  # allowed: the chirp is its "growth"

# %% identify: the cogging at 60 rad/s swamps the chirp there, hence the low coherence threshold
ident = ["--excitation-column", "excitation", "--min-coherence", "0.01", "--phase-margin-deg", "90"]
code = run("identify", "rig/timeseries.csv", "--preset", "corrected", *ident, "--out", "identified")
assert code in (0, 1)  # 1: written, with a warning that an interval is wide

# %% the designs: from the measured response (its low-coherence points left out) and from the datasheet
envelope = ["--rotor-rpm-max", str(ROTOR_RPM_MAX), "--no-figures"]
for label, extra in (("measured", ["--frf", "identified/frf.csv"]), ("datasheet", [])):
    design = ["design", "--preset", "corrected", *extra, *envelope, "--save-schedules", f"{label}.toml"]
    assert run(*design, "--force", "--out", f"design_{label}") == 0
frf = json.loads(Path("design_measured/summary.json").read_text())["frf"]
print(f"measured response: {frf['verdict']} with the datasheet model")
for name in frf["resonators"]:
    rows = [d for d in frf["disagreements"] if d["resonator"] == name]
    if rows:
        d = max(rows, key=lambda d: abs(d["difference_deg"]))
        print(
            f"  {name}: arg G' measured {d['measured_deg']:+.1f} vs datasheet {d['modelled_deg']:+.1f} deg at "
            f"{d['frequency_rad_s']:.0f} rad/s (interval +-{d['phase_ci_deg']:.1f}, margin {d['margin_deg']:.1f} deg)"
        )

# %% both designs on the true plant, J at the true value and +-20 % around it, against PI on the same plant
rotor = 6000 * RPM
freqs = [60.0, 120.0, rotor]


def ripple(plant, schedules):
    on = CHECK_S / 4
    scenario = Scenario(
        duration_s=CHECK_S,
        rotor_speed=Profile.constant(rotor),
        **({} if schedules is None else {"speed_compensation_on_s": on, "current_compensation_on_s": on}),
    )
    r = mprc.simulate(plant, scenario, schedules=schedules, controller=datasheet)
    return r, {h.frequency_rad_s: h.amplitude for h in r.harmonics("omega_rad_s", freqs)}


runs = {}
for scale in (1.0, 0.8, 1.2):
    plant = true_plant.replace({"gimbal.J_kgm2": scale * true_plant["gimbal.J_kgm2"]})
    _, pi = ripple(plant, None)
    for label in ("measured", "datasheet"):
        r, mp = ripple(plant, load_schedules(f"{label}.toml", datasheet))
        runs[f"{label}, J x{scale:g}"] = r
        dbs = ", ".join(f"{20 * np.log10(mp[w] / pi[w]):+.1f} dB at {w:.0f} rad/s" for w in (60.0, rotor))
        print(f"{label:9s} design, true J x{scale:g}: {r.verdict}; {dbs}")

# %% the measured design as C data for the firmware
assert run("export-c", "--preset", "corrected", "--schedule", "measured.toml", "--out", "firmware") == 0
print("exported", ", ".join(sorted(p.name for p in Path("firmware").iterdir())))
