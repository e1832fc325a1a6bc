/* instance.c: see instance.h. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"

static const char *const STATUS_CATEGORY[] = {"logStatusOK", "logStatusWarning",
                                              "logStatusDiscard", "logStatusError"};
static const char *const MODE_NAME[] = {"instantiated", "initialization mode", "step mode",
                                        "event mode", "continuous-time mode", "terminated",
                                        "error"};

void model_log(const ModelInstance *m, ModelStatus status, const char *category,
               const char *format, ...) {
    const Instance *c = (const Instance *)m->wrapper;
    /* Errors always reach the importer, logging on or not: they are what it
       needs to tell its user what went wrong. */
    if (!c || !c->logger || (!c->logging_on && status < MODEL_DISCARD)) return;
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    c->logger(c->env, c->name, (int)status, category ? category : STATUS_CATEGORY[status],
              message);
}

void model_end_simulation(ModelInstance *m, double time) {
    Instance *c = (Instance *)m->wrapper;
    if (!c || c->ended) return;
    c->ended = true;
    c->end_time = time;
    model_log(m, MODEL_OK, "logStatusOK", "the model ends the simulation at t = %.17g", time);
}

bool model_check_parameter(const ModelInstance *m, bool ok, const char *name, double value,
                           const char *allowed) {
    if (!ok)
        model_log(m, MODEL_ERROR, "logStatusError", "parameter %s = %g is invalid: %s", name,
                  value, allowed);
    return ok;
}

#define FAIL(c, ...) do { model_log(&(c)->m, MODEL_ERROR, "logStatusError", __VA_ARGS__); \
                          return MODEL_ERROR; } while (0)

static void evaluate(Instance *c) {
    if (c->dirty) {
        model_calculate_values(&c->m);
        c->dirty = false;
    }
}

static ModelStatus after_model(Instance *c, ModelStatus s) {
    if (s >= MODEL_ERROR) c->mode = MODE_ERROR;
    return s;
}

Instance *instance_new(const char *name, const char *token, bool co_simulation,
                       bool logging_on, InstanceLogger logger, const void *env) {
    if (!name) name = "";
    if (!token || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        char message[256];
        snprintf(message, sizeof message, "wrong instantiation token %s, this binary is %s",
                 token ? token : "(null)", INSTANTIATION_TOKEN);
        if (logger) logger(env, name, MODEL_ERROR, "logStatusError", message);
        return NULL;
    }
    if (!co_simulation && N_STATES == 0) {
        if (logger) logger(env, name, MODEL_ERROR, "logStatusError",
                           MODEL_IDENTIFIER " supports co-simulation only");
        return NULL;
    }
    Instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->name = malloc(strlen(name) + 1);
    if (!c->name) {
        free(c);
        return NULL;
    }
    strcpy(c->name, name);
    c->logger = logger;
    c->env = env;
    c->logging_on = logging_on;
    c->co_simulation = co_simulation;
    c->mode = MODE_INSTANTIATED;
    c->m.wrapper = c;
    model_set_start_values(&c->m);
    c->dirty = true;
    return c;
}

void instance_free(Instance *c) {
    if (!c) return;
    free(c->name);
    free(c);
}

ModelStatus instance_require(Instance *c, const char *function, unsigned allowed_modes) {
    if (!c) return MODEL_ERROR;
    if (!(allowed_modes & MODE_BIT(c->mode)))
        FAIL(c, "%s must not be called in %s", function, MODE_NAME[c->mode]);
    return MODEL_OK;
}

ModelStatus instance_null_argument(Instance *c, const char *function, const char *argument) {
    if (!c) return MODEL_ERROR;
    FAIL(c, "%s: argument %s must not be NULL (in %s)", function, argument, MODE_NAME[c->mode]);
}

ModelStatus instance_setup(Instance *c, double start_time) {
    c->m.time = c->m.start_time = start_time;
    return MODEL_OK;
}

ModelStatus instance_enter_initialization(Instance *c) {
    c->mode = MODE_INITIALIZATION;
    return MODEL_OK;
}

ModelStatus instance_exit_initialization(Instance *c) {
    ModelStatus s = model_exit_initialization(&c->m);
    if (s >= MODEL_ERROR) return after_model(c, s);
    c->dirty = true;
    evaluate(c);
    c->mode = c->co_simulation ? MODE_STEP : MODE_EVENT;
    return s;
}

ModelStatus instance_terminate(Instance *c) {
    c->mode = MODE_TERMINATED;
    return MODEL_OK;
}

ModelStatus instance_reset(Instance *c) {
    c->mode = MODE_INSTANTIATED;
    c->ended = false;
    c->m.time = c->m.start_time = 0.0;
    model_set_start_values(&c->m);
    c->dirty = true;
    return MODEL_OK;
}

/* ------------------------------------------------------------- values */

ModelStatus instance_no_such_variable(Instance *c, const char *type, unsigned vr) {
    FAIL(c, "unknown %s value reference %u", type, vr);
}

/* After initialisation only inputs may change; before it, anything may. */
static ModelStatus check_settable(Instance *c, unsigned vr) {
    if (c->mode != MODE_INSTANTIATED && c->mode != MODE_INITIALIZATION && !model_is_input(vr))
        FAIL(c, "variable %u is not an input and cannot be set after initialization", vr);
    return MODEL_OK;
}

ModelStatus instance_get_real(Instance *c, unsigned vr, double *value) {
    if (vr == TIME_VR) {
        *value = c->m.time;
        return MODEL_OK;
    }
    if (vr >= N_REALS) return instance_no_such_variable(c, "Real", vr);
    evaluate(c);
    *value = c->m.data.r[vr];
    return MODEL_OK;
}

ModelStatus instance_set_real(Instance *c, unsigned vr, double value) {
    if (vr >= N_REALS) return instance_no_such_variable(c, "Real", vr);
    if (check_settable(c, vr) != MODEL_OK) return MODEL_ERROR;
    if (!isfinite(value))
        FAIL(c, "refused the non-finite value %g for Real variable %u", value, vr);
    c->m.data.r[vr] = value;
    c->dirty = true;
    return MODEL_OK;
}

ModelStatus instance_get_integer(Instance *c, unsigned vr, int32_t *value) {
    if (vr < INTEGER_VR_OFFSET || vr >= INTEGER_VR_OFFSET + N_INTEGERS)
        return instance_no_such_variable(c, "Integer", vr);
    evaluate(c);
    *value = c->m.data.i[vr - INTEGER_VR_OFFSET];
    return MODEL_OK;
}

ModelStatus instance_set_integer(Instance *c, unsigned vr, int32_t value) {
    if (vr < INTEGER_VR_OFFSET || vr >= INTEGER_VR_OFFSET + N_INTEGERS)
        return instance_no_such_variable(c, "Integer", vr);
    if (check_settable(c, vr) != MODEL_OK) return MODEL_ERROR;
    c->m.data.i[vr - INTEGER_VR_OFFSET] = value;
    c->dirty = true;
    return MODEL_OK;
}

ModelStatus instance_get_boolean(Instance *c, unsigned vr, bool *value) {
    if (vr < BOOLEAN_VR_OFFSET || vr >= BOOLEAN_VR_OFFSET + N_BOOLEANS)
        return instance_no_such_variable(c, "Boolean", vr);
    evaluate(c);
    *value = c->m.data.b[vr - BOOLEAN_VR_OFFSET];
    return MODEL_OK;
}

ModelStatus instance_set_boolean(Instance *c, unsigned vr, bool value) {
    if (vr < BOOLEAN_VR_OFFSET || vr >= BOOLEAN_VR_OFFSET + N_BOOLEANS)
        return instance_no_such_variable(c, "Boolean", vr);
    if (check_settable(c, vr) != MODEL_OK) return MODEL_ERROR;
    c->m.data.b[vr - BOOLEAN_VR_OFFSET] = value;
    c->dirty = true;
    return MODEL_OK;
}

/* ------------------------------------------------------------- stepping */

ModelStatus instance_do_step(Instance *c, double t, double h) {
    if (!(h >= 0.0)) FAIL(c, "communication step size %g is negative", h);
    /* A step must start where the last one ended: an importer whose clock
       drifts from ours is told so rather than silently resynchronised. */
    if (fabs(t - c->m.time) > 1e-9 * fmax(1.0, fabs(c->m.time)))
        FAIL(c, "doStep starts at t = %.17g but the FMU is at t = %.17g", t, c->m.time);
    /* An importer that steps on after the model asked to end is told so. */
    if (c->ended)
        FAIL(c, "doStep after the model ended the simulation at t = %.17g: terminate it",
             c->end_time);
    evaluate(c);
    ModelStatus s = model_do_step(&c->m, h);
    if (s >= MODEL_DISCARD) return after_model(c, s);
    /* the step ends where the model ended the simulation, if it did */
    c->m.time = c->ended ? fmin(fmax(c->end_time, t), t + h) : t + h;
    c->dirty = true;
    evaluate(c);
    return s;
}

ModelStatus instance_set_time(Instance *c, double t) {
    c->m.time = t;
    c->dirty = true;
    return MODEL_OK;
}

static ModelStatus check_nx(Instance *c, size_t nx, const char *what) {
    if (nx != (size_t)N_STATES) FAIL(c, "%zu %s given, the model has %d", nx, what, N_STATES);
    return MODEL_OK;
}

ModelStatus instance_set_states(Instance *c, const double x[], size_t nx) {
    if (check_nx(c, nx, "continuous states") != MODEL_OK) return MODEL_ERROR;
#if N_STATES > 0
    model_set_states(&c->m, x);
#else
    (void)x;
#endif
    c->dirty = true;
    return MODEL_OK;
}

ModelStatus instance_get_states(Instance *c, double x[], size_t nx) {
    if (check_nx(c, nx, "continuous states") != MODEL_OK) return MODEL_ERROR;
#if N_STATES > 0
    model_get_states(&c->m, x);
#else
    (void)x;
#endif
    return MODEL_OK;
}

ModelStatus instance_get_derivatives(Instance *c, double dx[], size_t nx) {
    if (check_nx(c, nx, "derivatives") != MODEL_OK) return MODEL_ERROR;
    evaluate(c);
#if N_STATES > 0
    model_get_derivatives(&c->m, dx);
#else
    (void)dx;
#endif
    return MODEL_OK;
}

ModelStatus instance_get_nominals(Instance *c, double x[], size_t nx) {
    if (check_nx(c, nx, "nominals") != MODEL_OK) return MODEL_ERROR;
#if N_STATES > 0
    model_get_nominal_states(x);
#else
    (void)x;
#endif
    return MODEL_OK;
}

ModelStatus instance_get_event_indicators(Instance *c, size_t nz) {
    if (nz != 0) FAIL(c, "the model has no event indicators, %zu asked for", nz);
    return MODEL_OK;
}

/* ------------------------------------------------------------- FMU state */

#define STATE_MAGIC 0x464d5553u /* "FMUS" */
typedef struct {
    uint32_t magic;
    uint32_t size;
    double time, start_time;
    ModelData data;
} SavedState;

ModelStatus instance_get_state(Instance *c, void **state) {
    SavedState *s = *state ? (SavedState *)*state : calloc(1, sizeof *s);
    if (!s) FAIL(c, "out of memory for the FMU state");
    s->magic = STATE_MAGIC;
    s->size = (uint32_t)sizeof *s;
    s->time = c->m.time;
    s->start_time = c->m.start_time;
    s->data = c->m.data;
    *state = s;
    return MODEL_OK;
}

ModelStatus instance_set_state(Instance *c, const void *state) {
    const SavedState *s = (const SavedState *)state;
    if (!s || s->magic != STATE_MAGIC || s->size != sizeof *s)
        FAIL(c, "not an FMU state of %s", MODEL_IDENTIFIER);
    c->m.time = s->time;
    c->m.start_time = s->start_time;
    c->m.data = s->data;
    c->ended = false; /* a state from before the end: the simulation goes on from there */
    c->dirty = true;
    return MODEL_OK;
}

void instance_free_state(void **state) {
    if (state) {
        free(*state);
        *state = NULL;
    }
}

size_t instance_state_size(void) { return sizeof(SavedState); }

ModelStatus instance_serialize_state(Instance *c, const void *state, unsigned char bytes[],
                                     size_t size) {
    if (size < sizeof(SavedState))
        FAIL(c, "a buffer of %zu bytes is too small for the FMU state (%zu)", size,
             sizeof(SavedState));
    memcpy(bytes, state, sizeof(SavedState));
    return MODEL_OK;
}

ModelStatus instance_deserialize_state(Instance *c, const unsigned char bytes[], size_t size,
                                       void **state) {
    SavedState probe;
    if (size != sizeof probe)
        FAIL(c, "a serialized FMU state has %zu bytes, this one %zu", sizeof probe, size);
    memcpy(&probe, bytes, sizeof probe);
    if (probe.magic != STATE_MAGIC || probe.size != sizeof probe)
        FAIL(c, "the bytes are not a serialized FMU state of %s", MODEL_IDENTIFIER);
    SavedState *s = *state ? (SavedState *)*state : malloc(sizeof *s);
    if (!s) FAIL(c, "out of memory for the FMU state");
    *s = probe;
    *state = s;
    return MODEL_OK;
}

ModelStatus instance_unsupported(Instance *c, const char *function) {
    if (!c) return MODEL_ERROR;
    FAIL(c, "%s is not supported by %s", function, MODEL_IDENTIFIER);
}
