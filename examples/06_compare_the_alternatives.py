# %% [markdown]
# # Is MPRC the right tool, or would a repetitive controller or a disturbance observer do?
# `mprc compare` runs each method on the same plant and scenarios (case 2 at 6000 and 10000 rpm,
# case 4, a slow reversal, a rotor step, a plant mismatch) and puts the suppression against PI, the
# verdict, the largest tracking error and the controller's state size in one table. Here the quick
# durations, for MPRC, the angle-domain repetitive controller and the extended state observer.

# %%
from mprc.alternatives.compare import compare_frame

table = compare_frame("corrected", methods=("pi", "mprc", "rc", "eso"), quick=True)  # a DataFrame, one row per method
print(table.filter(regex="method|dB|verdict|max_error").to_string())

# %% [markdown]
# With the quick durations the repetitive controller has not finished learning the 60 omega table
# (it takes about 1.5 s; `mprc compare` without `--quick` runs 4 s and it reaches about 38-40 dB, as
# MPRC does, which converges in 0.025 s). The observer alone takes little off: its bandwidth is held
# down by the speed loop's phase margin. `mprc compare --out DIR` writes the table with spectra and
# traces as HTML.
