/* model_plant.c: the plant FMU, the dq PMSM with its disturbances (core/sim/src/plant.c) over whole
 * current periods, the voltages and the rotor speed held over each; RK4 with the configuration's
 * substeps, as the simulation kernel integrates it. No inverter delay: a master that exchanges
 * values once per current period (a Jacobi step) puts one period between a controller's command
 * and its use, which is the configuration's inverter.delay_periods = 1. */
#include <math.h>
#include <stdlib.h>

#include "mprc_fmu.h"
#include "mprc/plant.h"

typedef struct {
    mprc_plant_params p;
    mprc_plant_state x;
} plant;

int mprc_model_init(mprc_fmu *f)
{
    plant *m = (plant *)f->model;
    if (!m) m = (plant *)calloc(1, sizeof *m);
    if (!m) return 1;
    f->model = m;
    m->p = MPRC_FMU_PLANT_PARAMS;
    mprc_fmu_apply(&m->p, f->v);
    MPRC_FMU_INITIAL_STATE(m->x, f->v);
    return 0;
}

int mprc_model_retune(mprc_fmu *f)
{
    plant *m = (plant *)f->model;
    m->p = MPRC_FMU_PLANT_PARAMS;
    mprc_fmu_apply(&m->p, f->v); /* read at every step: a change takes effect at once */
    return 0;
}

int mprc_model_tick(mprc_fmu *f, long k, int speed_task, int current_task)
{
    plant *m = (plant *)f->model;
    const double w = f->v[MPRC_VR_ROTOR_SPEED_RAD_S];
    (void)speed_task;
    if (!current_task) return 0;
    mprc_plant_step(&m->p, &m->x, f->v[MPRC_VR_U_D_V], f->v[MPRC_VR_U_Q_V], w, w, MPRC_FMU_TS_S,
                    MPRC_FMU_RK4_SUBSTEPS);
    if (!isfinite(m->x.omega_rad_s) || !isfinite(m->x.i_d_A) || !isfinite(m->x.i_q_A)) {
        mprc_fmu_error(f, "the plant state stopped being finite in the period from t = %.9g s",
                       (double)k * MPRC_FMU_TS_S);
        return 1;
    }
    return 0;
}

void mprc_model_outputs(mprc_fmu *f)
{
    const plant *m = (const plant *)f->model;
    mprc_plant_torques tq;
    if (!m) return;
    MPRC_FMU_STATE_OUTPUTS(m->x, f->v);
    tq = mprc_plant_torques_at(&m->p, &m->x, f->v[MPRC_VR_ROTOR_SPEED_RAD_S]);
    f->v[MPRC_VR_T_E_NM] = tq.T_e_Nm;
    f->v[MPRC_VR_T_D_NM] = tq.T_d_Nm;
}

void mprc_model_free(mprc_fmu *f)
{
    free(f->model);
    f->model = NULL;
}
