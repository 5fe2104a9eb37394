/* model_closed_loop.c: the closed-loop FMU, the whole `mprc simulate` loop (core/sim/src/sim.c: plant,
 * sensors, inverter and the exported controller), one current period per kernel call with the
 * speed reference and the rotor speed held over the communication step. */
#include <math.h>
#include <stdlib.h>

#include "mprc_fmu.h"
#include "mprc_fmu_servo.h"
#include "mprc/sim.h"

typedef struct {
    mprc_sim sim; /* its controller reads its parameters in sim.cfg.servo */
} closed_loop;

static void config_of(const mprc_fmu *f, mprc_sim_config *c)
{
    c->plant = MPRC_FMU_PLANT_PARAMS;
    c->servo = MPRC_FMU_SERVO_PARAMS;
    MPRC_FMU_SIM_SETTINGS(c);
    c->current_compensation_on_s = f->v[MPRC_VR_CURRENT_COMPENSATION_ON_S];
    c->speed_compensation_on_s = f->v[MPRC_VR_SPEED_COMPENSATION_ON_S];
    mprc_fmu_apply(c, f->v);
}

int mprc_model_init(mprc_fmu *f)
{
    closed_loop *m = (closed_loop *)f->model;
    mprc_sim_config c;
    mprc_plant_state x0 = {0};
    mprc_status st;
    if (!m) m = (closed_loop *)calloc(1, sizeof *m);
    if (!m) return 1;
    f->model = m;
    config_of(f, &c);
    x0.i_q_A = f->v[MPRC_VR_INITIAL_I_Q_A];
    x0.omega_rad_s = f->v[MPRC_VR_INITIAL_OMEGA_RAD_S];
    st = mprc_sim_init(&m->sim, &c, &x0, f->v[MPRC_VR_INITIAL_I_Q_A], f->v[MPRC_VR_INITIAL_U_D_V],
                       f->v[MPRC_VR_INITIAL_U_Q_V]);
    if (st != MPRC_OK) {
        mprc_fmu_error(f, "the controller rejected its parameters or its initial state: %s (status %d)",
                       mprc_fmu_status_text(st), (int)st);
        return 1;
    }
    return 0;
}

int mprc_model_retune(mprc_fmu *f)
{
    closed_loop *m = (closed_loop *)f->model;
    mprc_sim_config c;
    mprc_real u[2];
    config_of(f, &c);
    u[0] = (mprc_real)m->sim.u_cmd[0][0];
    u[1] = (mprc_real)m->sim.u_cmd[0][1];
    if (mprc_fmu_servo_retune(f, &m->sim.servo, &m->sim.cfg.servo, &c.servo, u) != 0) return 1;
    m->sim.cfg = c; /* plant, sensors: read at every tick */
    return 0;
}

int mprc_model_tick(mprc_fmu *f, long k, int speed_task, int current_task)
{
    closed_loop *m = (closed_loop *)f->model;
    const double ref = f->v[MPRC_VR_OMEGA_REF_RAD_S];
    const double rotor[2] = {f->v[MPRC_VR_ROTOR_SPEED_RAD_S], f->v[MPRC_VR_ROTOR_SPEED_RAD_S]};
    (void)speed_task; /* the kernel runs the speed task on its own schedule */
    if (!current_task) return 0;
    if (mprc_sim_run(&m->sim, 1, &ref, rotor, NULL, 0, 1) != 1) {
        mprc_fmu_error(f, "the plant state stopped being finite in the period from t = %.9g s",
                       (double)k * MPRC_FMU_TS_S);
        return 1;
    }
    if (mprc_sim_fault(&m->sim) != 0u) {
        mprc_fmu_error(f, "the controller got a non-finite input at t = %.9g s (fault bits %u)",
                       (double)k * MPRC_FMU_TS_S, (unsigned)mprc_sim_fault(&m->sim));
        return 1;
    }
    return 0;
}

void mprc_model_outputs(mprc_fmu *f)
{
    const closed_loop *m = (const closed_loop *)f->model;
    const mprc_sim *s;
    mprc_plant_torques tq;
    if (!m) return;
    s = &m->sim;
    MPRC_FMU_STATE_OUTPUTS(s->x, f->v);
    tq = mprc_plant_torques_at(&s->cfg.plant, &s->x, f->v[MPRC_VR_ROTOR_SPEED_RAD_S]);
    f->v[MPRC_VR_T_E_NM] = tq.T_e_Nm;
    f->v[MPRC_VR_T_D_NM] = tq.T_d_Nm;
    f->v[MPRC_VR_U_D_V] = s->u_cmd[s->cfg.inverter_delay][0];
    f->v[MPRC_VR_U_Q_V] = s->u_cmd[s->cfg.inverter_delay][1];
    f->v[MPRC_VR_I_Q_REF_A] = s->iq_ref_A;
    f->v[MPRC_VR_OMEGA_MEAS_RAD_S] = s->omega_meas_rad_s;
}

void mprc_model_free(mprc_fmu *f)
{
    free(f->model);
    f->model = NULL;
}
