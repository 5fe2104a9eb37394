/* The enums the controllers share: a resonator's loop, the angle a resonator, a repetitive controller
 * or an observer harmonic follows, a resonator's low-speed behaviour, and a current resonator's axes. */
#ifndef MPRC_ENUMS_H
#define MPRC_ENUMS_H

#ifdef __cplusplus
extern "C" {
#endif

/* The loop a resonator acts in (its input is that loop's error, its output adds to that PI's). */
typedef enum { MPRC_LOOP_CURRENT = 0, MPRC_LOOP_SPEED = 1 } mprc_loop;

/* The angle whose harmonic a controller follows, at order times its speed:
 *   electrical  order p |omega|      mechanical  order |omega|
 *   external    order |Omega|        (omega: measured gimbal speed, Omega: the rotor's, set_rotor_speed) */
typedef enum { MPRC_ANGLE_ELECTRICAL = 0, MPRC_ANGLE_MECHANICAL = 1, MPRC_ANGLE_EXTERNAL = 2 } mprc_angle;

/* What a resonator does at low gimbal speed (mprc/servo.h). */
typedef enum { MPRC_LOW_SPEED_NONE = 0, MPRC_LOW_SPEED_FADE = 1, MPRC_LOW_SPEED_HOLD = 2 } mprc_low_speed;

/* Axes of a current-loop resonator (bits of mprc_resonator_def.axes). */
#define MPRC_AXIS_D 1u
#define MPRC_AXIS_Q 2u

#ifdef __cplusplus
}
#endif

#endif
