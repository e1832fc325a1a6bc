/*
 * Selector: y = x in Drive, -x in Reverse, 0 in Neutral, the gear an
 * Enumeration input (1 Reverse, 2 Neutral, 3 Drive) echoed to an
 * Enumeration output. A gear outside those items is refused at the step, as
 * an FMU that checks its enumerations does: the instance then is in its
 * error state. With the parameter fail_at the step at or after that time
 * fails on purpose, for tests of what an importer does with a failed FMU.
 */
#include "model.h"

void model_set_start_values(ModelInstance *m) {
    ModelData *d = &m->data;
    d->r[VR_X] = 0.0;
    d->r[VR_Y] = 0.0;
    d->r[VR_FAIL_AT] = 1e300;
    d->i[VR_GEAR - INTEGER_VR_OFFSET] = GEAR_NEUTRAL;
    d->i[VR_GEAR_OUT - INTEGER_VR_OFFSET] = GEAR_NEUTRAL;
    d->b[VR_IN_DRIVE - BOOLEAN_VR_OFFSET] = false;
}

bool model_is_input(unsigned int vr) { return vr == VR_X || vr == VR_GEAR; }

static bool gear_is_an_item(const ModelInstance *m) {
    int32_t gear = m->data.i[VR_GEAR - INTEGER_VR_OFFSET];
    return gear == GEAR_REVERSE || gear == GEAR_NEUTRAL || gear == GEAR_DRIVE;
}

ModelStatus model_exit_initialization(ModelInstance *m) {
    if (!gear_is_an_item(m)) {
        model_log(m, MODEL_ERROR, "logStatusError", "gear = %d is not an item of Gear (1, 2, 3)",
                  (int)m->data.i[VR_GEAR - INTEGER_VR_OFFSET]);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

void model_calculate_values(ModelInstance *m) {
    ModelData *d = &m->data;
    int32_t gear = d->i[VR_GEAR - INTEGER_VR_OFFSET];
    d->r[VR_Y] = gear == GEAR_DRIVE ? d->r[VR_X] : gear == GEAR_REVERSE ? -d->r[VR_X] : 0.0;
    d->i[VR_GEAR_OUT - INTEGER_VR_OFFSET] = gear;
    d->b[VR_IN_DRIVE - BOOLEAN_VR_OFFSET] = gear == GEAR_DRIVE;
}

ModelStatus model_do_step(ModelInstance *m, double h) {
    (void)h;
    if (!gear_is_an_item(m)) {
        model_log(m, MODEL_ERROR, "logStatusError", "gear = %d is not an item of Gear (1, 2, 3)",
                  (int)m->data.i[VR_GEAR - INTEGER_VR_OFFSET]);
        return MODEL_ERROR;
    }
    if (m->time >= m->data.r[VR_FAIL_AT]) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "fail_at = %g s reached: the model fails here on purpose", m->data.r[VR_FAIL_AT]);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}
