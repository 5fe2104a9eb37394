/* The layout of every struct a binding mirrors, and the named constants it relies on, as tables
 * read at run time (host libraries only: not part of the embeddable mprc_control).
 *
 * mprc.sim.binding reads them when it loads a library and checks each of its ctypes mirrors field by
 * field (offset and size), so a struct edited in C and not in Python (or the reverse) fails at
 * load with the struct and field named, not as a servo reading the wrong bytes. */
#ifndef MPRC_LAYOUT_H
#define MPRC_LAYOUT_H

#include <stddef.h>

/* One field of a struct, or the struct itself (field NULL, offset 0, size = sizeof). Arrays are
 * one field whose size is that of the whole array; nested structs are one field too (their own
 * fields are rows of their own struct). */
typedef struct {
    const char *struct_name;  /* e.g. "mprc_servo_params" */
    const char *field;        /* e.g. "ts_current_s"; NULL: the row of the struct's sizeof */
    size_t offset;            /* offsetof(struct, field) [bytes] */
    size_t size;              /* sizeof the field (or of the struct) [bytes] */
} mprc_field_layout;

/* A named constant: group "channel" (name = the recorded channel's name, value = its index in
 * the output array), "status" (mprc_status), "fault" (MPRC_FAULT_* bits), "pi_form",
 * "speed_chain", "loop", "angle", "low_speed", "axis" (the resonator bank's enums, servo.h) and "capacity" (MPRC_*_MAX, MPRC_N_*). */
typedef struct {
    const char *group;
    const char *name;         /* the C name (MPRC_ERR_GAIN), for channels the recorded name (t_s) */
    long value;
} mprc_constant;

/* Rows of the struct table, and row i (NULL when i >= mprc_layout_count()). */
size_t mprc_layout_count(void);
const mprc_field_layout *mprc_layout(size_t i);

/* Rows of the constant table, and row i (NULL when i >= mprc_constant_count()). */
size_t mprc_constant_count(void);
const mprc_constant *mprc_constant_at(size_t i);

#endif
