/* mprc_real: the controller's scalar type, double unless MPRC_USE_FLOAT is defined.
 *
 * The controllers (PI, resonators, the servo cascade) compute in mprc_real so that one
 * source builds for a floating-point DSP in float and for the simulator in double.
 * The plant model always integrates in double: it stands for the physics, not for code
 * that is deployed, and its rotor angles grow to thousands of radians in a long run. */
#ifndef MPRC_REAL_H
#define MPRC_REAL_H

#include <math.h>

#ifdef MPRC_USE_FLOAT
typedef float mprc_real;
#define MPRC_R(x) x##f
#define mprc_sin sinf
#define mprc_cos cosf
#define mprc_fabs fabsf
#define mprc_sqrt sqrtf
#define mprc_expm1 expm1f
#else
typedef double mprc_real;
#define MPRC_R(x) x
#define mprc_sin sin
#define mprc_cos cos
#define mprc_fabs fabs
#define mprc_sqrt sqrt
#define mprc_expm1 expm1
#endif

/* Status codes returned by every init function. */
typedef enum {
    MPRC_OK = 0,
    MPRC_ERR_NULL = 1,        /* a pointer argument is NULL */
    MPRC_ERR_PERIOD = 2,      /* a sampling period is not finite and positive */
    MPRC_ERR_GAIN = 3,        /* a gain is negative or not finite */
    MPRC_ERR_LIMIT = 4,       /* a limit is not positive */
    MPRC_ERR_SCHEDULE = 5,    /* a phase schedule is empty, too long, unsorted or not finite */
    MPRC_ERR_PARAM = 6        /* another parameter is out of range (the doc of the field says which) */
} mprc_status;

#endif
