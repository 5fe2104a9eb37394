# %% [markdown]
# # Design the phase schedules on the discrete loop, and check them
# `auto_schedules` sets each resonator's phase to minus the loop's phase at its frequency
# (eqs. 23 and 33), computed on the 1 kHz discrete loop with the simulator's structure. Check the
# complete loop over the envelope, then in the simulator against the paper's schedules.

# %%
import mprc
from mprc import RPM, Profile, Scenario
from mprc.analysis.auto_schedule import auto_schedules
from mprc.analysis.envelope import stability_scan

cfg = mprc.preset("corrected")
auto = auto_schedules(cfg)
scan = stability_scan(cfg, auto)  # 10 gimbal speeds x 45 rotor speeds
w = scan.worst
print(
    f"envelope {'stable' if scan.stable else 'UNSTABLE'}: worst spectral radius {w['spectral_radius']:.5f} "
    f"at omega {w['omega_rad_s']:.2f}, Omega {w['Omega_rad_s']:.0f} rad/s"
)

# %%
rotor = 6000 * RPM
scenario = Scenario(
    duration_s=2.0,
    rotor_speed=Profile.constant(rotor),
    speed_compensation_on_s=0.25,
    current_compensation_on_s=0.25,
)
for label, schedules in (("paper", None), ("auto", auto)):
    r = mprc.simulate(cfg, scenario, schedules)
    h60, hr = r.harmonics("omega_rad_s", [60.0, rotor])
    print(
        f"{label:5s} schedules: {r.verdict}, 60 rad/s {h60.amplitude:.2e}, {rotor:.0f} rad/s {hr.amplitude:.2e} rad/s"
    )
