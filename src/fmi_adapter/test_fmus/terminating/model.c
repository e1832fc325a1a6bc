/*
 * Terminating: y = u, elapsed = the time since the start, steps counts the
 * doStep calls. The step that reaches the parameter t_end ends there and asks
 * the importer to end the simulation (fmi2Terminate requested in FMI 2.0,
 * terminateSimulation in FMI 3.0): for tests of what an importer does with an
 * FMU that ends the simulation itself. A t_end at or before the start ends
 * the first step where it begins.
 */
#include "model.h"

void model_set_start_values(ModelInstance *m) {
    ModelData *d = &m->data;
    d->r[VR_U] = 0.0;
    d->r[VR_Y] = 0.0;
    d->r[VR_T_END] = 1.0;
    d->r[VR_ELAPSED] = 0.0;
    d->i[VR_STEPS - INTEGER_VR_OFFSET] = 0;
}

bool model_is_input(unsigned int vr) { return vr == VR_U; }

ModelStatus model_exit_initialization(ModelInstance *m) {
    (void)m;
    return MODEL_OK;
}

void model_calculate_values(ModelInstance *m) {
    ModelData *d = &m->data;
    d->r[VR_Y] = d->r[VR_U];
    d->r[VR_ELAPSED] = m->time - m->start_time;
}

ModelStatus model_do_step(ModelInstance *m, double h) {
    ModelData *d = &m->data;
    d->i[VR_STEPS - INTEGER_VR_OFFSET]++;
    /* A step that ends within a billionth of a step before t_end reaches it
       (t_end on the importer's grid, computed by another sum of steps). */
    if (m->time + h >= d->r[VR_T_END] - 1e-9 * h) model_end_simulation(m, d->r[VR_T_END]);
    return MODEL_OK;
}
