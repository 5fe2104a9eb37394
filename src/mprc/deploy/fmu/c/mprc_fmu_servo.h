/* mprc_fmu_servo.h: retuning a running controller, for the FMUs that hold one (controller, closed loop).
 *
 * The controller's public API has no retune: mprc_servo_init clears the state. A tunable
 * parameter changed during the run is applied by checking the new parameters on a scratch
 * servo, then initializing the running one with them and preloading its PIs with the outputs it
 * gives now (iq_ref, u_d, u_q, clipped to the new limits), so that the PI outputs go on without a
 * bump; the resonators restart from a cleared state (as mprc_servo_enable starts them), which
 * takes their share of the output into the integrators, and converge again. in_use is the
 * parameters the running servo reads (mprc_servo_init keeps a pointer to them): p is copied there. */
#ifndef MPRC_FMU_SERVO_H
#define MPRC_FMU_SERVO_H

#include <math.h>
#include <string.h>

#include "mprc_fmu.h"
#include "mprc/servo.h"

static const char *mprc_fmu_status_text(mprc_status st)
{
    switch (st) {
    case MPRC_ERR_NULL: return "a NULL pointer";
    case MPRC_ERR_PERIOD: return "a sampling period";
    case MPRC_ERR_GAIN: return "a gain (negative or not finite)";
    case MPRC_ERR_LIMIT: return "a limit (not positive)";
    case MPRC_ERR_SCHEDULE: return "a phase schedule";
    case MPRC_ERR_PARAM: return "a parameter out of range (e.g. fade_high <= fade_low) or a preload beyond the limits";
    default: return "ok";
    }
}

static int mprc_fmu_servo_retune(mprc_fmu *f, mprc_servo *s, mprc_servo_params *in_use, const mprc_servo_params *p,
                                 const mprc_real u_V[2])
{
    mprc_servo scratch; /* on the stack: instances share nothing */
    mprc_real iq = s->iq_ref_A, ud = u_V[0], uq = u_V[1], mag;
    const bool current_on = s->current_on, speed_on = s->speed_on;
    const mprc_real rotor = s->rotor_speed_rad_s;
    mprc_status st;
    if (memcmp(in_use, p, sizeof *p) == 0) return 0;
    st = mprc_servo_init(&scratch, p);
    if (st != MPRC_OK) {
        mprc_fmu_error(f, "the new parameters were rejected, the old ones stay: %s (status %d)",
                       mprc_fmu_status_text(st), (int)st);
        return 1;
    }
    if (mprc_fabs(iq) > p->iq_max_A) iq = iq > 0 ? p->iq_max_A : -p->iq_max_A;
    mag = mprc_sqrt(ud * ud + uq * uq);
    if (p->v_max_V > MPRC_R(0.0) && mag > p->v_max_V) {
        ud *= p->v_max_V / mag;
        uq *= p->v_max_V / mag;
    }
    *in_use = *p;                     /* the servo reads its parameters in place */
    (void)mprc_servo_init(s, in_use); /* accepted above */
    (void)mprc_servo_preload(s, iq, ud, uq);
    mprc_servo_set_rotor_speed(s, rotor);
    mprc_servo_enable(s, current_on, speed_on);
    return 0;
}

#endif
