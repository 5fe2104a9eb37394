"""The C core's capacities and the parameter limits its controllers enforce, as the installed library
was built with them (read from its constant table, core/sim/include/mprc/layout.h), for the schema
that bounds and offers them; the PI forms and the speed chains. `mprc.sim.binding` checks that both
precisions' libraries agree with them when it loads each.

The bank's enums and its capacity (``RES_MAX``) are declared with the bank, `mprc.config.bank`.
"""

from mprc.core_tables import tables

__all__ = [
    "COGGING_MAX",
    "FLUX_MAX",
    "LOAD_MAX",
    "ROTOR_TORQUE_MAX",
    "RC_MAX",
    "RC_BINS_MAX",
    "FF_BINS_MAX",
    "ESO_HARMONICS_MAX",
    "SCHEDULE_MAX",
    "RC_BINS_MIN",
    "RC_GAIN_MAX",
    "RC_LEAD_MAX",
    "RC_ORDER_MAX",
    "FF_BINS_MIN",
    "FF_ORDER_MAX",
    "ESO_ORDER_MAX",
    "PI_FORMS",
    "SPEED_CHAINS",
    "CAPACITIES",
    "LIMITS",
]

#: MPRC_*_MAX (the headers' capacities, a build may set its own) by C name
CAPACITIES = {
    name: value for name, value in tables("double").constants["capacity"].items() if name != "MPRC_N_CH"
}
#: the limits of parameters the controllers refuse beyond (MPRC_RC_LEAD_MAX, ...) by C name
LIMITS = dict(tables("double").constants["limit"])

#: row capacities of the plant's disturbance lists (MPRC_*_MAX in core/sim/include/mprc/plant.h)
COGGING_MAX = CAPACITIES["MPRC_COGGING_MAX"]
FLUX_MAX = CAPACITIES["MPRC_FLUX_MAX"]
LOAD_MAX = CAPACITIES["MPRC_LOAD_MAX"]
ROTOR_TORQUE_MAX = CAPACITIES["MPRC_ROTOR_TORQUE_MAX"]
#: the repetitive controllers' capacities (mprc/rc.h): tables per servo, bins per table (``rc.bins``,
#: ``rc.rotor_bins``), and their limits: the fewest bins, the largest learning gain k_r [-], the largest
#: phase lead |m| [speed samples] and the most periods per turn of a table's angle
RC_MAX = CAPACITIES["MPRC_RC_MAX"]
RC_BINS_MAX = CAPACITIES["MPRC_RC_BINS_MAX"]
RC_BINS_MIN = LIMITS["MPRC_RC_BINS_MIN"]
RC_GAIN_MAX = LIMITS["MPRC_RC_GAIN_MAX"]
RC_LEAD_MAX = LIMITS["MPRC_RC_LEAD_MAX"]
RC_ORDER_MAX = LIMITS["MPRC_RC_ORDER_MAX"]
#: the feedforward table's capacity (mprc/ff.h): entries of ``ff.table_A``, the fewest, and the most
#: periods per mechanical turn
FF_BINS_MAX = CAPACITIES["MPRC_FF_BINS_MAX"]
FF_BINS_MIN = LIMITS["MPRC_FF_BINS_MIN"]
FF_ORDER_MAX = LIMITS["MPRC_FF_ORDER_MAX"]
#: harmonics of the extended state observer's disturbance model, and the largest order of one (mprc/eso.h)
ESO_HARMONICS_MAX = CAPACITIES["MPRC_ESO_HARMONICS_MAX"]
ESO_ORDER_MAX = LIMITS["MPRC_ESO_ORDER_MAX"]
#: points of a resonator's phase schedule (mprc/resonator.h)
SCHEDULE_MAX = CAPACITIES["MPRC_SCHEDULE_MAX"]
#: the forms of a PI ``C(s) = Kp + Ki/s`` (``current.form``, ``speed.form``) in the order of the
#: C enum mprc_pi_form (core/control/include/mprc/pi.h)
PI_FORMS = ("backward", "forward", "tustin")
#: the speed measurement chains (``sensors.speed_chain``) in the order of the C enum mprc_speed_chain
#: (core/sim/include/mprc/sim.h)
SPEED_CHAINS = ("sample", "position_difference", "tracking_observer")
