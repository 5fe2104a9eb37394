"""The C core's capacities, the PI forms and the speed chains, declared here for the schema that bounds and offers
them; `mprc.sim.binding` checks each against the C library's constant table when it loads.

The bank's enums and its capacity (``RES_MAX``) are declared with the bank, `mprc.config.bank`.
"""

__all__ = ["SCHEDULE_MAX", "COGGING_MAX", "FLUX_MAX", "LOAD_MAX", "ROTOR_TORQUE_MAX", "RC_MAX", "RC_BINS_MAX",
           "FF_BINS_MAX", "ESO_HARMONICS_MAX", "PI_FORMS", "SPEED_CHAINS"]

#: points of a resonator's phase schedule table (MPRC_SCHEDULE_MAX in core/control/include/mprc/resonator.h)
SCHEDULE_MAX = 48
#: row capacities of the plant's disturbance lists (MPRC_*_MAX in core/sim/include/mprc/plant.h)
COGGING_MAX = 8
FLUX_MAX = 8
LOAD_MAX = 4
ROTOR_TORQUE_MAX = 4
#: the repetitive controllers' capacities (MPRC_RC_MAX, MPRC_RC_BINS_MAX in core/control/include/mprc/rc.h):
#: tables per servo, bins per table (``rc.bins``, ``rc.rotor_bins``)
RC_MAX = 2
RC_BINS_MAX = 512
#: the feedforward table's capacity (MPRC_FF_BINS_MAX in core/control/include/mprc/servo.h): entries of
#: ``ff.table_A``
FF_BINS_MAX = 256
#: harmonics of the extended state observer's disturbance model (MPRC_ESO_HARMONICS_MAX in
#: core/control/include/mprc/eso.h)
ESO_HARMONICS_MAX = 4
#: the forms of a PI ``C(s) = Kp + Ki/s`` (``current.form``, ``speed.form``) in the order of the
#: C enum mprc_pi_form (core/control/include/mprc/pi.h)
PI_FORMS = ("backward", "forward", "tustin")
#: the speed measurement chains (``sensors.speed_chain``) in the order of the C enum mprc_speed_chain
#: (core/sim/include/mprc/sim.h)
SPEED_CHAINS = ("sample", "position_difference", "tracking_observer")
