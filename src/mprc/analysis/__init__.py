"""Design and stability analysis of the PI baseline loops, the phase-shift resonators and the
alternatives, one module per job (each name is imported from its module):

- `continuous` (the paper's continuous loop models) and `discrete` (the multirate loop lifted to the
  1 kHz speed period, `DiscreteLoop`), `lifted` (its sample-exact building blocks), `pi_forms`;
- the schedule design: `resonators` (each row's loop, gain field and frequency range), `phases`,
  `resonator_loop`, `loop_cache`, `schedule_tables`, `auto_schedule` (`auto_schedules`),
  `piecewise_schedule`, `gain_limits`;
- `envelope` (the stability scan over the speed envelope), `saturation` (the voltage and current
  the design needs against the drive's limits), `prediction` (harmonic amplitudes and time
  constants), `alternatives` (the repetitive controller's and the observer's loops),
  `feedforward_calibration` (the feedforward table fitted to a calibration move, `mprc calibrate`);
- `design` (the design report, `mprc.design(cfg)`) and `design_figures`;
- `spectrum_peaks` (amplitude and order spectra, their significant lines) and `attribution` (each
  line's likely cause from the configuration's rows and the angle orders).
"""
