# %% [markdown]
# # Does the design hold when the plant is not the one it was designed for?
# A Monte Carlo study: the gimbal inertia and the torque constant known to within 10 % and 3 %, the
# rotor anywhere between 6000 and 10000 rpm, the controller designed on the nominal plant. 16 points
# here (the README's `mprc sweep --study robustness` runs 1000): is every run settled, and how much
# of the 60 omega and rotor ripple does MPRC remove against PI on the same plant?

# %%
import mprc

spec = {
    "base": {"preset": "corrected"},
    "scenario": {"controller": "mprc", "speed": 1.0, "duration_s": 1.0, "compensation_on_s": 0.25},
    "vary": {
        "gimbal.J_kgm2": {"uniform_pct": 10},
        "motor.K_T_Nm_per_A": {"normal_pct": 3},
        "scenario.rotor_rpm": {"range": [6000, 10000]},
    },
    "plan": {"method": "sobol", "n": 16, "seed": 1, "mismatch": True},
    "metrics": {"harmonics_rad_s": [60, "rotor"]},
}
result = mprc.sweep(spec, workers=1, progress=False)
table = result.to_pandas()  # one row per point: its values, its verdict, the metrics
print("verdicts:", table["verdict"].value_counts().to_dict())
print(
    table[["suppression_dB_60rad_s", "suppression_dB_rotor"]]
    .describe(percentiles=[0.05, 0.5])
    .round(1)
    .to_string()
)
