/* The C boundary a binding builds itself from, as tables read at run time (host libraries only: not
 * part of the embeddable mprc_control): every struct it mirrors field by field, every function it
 * calls with its prototype, and the named constants it relies on (channels, status codes, enums,
 * capacities and the parameter limits the controllers enforce).
 *
 * mprc.sim.binding reads them when it loads a library: it builds its ctypes mirrors from the field
 * rows (type, element count) and checks them against the rows' offsets and sizes, and it builds each
 * function's argument and result types from its prototype row. Each row's type is written once in
 * core/sim/src/layout.c and checked there by the compiler against the header's declaration: a row
 * whose type is not the header's has type_ok false, and the binding refuses the library naming it. */
#ifndef MPRC_LAYOUT_H
#define MPRC_LAYOUT_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* One field of a struct, or the struct itself (field NULL, offset 0, size = sizeof, count 0, type
 * "struct"), or an enum type (field NULL, size = sizeof, type "enum"). An array is one field whose
 * type is that of its elements, count their number and size that of the whole array; a nested
 * struct is one field whose type is the struct's name (its own fields are rows of its own). */
typedef struct {
    const char *struct_name;  /* e.g. "mprc_servo_params" */
    const char *field;        /* e.g. "ts_current_s"; NULL: the row of the struct (or enum) itself */
    const char *type;         /* the field's C type (an array's element type), e.g. "mprc_real" */
    size_t offset;            /* offsetof(struct, field) [bytes] */
    size_t size;              /* sizeof the field (or of the struct) [bytes] */
    size_t count;             /* elements of an array field; 0: not an array */
    bool type_ok;             /* the compiler found the field to be of this type */
} mprc_field_layout;

/* A named constant: group "channel" (name = the recorded channel's name, value = its index in
 * the output array), "status" (mprc_status), "fault" (MPRC_FAULT_* bits), "pi_form",
 * "speed_chain", "loop", "angle", "low_speed", "axis" (the enums of mprc/enums.h), "capacity"
 * (MPRC_*_MAX as this library was built, MPRC_N_CH), "limit" (the parameter limits the controllers
 * enforce: MPRC_RC_LEAD_MAX, ...) and "window" (MPRC_WIN_*). */
typedef struct {
    const char *group;
    const char *name;         /* the C name (MPRC_ERR_GAIN), for channels the recorded name (t_s) */
    long value;
} mprc_constant;

/* One function a binding calls: its source name, its link name (the precision's MPRC_SYMBOL name
 * for the controllers, mprc_servo_init_f64), and its result and argument types as C writes them
 * ("mprc_status", "mprc_servo *, const mprc_servo_params *"). */
typedef struct {
    const char *name;
    const char *symbol;
    const char *result;
    const char *arguments;    /* comma-separated, without names; "void": none */
    bool type_ok;             /* the compiler found the function to have this prototype */
} mprc_prototype;

/* Rows of the struct table, and row i (NULL when i >= mprc_layout_count()). */
size_t mprc_layout_count(void);
const mprc_field_layout *mprc_layout(size_t i);

/* Rows of the constant table, and row i (NULL when i >= mprc_constant_count()). */
size_t mprc_constant_count(void);
const mprc_constant *mprc_constant_at(size_t i);

/* Rows of the prototype table, and row i (NULL when i >= mprc_prototype_count()). */
size_t mprc_prototype_count(void);
const mprc_prototype *mprc_prototype_at(size_t i);

#ifdef __cplusplus
}
#endif

#endif
