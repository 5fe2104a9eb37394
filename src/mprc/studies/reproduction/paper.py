"""The numbers the paper reports (Cui et al., Energies 2018, 11, 32, section 4), with where each is.

Amplitudes are in rad/s. The text of section 4.2 (simulation) gives peak-to-peak values and
ranges; Tables 3 and 4 (experiment) give harmonic amplitudes. Frequencies in the tables are
the rounded 60 omega, 6000 rpm (628.3 rad/s) and 10000 rpm (1047.2 rad/s).
"""

from __future__ import annotations

__all__ = ["SIMULATION", "EXPERIMENT", "TABLE3", "TABLE4", "CONTRADICTIONS"]

#: Section 4.2, simulation: peak-to-peak speed ripple [rad/s] by source and the quoted ranges.
SIMULATION = {
    "case1_id_pp_A": 0.01,  # 4.2.1: id ripple at 60 rad/s, p-p, current PI
    "case1_speed_pp": {"PI": 0.014, "MPRC+PI": 0.012},  # 4.2.1: speed p-p, current PI / current MPRC
    "pp_60_at_1": 0.014,  # 4.2.2: 60th harmonic p-p at omega = 1 rad/s
    "pp_60_at_0.01": 0.0002,  # 4.2.2: at omega = 0.01 rad/s
    "pp_rotor": {10000: 0.018, 6000: 0.01},  # 4.2.2: gyro-torque harmonic p-p, either gimbal speed
    "case2_range": {10000: (0.984, 1.016), 6000: (0.988, 1.012)},  # Figure 10, PI
    "case3_range": {10000: (0.0089, 0.0191), 6000: (0.0049, 0.0051)},  # Figure 11, PI
}

#: Section 4.3, experiment.
EXPERIMENT = {
    "case1_id_pp_A": 0.02,
    "case1_speed_range": (0.986, 1.012),
    "case2_range": {10000: (0.974, 1.025), 6000: (0.985, 1.016)},  # Figure 14, PI
    "case2_mprc_error": 0.004,  # "within +-0.004 rad/s" under MPRC+PI
    "case3_amplitude": {6000: 0.005, 10000: 0.0095},  # Figure 15, PI
    "case3_mprc_error": 0.003,
    "case4_max_error": {"PI": 0.036, "MPRC+PI": 0.007},  # Figure 16
}

#: Table 3 (case 2, omega = 1 rad/s): (method, rotor rpm, {frequency rad/s: amplitude rad/s}).
TABLE3 = (
    ("PI", 6000, {60.0: 0.013, 628.0: 0.005}),
    ("MPRC+PI", 6000, {60.0: 0.002, 628.0: 0.0012}),
    ("PI", 10000, {60.0: 0.013, 1047.0: 0.0095}),
    ("MPRC+PI", 10000, {60.0: 0.002, 1047.0: 0.002}),
)

#: Table 4 (case 3, omega = 0.01 rad/s).
TABLE4 = (
    ("PI", 6000, {0.6: 0.0001, 628.0: 0.005}),
    ("MPRC+PI", 6000, {0.6: 0.0001, 628.0: 0.0013}),
    ("PI", 10000, {0.6: 0.0001, 1047.0: 0.0095}),
    ("MPRC+PI", 10000, {0.6: 0.0001, 1047.0: 0.002}),
)

#: Where the paper's own numbers do not agree with each other (checked by the report).
CONTRADICTIONS = (
    "Case 1 (4.2.1): an id ripple of 0.01 A p-p at 60 rad/s cannot come from a flux harmonic of "
    "plausible size: the current PI rejects a 60 rad/s voltage so well that it would take volts, "
    "more than the whole back-EMF at 1 rad/s (0.73 V). mprc's flux harmonics (1% and 0.5% of psi_f) "
    "give a far smaller id ripple; the report shows both.",
    "Case 3 (4.2.2): at omega = 0.01 rad/s the text quotes 0.0089-0.0191 rad/s at 10000 rpm and "
    "0.0049-0.0051 rad/s at 6000 rpm, yet says the gyro-torque harmonic (p-p 0.018 and 0.01) does "
    "not change with the gimbal speed. 0.01 +- 0.0091 would be 0.0009-0.0191 and 0.01 +- 0.0051 "
    "would be 0.0049-0.0151: both quotes look like typos of these.",
    "The gyro torque of eq. (4) scales with Omega^2; through the 1 kHz speed loop the PI ripple at "
    "6000 and 10000 rpm (0.005 and 0.009 rad/s in simulation, 0.005 and 0.0095 in experiment) "
    "needs different J_r A_r at the two speeds (the calibration reports both). In the continuous "
    "model of the paper they nearly agree.",
)
