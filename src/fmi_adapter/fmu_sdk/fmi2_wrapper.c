/*
 * fmi2_wrapper.c: the FMI 2.0 API, co-simulation and model exchange, mapped
 * onto instance.h. Compiled once per model with that model's config.h.
 */
#include <stdlib.h>

#include "fmi2Functions.h"
#include "instance.h"

/* What an fmi2Component points to: the shared instance and the callbacks. */
typedef struct {
    Instance *inst;
    fmi2CallbackFunctions cb;
} Component;

static void log_to_fmi2(const void *env, const char *name, int status, const char *category,
                        const char *message) {
    const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)env;
    cb->logger(cb->componentEnvironment, name, (fmi2Status)status, category, "%s", message);
}

#define INST(c) (((Component *)(c))->inst)
/* Refuse the call unless the component exists and is in one of `modes`. */
#define REQUIRE(c, modes) do { \
        if (!(c) || instance_require(INST(c), __func__, (modes)) != MODEL_OK) return fmi2Error; \
    } while (0)
#define UNSUPPORTED(c) do { if (!(c)) return fmi2Error; \
        return (fmi2Status)instance_unsupported(INST(c), __func__); } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    REQUIRE(c, ANY_MODE);
    INST(c)->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || !functions->logger) return NULL;
    Component *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->cb = *functions;
    c->inst = instance_new(instanceName, fmuGUID, fmuType == fmi2CoSimulation,
                           loggingOn != fmi2False, log_to_fmi2, &c->cb);
    if (!c->inst) {
        free(c);
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    instance_free(INST(c));
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    REQUIRE(c, MODE_BIT(MODE_INSTANTIATED));
    return (fmi2Status)instance_setup(INST(c), startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    REQUIRE(c, MODE_BIT(MODE_INSTANTIATED));
    return (fmi2Status)instance_enter_initialization(INST(c));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    REQUIRE(c, MODE_BIT(MODE_INITIALIZATION));
    return (fmi2Status)instance_exit_initialization(INST(c));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    REQUIRE(c, MODE_BIT(MODE_STEP) | MODE_BIT(MODE_EVENT) | MODE_BIT(MODE_CONTINUOUS_TIME) |
                   MODE_BIT(MODE_ERROR));
    return (fmi2Status)instance_terminate(INST(c));
}

fmi2Status fmi2Reset(fmi2Component c) {
    if (!c) return fmi2Error;
    return (fmi2Status)instance_reset(INST(c));
}

/* ------------------------------------------------------- get and set values */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    REQUIRE(c, ANY_MODE);
    for (size_t k = 0; k < nvr; k++)
        if (instance_get_real(INST(c), vr[k], &value[k]) != MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    REQUIRE(c, SETTABLE_MODES);
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_real(INST(c), vr[k], value[k]) != MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    REQUIRE(c, ANY_MODE);
    for (size_t k = 0; k < nvr; k++) {
        int32_t v;
        if (instance_get_integer(INST(c), vr[k], &v) != MODEL_OK) return fmi2Error;
        value[k] = v;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    REQUIRE(c, SETTABLE_MODES);
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_integer(INST(c), vr[k], (int32_t)value[k]) != MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    REQUIRE(c, ANY_MODE);
    for (size_t k = 0; k < nvr; k++) {
        bool v;
        if (instance_get_boolean(INST(c), vr[k], &v) != MODEL_OK) return fmi2Error;
        value[k] = v ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    REQUIRE(c, SETTABLE_MODES);
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_boolean(INST(c), vr[k], value[k] != fmi2False) != MODEL_OK)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    REQUIRE(c, ANY_MODE);
    return nvr ? (fmi2Status)instance_no_such_variable(INST(c), "String", vr[0]) : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    REQUIRE(c, SETTABLE_MODES);
    return nvr ? (fmi2Status)instance_no_such_variable(INST(c), "String", vr[0]) : fmi2OK;
}

/* ------------------------------------------------------------- FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    REQUIRE(c, ANY_MODE);
    return (fmi2Status)instance_get_state(INST(c), state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    REQUIRE(c, ANY_MODE);
    return (fmi2Status)instance_set_state(INST(c), state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    instance_free_state(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    REQUIRE(c, ANY_MODE);
    *size = instance_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    REQUIRE(c, ANY_MODE);
    return (fmi2Status)instance_serialize_state(INST(c), state, (unsigned char *)bytes, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    REQUIRE(c, ANY_MODE);
    return (fmi2Status)instance_deserialize_state(INST(c), (const unsigned char *)bytes, size,
                                                  state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    UNSUPPORTED(c);
}

/* ------------------------------------------------------------ co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    UNSUPPORTED(c);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    UNSUPPORTED(c);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, MODE_BIT(MODE_STEP));
    return (fmi2Status)instance_do_step(INST(c), currentCommunicationPoint,
                                        communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED(c); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    UNSUPPORTED(c);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    REQUIRE(c, ANY_MODE);
    if (s != fmi2LastSuccessfulTime) UNSUPPORTED(c);
    *value = INST(c)->m.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    UNSUPPORTED(c);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    REQUIRE(c, ANY_MODE);
    if (s != fmi2Terminated) UNSUPPORTED(c);
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    UNSUPPORTED(c);
}

/* ----------------------------------------------------------- model exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    REQUIRE(c, MODE_BIT(MODE_EVENT) | MODE_BIT(MODE_CONTINUOUS_TIME));
    INST(c)->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    REQUIRE(c, MODE_BIT(MODE_EVENT));
    /* The SDK's models are free of events: one pass settles everything. */
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    REQUIRE(c, MODE_BIT(MODE_EVENT));
    INST(c)->mode = MODE_CONTINUOUS_TIME;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, MODE_BIT(MODE_CONTINUOUS_TIME));
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    REQUIRE(c, MODE_BIT(MODE_EVENT) | MODE_BIT(MODE_CONTINUOUS_TIME));
    return (fmi2Status)instance_set_time(INST(c), time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    REQUIRE(c, MODE_BIT(MODE_EVENT) | MODE_BIT(MODE_CONTINUOUS_TIME));
    return (fmi2Status)instance_set_states(INST(c), x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    REQUIRE(c, RUNNING_MODES);
    return (fmi2Status)instance_get_derivatives(INST(c), dx, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    (void)z;
    REQUIRE(c, RUNNING_MODES);
    return (fmi2Status)instance_get_event_indicators(INST(c), nz);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    REQUIRE(c, RUNNING_MODES);
    return (fmi2Status)instance_get_states(INST(c), x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    REQUIRE(c, ANY_MODE);
    return (fmi2Status)instance_get_nominals(INST(c), x_nominal, nx);
}
