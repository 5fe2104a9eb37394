/* model_controller.c: the controller FMU, the exported design (mprc_design.h) run as the drive's
 * two tasks, as main.c of `mprc export-c` does: at each current period the resonators are
 * switched on when their time has come, a delayed iq_ref comes into use, the speed task runs
 * (every MPRC_FMU_SPEED_DIVIDER-th period, or when the speed clock ticks) and then the current task.
 * The same sequence as the simulation kernel (core/sim/src/sim.c), without its plant and sensors. */
#include <math.h>
#include <stdlib.h>

#include "mprc_fmu.h"
#include "mprc_fmu_servo.h"

typedef struct {
    mprc_servo_params par;  /* the parameters in use */
    mprc_servo servo;
    mprc_real u_V[2];       /* the last voltage command */
    double iq_ref_A;        /* iq_ref in use */
    double iq_ref_pending_A;
    int pending_ticks;
} controller;

static void params_of(const mprc_fmu *f, mprc_servo_params *p)
{
    *p = MPRC_FMU_SERVO_PARAMS; /* the exported design */
    mprc_fmu_apply(p, f->v);  /* and the tunable parameters */
}

int mprc_model_init(mprc_fmu *f)
{
    controller *c = (controller *)f->model;
    mprc_status st;
    if (!c) c = (controller *)calloc(1, sizeof *c);
    if (!c) return 1;
    f->model = c;
    params_of(f, &c->par);
    st = mprc_servo_init(&c->servo, &c->par);
    if (st == MPRC_OK)
        st = mprc_servo_preload(&c->servo, (mprc_real)f->v[MPRC_VR_INITIAL_I_Q_A], (mprc_real)f->v[MPRC_VR_INITIAL_U_D_V],
                                (mprc_real)f->v[MPRC_VR_INITIAL_U_Q_V]);
    if (st != MPRC_OK) {
        mprc_fmu_error(f, "the controller rejected its parameters or its initial state: %s (status %d)",
                       mprc_fmu_status_text(st), (int)st);
        return 1;
    }
    c->u_V[0] = (mprc_real)f->v[MPRC_VR_INITIAL_U_D_V];
    c->u_V[1] = (mprc_real)f->v[MPRC_VR_INITIAL_U_Q_V];
    c->iq_ref_A = c->iq_ref_pending_A = f->v[MPRC_VR_INITIAL_I_Q_A];
    c->pending_ticks = 0;
    return 0;
}

int mprc_model_retune(mprc_fmu *f)
{
    controller *c = (controller *)f->model;
    mprc_servo_params p;
    params_of(f, &p);
    return mprc_fmu_servo_retune(f, &c->servo, &c->par, &p, c->u_V);
}

int mprc_model_tick(mprc_fmu *f, long k, int speed_task, int current_task)
{
    controller *c = (controller *)f->model;
    const double t = (double)k * MPRC_FMU_TS_S;
    mprc_servo_enable(&c->servo, t >= f->v[MPRC_VR_CURRENT_COMPENSATION_ON_S],
                      t >= f->v[MPRC_VR_SPEED_COMPENSATION_ON_S]);
    /* 1. a delayed iq_ref comes into use */
    if (current_task && c->pending_ticks > 0 && --c->pending_ticks == 0) c->iq_ref_A = c->iq_ref_pending_A;
    /* 2. speed task */
    if (speed_task) {
        double iq_new;
        mprc_servo_set_rotor_speed(&c->servo, (mprc_real)f->v[MPRC_VR_ROTOR_SPEED_RAD_S]);
        iq_new = (double)mprc_servo_speed_step(&c->servo, (mprc_real)f->v[MPRC_VR_OMEGA_REF_RAD_S],
                                               (mprc_real)f->v[MPRC_VR_OMEGA_MEAS_RAD_S]);
        if (MPRC_FMU_SPEED_DELAY_TICKS == 0) {
            c->iq_ref_A = iq_new;
        } else {
            c->iq_ref_pending_A = iq_new;
            c->pending_ticks = MPRC_FMU_SPEED_DELAY_TICKS;
        }
    }
    /* 3. current task */
    if (current_task)
        mprc_servo_current_step(&c->servo, (mprc_real)c->iq_ref_A, (mprc_real)f->v[MPRC_VR_I_D_MEAS_A],
                                (mprc_real)f->v[MPRC_VR_I_Q_MEAS_A], c->u_V);
    if (mprc_servo_fault(&c->servo) != 0u) {
        mprc_fmu_error(f, "the controller got a non-finite input at t = %.9g s (fault bits %u)", t,
                       (unsigned)mprc_servo_fault(&c->servo));
        return 1;
    }
    return 0;
}

void mprc_model_outputs(mprc_fmu *f)
{
    const controller *c = (const controller *)f->model;
    if (!c) return;
    f->v[MPRC_VR_U_D_V] = (double)c->u_V[0];
    f->v[MPRC_VR_U_Q_V] = (double)c->u_V[1];
    f->v[MPRC_VR_I_Q_REF_A] = c->iq_ref_A;
}

void mprc_model_free(mprc_fmu *f)
{
    free(f->model);
    f->model = NULL;
}
