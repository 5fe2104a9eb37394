# %% [markdown]
# # How much ripple does MPRC take out at 10000 rpm?
# Case 2 of the paper: the gimbal at 1 rad/s, the high-speed rotor at 10000 rpm, the resonators
# switched on at 0.25 s. Run it with PI alone and with MPRC+PI, compare the speed ripple at
# 60 omega (cogging) and at the rotor frequency (unbalance), and look at it.
# (A jupytext "percent" script: open it as a notebook, or run it with python.)

# %%
import numpy as np

import mprc
from mprc import RPM, Profile, Scenario

cfg = mprc.preset("corrected")
rotor = 10000 * RPM
runs = {
    "PI": mprc.simulate(cfg, Scenario(duration_s=2.0, rotor_speed=Profile.constant(rotor))),
    "MPRC+PI": mprc.simulate(
        cfg,
        Scenario(
            duration_s=2.0,
            rotor_speed=Profile.constant(rotor),
            speed_compensation_on_s=0.25,
            current_compensation_on_s=0.25,
        ),
    ),
}
runs["MPRC+PI"]  # a one-line summary with the verdict

# %%
freqs = [60.0, 120.0, 180.0, 240.0, rotor]  # fitted jointly, as `mprc simulate` does
amplitude = {
    name: {h.frequency_rad_s: h.amplitude for h in r.harmonics("omega_rad_s", freqs)}
    for name, r in runs.items()
}
for w in (60.0, rotor):
    pi, mp = amplitude["PI"][w], amplitude["MPRC+PI"][w]
    print(f"{w:7.1f} rad/s: PI {pi:.2e} rad/s, MPRC+PI {mp:.2e} rad/s, {20 * np.log10(mp / pi):+.1f} dB")

# %%
frame = runs["MPRC+PI"].to_pandas()  # time-indexed, the units in frame.attrs["units"]
frame[["omega_rad_s", "i_q_A"]].describe()

# %%
runs["MPRC+PI"].plot("ripple.png", title="Case 2, MPRC+PI from 0.25 s")
