# %% [markdown]
# # Is MPRC the right tool, or would a repetitive controller or a disturbance observer do?
# `mprc compare` runs each method on the same plant and scenarios (case 2 at 6000 and 10000 rpm,
# case 4, a slow reversal, a rotor step, a plant mismatch) and puts the suppression against PI, the
# verdict, the largest tracking error and the controller's state size in one table. Here the quick
# durations, for MPRC, the angle-domain repetitive controller and the extended state observer.

# %%
from mprc.studies.comparison.compare import compare_frame

# a DataFrame, one row per method (cost=True, the default, also counts each controller's instructions per
# 20 kHz tick under callgrind, and the robustness column runs 16 points of `mprc sweep --study robustness`
# per method with quick=True: both left out here, robustness_points=0)
table = compare_frame(
    "corrected", methods=("pi", "mprc", "rc", "eso"), quick=True, cost=False, robustness_points=0
)
print(table.filter(regex="method|dB|verdict|max_error").to_string())

# %% [markdown]
# Each method is measured over its own steady window, from its run: the repetitive controller learns
# its 60 omega table for about 2.5 s, so its quick runs (1.5 s) are run again longer until a window
# settles, and it reaches about 40-42 dB, as MPRC does, whose window starts at 0.5 s.
# The observer loop (ADRC at w_c = 500 rad/s, w_o = 2500 rad/s, 33 degrees of phase margin) takes
# about as much off 60 omega as the paper's PI and a few dB off the rotor frequency: at 30 degrees
# its bandwidth is the PI's. `mprc compare --out DIR` writes the table
# with spectra and traces as HTML.
