/*
 * instance.h: what the FMI 2.0 and FMI 3.0 wrappers share. An Instance holds
 * one model instance with its mode, its logger and its dirty flag; every
 * check, value access, step and FMU-state copy is done here once, and the
 * wrappers only translate the two standards' calling conventions onto it.
 *
 * No global state: several instances of one FMU run side by side.
 */
#ifndef FMU_SDK_INSTANCE_H
#define FMU_SDK_INSTANCE_H

#include "model.h"

typedef enum {
    MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_EVENT,
    MODE_CONTINUOUS_TIME, MODE_TERMINATED, MODE_ERROR
} Mode;

#define MODE_BIT(x) (1u << (x))
#define ANY_MODE (MODE_BIT(MODE_INSTANTIATED) | MODE_BIT(MODE_INITIALIZATION) | \
                  MODE_BIT(MODE_STEP) | MODE_BIT(MODE_EVENT) |                 \
                  MODE_BIT(MODE_CONTINUOUS_TIME) | MODE_BIT(MODE_TERMINATED))
#define RUNNING_MODES (MODE_BIT(MODE_INITIALIZATION) | MODE_BIT(MODE_STEP) | \
                       MODE_BIT(MODE_EVENT) | MODE_BIT(MODE_CONTINUOUS_TIME))
#define SETTABLE_MODES (MODE_BIT(MODE_INSTANTIATED) | RUNNING_MODES)

/* The importer's logger, already reduced to one formatted message. */
typedef void (*InstanceLogger)(const void *env, const char *instance_name, int status,
                               const char *category, const char *message);

typedef struct Instance {
    ModelInstance m;
    char *name;
    InstanceLogger logger;
    const void *env;
    bool logging_on;
    bool co_simulation;
    Mode mode;
    bool dirty; /* inputs or states changed since the last model_calculate_values */
    bool ended; /* the model asked to end the simulation (model_end_simulation) */
    double end_time;
} Instance;

/* NULL (after logging why) for a wrong token or an interface the model lacks. */
Instance *instance_new(const char *name, const char *token, bool co_simulation,
                       bool logging_on, InstanceLogger logger, const void *env);
void instance_free(Instance *c);

/* MODEL_OK, or MODEL_ERROR after logging that `function` is not allowed now. */
ModelStatus instance_require(Instance *c, const char *function, unsigned allowed_modes);
/* MODEL_ERROR after logging that `argument` of `function` is NULL. */
ModelStatus instance_null_argument(Instance *c, const char *function, const char *argument);

ModelStatus instance_setup(Instance *c, double start_time);
ModelStatus instance_enter_initialization(Instance *c);
ModelStatus instance_exit_initialization(Instance *c);
ModelStatus instance_terminate(Instance *c);
ModelStatus instance_reset(Instance *c);

ModelStatus instance_get_real(Instance *c, unsigned vr, double *value);
ModelStatus instance_set_real(Instance *c, unsigned vr, double value);
ModelStatus instance_get_integer(Instance *c, unsigned vr, int32_t *value);
ModelStatus instance_set_integer(Instance *c, unsigned vr, int32_t value);
ModelStatus instance_get_boolean(Instance *c, unsigned vr, bool *value);
ModelStatus instance_set_boolean(Instance *c, unsigned vr, bool value);
ModelStatus instance_no_such_variable(Instance *c, const char *type, unsigned vr);

/* A step; MODEL_OK with c->ended set when the model ended the simulation in it
   (at c->end_time, where c->m.time then is). */
ModelStatus instance_do_step(Instance *c, double t, double h);

/* Model exchange. */
ModelStatus instance_set_time(Instance *c, double t);
ModelStatus instance_set_states(Instance *c, const double x[], size_t nx);
ModelStatus instance_get_states(Instance *c, double x[], size_t nx);
ModelStatus instance_get_derivatives(Instance *c, double dx[], size_t nx);
ModelStatus instance_get_nominals(Instance *c, double x[], size_t nx);
ModelStatus instance_get_event_indicators(Instance *c, size_t nz);

/* FMU states: opaque, allocated here, freed by instance_free_state. */
ModelStatus instance_get_state(Instance *c, void **state);
ModelStatus instance_set_state(Instance *c, const void *state);
void instance_free_state(void **state);
size_t instance_state_size(void);
ModelStatus instance_serialize_state(Instance *c, const void *state, unsigned char bytes[],
                                     size_t size);
ModelStatus instance_deserialize_state(Instance *c, const unsigned char bytes[], size_t size,
                                       void **state);

/* An API function this SDK does not provide: logged and refused. */
ModelStatus instance_unsupported(Instance *c, const char *function);

#endif
