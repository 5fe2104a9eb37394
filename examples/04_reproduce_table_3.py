# %% [markdown]
# # Does the simulation give the paper's Table 3?
# Table 3 of the paper: the gimbal speed ripple of case 2 (omega = 1 rad/s, the rotor at 6000 and
# 10000 rpm) at 60 omega and at the rotor frequency, under PI and under MPRC+PI. These are the runs
# of `mprc reproduce`'s case 2 (the corrected preset with the disturbances calibrated to the paper's
# PI results), with the short durations of `mprc reproduce --quick`, beside the paper's numbers.

# %%
import mprc
from mprc.studies.reproduction.disturbance_calibration import calibrate_disturbances
from mprc.studies.reproduction.cases import run_steady_case
from mprc.studies.reproduction.paper import TABLE3

base = mprc.preset("corrected")
cal = calibrate_disturbances(
    base, "simulation"
)  # the cogging torque and J_r A_r that give the paper's PI ripple
print(
    f"calibrated: cogging {cal.cogging_T_Nm:.3f} N m; J_r A_r "
    + ", ".join(f"{v:.2e} kg m^2 at {rpm} rpm" for rpm, v in cal.JrAr_kgm2.items())
)
cases = {rpm: run_steady_case("case2", cal.config(base, rpm), 1.0, rpm, quick=True) for rpm in (6000, 10000)}
runs = {
    f"{rpm} rpm {label}": getattr(case, attr)
    for rpm, case in cases.items()
    for label, attr in (("PI", "pi"), ("MPRC+PI", "mprc"))
}  # every run's verdict: settled

# %%
print(f"{'rotor':>6s} {'method':8s} {'60 omega [rad/s]':>22s} {'rotor frequency [rad/s]':>26s}")
for method, rpm, paper_amplitudes in TABLE3:
    ours = cases[rpm].harmonics[method]
    paper = list(paper_amplitudes.values())
    print(
        f"{rpm:6d} {method:8s} {ours[0]:10.2e} (paper {paper[0]:.1e}) {ours[1]:12.2e} (paper {paper[1]:.1e})"
    )

# %% [markdown]
# The rotor-frequency ripple under PI matches (it is what J_r A_r was calibrated to). The 60 omega
# ripple under PI is half of Table 3's: the calibration here targets the paper's *simulation*
# (section 4.2: 0.014 rad/s peak to peak, an amplitude of 0.007), while Table 3 is its
# *experiment*, 0.013. `mprc reproduce` also runs case 2 with the paper's sensors and the
# disturbances calibrated to the experiment (`cal = calibrate_disturbances(mprc.preset("realistic"),
# "experiment")`). Under MPRC+PI the simulation leaves far less than the experiment's 0.002: the
# report (`mprc-out/reproduce/report.html`) shows what floor the realistic sensors leave.
