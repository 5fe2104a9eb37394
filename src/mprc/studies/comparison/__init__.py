"""Every compensation method on the same plant and scenarios (`compare`: `mprc compare`): the steady
windows and their spectra (`steady`) and the tables (`compare_table`). The controllers themselves are in
the C library and its pure-Python reference implementation (`mprc.reference`); the loop analysis of the
alternatives to MPRC is `mprc.analysis.alternatives`, the feedforward table's calibration
`mprc.analysis.feedforward_calibration`."""
