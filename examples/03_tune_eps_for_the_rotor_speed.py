# %% [markdown]
# # How large may eps_Omega be for a faster or slower rotor?
# The rotor resonator's gain eps_v eps_Omega sets how fast the unbalance ripple dies; too large
# and the 1 kHz loop goes unstable. The limit depends on the rotor speed: compute it on the
# complete discrete loop, then run the simulator at a safe fraction of it.

# %%
import mprc
from mprc import RPM, Profile, Scenario
from mprc.analysis.pi_forms import complete_loop_eps_omega_limit

cfg = mprc.preset("corrected")
for rpm in (4000, 6000, 8000, 10000):
    limit = complete_loop_eps_omega_limit(cfg, rpm * RPM)
    chosen = cfg.replace({"mprc.eps_Omega": round(0.5 * limit, 3)})  # a gain margin of 2
    r = mprc.simulate(
        chosen,
        Scenario(
            duration_s=2.0,
            rotor_speed=Profile.constant(rpm * RPM),
            speed_compensation_on_s=0.25,
            current_compensation_on_s=0.25,
        ),
    )
    (h,) = r.harmonics("omega_rad_s", [rpm * RPM])
    print(
        f"{rpm:5d} rpm: largest stable eps_Omega {limit:.3g}, at half of it {r.verdict} with "
        f"{h.amplitude:.2e} rad/s left at the rotor frequency"
    )
