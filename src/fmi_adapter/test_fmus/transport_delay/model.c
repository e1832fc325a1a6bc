/*
 * TransportDelay: the output is the input delayed by the parameter d,
 * y(t) = x(t - d), linearly interpolated between the input samples that the
 * importer set at its communication points. Before the first sample is
 * d old, the output holds the input's first value. With the Boolean input
 * `bypass` the output is the input itself.
 */
#include "model.h"

/* The delay's start value; a configuration may set its own (the C++
   adapter's test FMU delays by 2 s). */
#ifndef DELAY_START
#define DELAY_START 1.0
#endif

static void record(ModelInstance *m, double t, double x) {
    ModelData *d = &m->data;
    if (d->count > 0 && t <= d->history_t[d->head]) {
        d->history_x[d->head] = x; /* same instant again: the newest value wins */
        return;
    }
    d->head = (d->head + 1) % HISTORY_CAPACITY;
    d->history_t[d->head] = t;
    d->history_x[d->head] = x;
    if (d->count < HISTORY_CAPACITY) {
        d->count++;
    } else if (!d->overflow_reported) {
        d->overflow_reported = true;
        model_log(m, MODEL_WARNING, "logStatusWarning",
                  "input history is full (%d samples): delays longer than %g s are cut",
                  HISTORY_CAPACITY, t - d->history_t[(d->head + 1) % HISTORY_CAPACITY]);
    }
}

/* x at time t from the history, linear between samples, held outside them. */
static double delayed_input(const ModelData *d, double t) {
    uint32_t newest = d->head;
    /* At or after the newest sample the input still holds its current value
       (so that d = 0 is direct feedthrough). */
    if (t >= d->history_t[newest]) return d->r[VR_X];
    uint32_t k = newest;
    for (uint32_t n = 1; n < d->count; n++) {
        uint32_t older = (k + HISTORY_CAPACITY - 1) % HISTORY_CAPACITY;
        if (d->history_t[older] <= t) {
            double t0 = d->history_t[older], t1 = d->history_t[k];
            double w = (t - t0) / (t1 - t0);
            return d->history_x[older] + w * (d->history_x[k] - d->history_x[older]);
        }
        k = older;
    }
    return d->history_x[k]; /* before the oldest sample */
}

void model_set_start_values(ModelInstance *m) {
    ModelData *d = &m->data;
    d->r[VR_X] = 0.0;
    d->r[VR_Y] = 0.0;
    d->r[VR_D] = DELAY_START;
    d->i[VR_STEPS - INTEGER_VR_OFFSET] = 0;
    d->b[VR_BYPASS - BOOLEAN_VR_OFFSET] = false;
    d->head = 0;
    d->count = 0;
    d->overflow_reported = false;
}

bool model_is_input(unsigned int vr) { return vr == VR_X || vr == VR_BYPASS; }

ModelStatus model_exit_initialization(ModelInstance *m) {
    if (!model_check_parameter(m, m->data.r[VR_D] >= 0.0, "d", m->data.r[VR_D],
                               "the delay must be >= 0 s"))
        return MODEL_ERROR;
    m->data.count = 0;
    record(m, m->time, m->data.r[VR_X]);
    return MODEL_OK;
}

void model_calculate_values(ModelInstance *m) {
    ModelData *d = &m->data;
    if (d->b[VR_BYPASS - BOOLEAN_VR_OFFSET]) {
        d->r[VR_Y] = d->r[VR_X];
    } else if (d->count == 0) {
        d->r[VR_Y] = d->r[VR_X]; /* before initialisation: the start value */
    } else {
        d->r[VR_Y] = delayed_input(d, m->time - d->r[VR_D]);
    }
}

ModelStatus model_do_step(ModelInstance *m, double h) {
    (void)h;
    /* The input set for this step is the sample at the step's start. */
    record(m, m->time, m->data.r[VR_X]);
    m->data.i[VR_STEPS - INTEGER_VR_OFFSET]++;
    return MODEL_OK;
}
