/* mprc_real: the controller's scalar type, double unless MPRC_USE_FLOAT is defined.
 *
 * The controllers (PI, resonators, the servo cascade) compute in mprc_real so that one
 * source builds for a floating-point DSP in float and for the simulator in double.
 * The plant model always integrates in double: it stands for the physics, not for code
 * that is deployed, and its rotor angles grow to thousands of radians in a long run. */
#ifndef MPRC_REAL_H
#define MPRC_REAL_H

#include <math.h>

/* MPRC_SYMBOL(name): the link name of a controller function, name_f32 in a float build and
 * name_f64 in a double one. pi.h, resonator.h and servo.h map each function's name through it,
 * so code compiled for one precision (an exported design's main.c, a test bench) does not link
 * against a library built for the other: the mismatch is an undefined reference to, e.g.,
 * mprc_servo_init_f32 at link time, not a servo reading doubles as floats at run time. Sources
 * keep writing mprc_servo_init(...). */
#ifdef MPRC_USE_FLOAT
typedef float mprc_real;
#define MPRC_SYMBOL(name) name##_f32
#define MPRC_R(x) x##f
#define mprc_fabs fabsf
#define mprc_sqrt sqrtf
#define mprc_floor floorf
#else
typedef double mprc_real;
#define MPRC_SYMBOL(name) name##_f64
#define MPRC_R(x) x
#define mprc_fabs fabs
#define mprc_sqrt sqrt
#define mprc_floor floor
#endif

#ifdef __cplusplus
extern "C" {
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

#ifdef __cplusplus
}
#endif

#endif
