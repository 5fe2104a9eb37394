"""The methods weighed against MPRC on the same plant: the calibrated feedforward table
(`anticogging`: `mprc calibrate`) and the comparison of every method on the same scenarios
(`compare`: `mprc compare`). The controllers themselves are in the C library and its pure-Python
reference implementation (`mprc.reference`); their loop analysis is `mprc.analysis.alternatives`."""
