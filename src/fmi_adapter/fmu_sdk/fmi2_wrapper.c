/*
 * fmi2_wrapper.c: the FMI 2.0 API, co-simulation and model exchange, mapped
 * onto instance.h. Compiled once per model with that model's config.h.
 */
#include <stdlib.h>

#include "fmi2Functions.h"
#include "instance.h"
#include "call_states.h"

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
/* Refuse the call unless the component exists and is in one of the modes
   that call_states.h allows `fn`; refuse a NULL pointer argument. */
#define REQUIRE(c, fn) REQUIRE_STATE(c, fn, fmi2Error)
#define NOT_NULL(c, fn, p) REQUIRE_POINTER(c, fn, p, fmi2Error)
#define ARRAY(c, fn, p, n) REQUIRE_ARRAY(c, fn, p, n, fmi2Error)
#define UNSUPPORTED(c) do { if (!(c)) return fmi2Error; \
        return (fmi2Status)instance_unsupported(INST(c), __func__); } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
        REQUIRE(c, fmi2SetDebugLogging);
    ARRAY(c, fmi2SetDebugLogging, categories, nCategories);
    INST(c)->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    /* Without a logger there is nobody to tell why: refuse quietly. */
    if (!functions || !functions->logger) return NULL;
    if (!instanceName) {
        functions->logger(functions->componentEnvironment, "", fmi2Error, "logStatusError",
                          "fmi2Instantiate: argument instanceName must not be NULL");
        return NULL;
    }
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
    REQUIRE(c, fmi2SetupExperiment);
    return (fmi2Status)instance_setup(INST(c), startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    REQUIRE(c, fmi2EnterInitializationMode);
    return (fmi2Status)instance_enter_initialization(INST(c));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    REQUIRE(c, fmi2ExitInitializationMode);
    return (fmi2Status)instance_exit_initialization(INST(c));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    REQUIRE(c, fmi2Terminate);
    return (fmi2Status)instance_terminate(INST(c));
}

fmi2Status fmi2Reset(fmi2Component c) {
    REQUIRE(c, fmi2Reset);
    return (fmi2Status)instance_reset(INST(c));
}

/* ------------------------------------------------------- get and set values */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    REQUIRE(c, fmi2GetReal);
    ARRAY(c, fmi2GetReal, vr, nvr);
    ARRAY(c, fmi2GetReal, value, nvr);
    for (size_t k = 0; k < nvr; k++)
        if (instance_get_real(INST(c), vr[k], &value[k]) != MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    REQUIRE(c, fmi2SetReal);
    ARRAY(c, fmi2SetReal, vr, nvr);
    ARRAY(c, fmi2SetReal, value, nvr);
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_real(INST(c), vr[k], value[k]) != MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    REQUIRE(c, fmi2GetInteger);
    ARRAY(c, fmi2GetInteger, vr, nvr);
    ARRAY(c, fmi2GetInteger, value, nvr);
    for (size_t k = 0; k < nvr; k++) {
        int32_t v;
        if (instance_get_integer(INST(c), vr[k], &v) != MODEL_OK) return fmi2Error;
        value[k] = v;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    REQUIRE(c, fmi2SetInteger);
    ARRAY(c, fmi2SetInteger, vr, nvr);
    ARRAY(c, fmi2SetInteger, value, nvr);
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_integer(INST(c), vr[k], (int32_t)value[k]) != MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    REQUIRE(c, fmi2GetBoolean);
    ARRAY(c, fmi2GetBoolean, vr, nvr);
    ARRAY(c, fmi2GetBoolean, value, nvr);
    for (size_t k = 0; k < nvr; k++) {
        bool v;
        if (instance_get_boolean(INST(c), vr[k], &v) != MODEL_OK) return fmi2Error;
        value[k] = v ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    REQUIRE(c, fmi2SetBoolean);
    ARRAY(c, fmi2SetBoolean, vr, nvr);
    ARRAY(c, fmi2SetBoolean, value, nvr);
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_boolean(INST(c), vr[k], value[k] != fmi2False) != MODEL_OK)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    REQUIRE(c, fmi2GetString);
    ARRAY(c, fmi2GetString, vr, nvr);
    ARRAY(c, fmi2GetString, value, nvr);
    return nvr ? (fmi2Status)instance_no_such_variable(INST(c), "String", vr[0]) : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    REQUIRE(c, fmi2SetString);
    ARRAY(c, fmi2SetString, vr, nvr);
    ARRAY(c, fmi2SetString, value, nvr);
    return nvr ? (fmi2Status)instance_no_such_variable(INST(c), "String", vr[0]) : fmi2OK;
}

/* ------------------------------------------------------------- FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    REQUIRE(c, fmi2GetFMUstate);
    NOT_NULL(c, fmi2GetFMUstate, state);
    return (fmi2Status)instance_get_state(INST(c), state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    REQUIRE(c, fmi2SetFMUstate);
    NOT_NULL(c, fmi2SetFMUstate, state);
    return (fmi2Status)instance_set_state(INST(c), state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    REQUIRE(c, fmi2FreeFMUstate);
    instance_free_state(state); /* NULL or *state NULL: nothing to free */
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    REQUIRE(c, fmi2SerializedFMUstateSize);
    NOT_NULL(c, fmi2SerializedFMUstateSize, state);
    NOT_NULL(c, fmi2SerializedFMUstateSize, size);
    *size = instance_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    REQUIRE(c, fmi2SerializeFMUstate);
    NOT_NULL(c, fmi2SerializeFMUstate, state);
    ARRAY(c, fmi2SerializeFMUstate, bytes, size);
    return (fmi2Status)instance_serialize_state(INST(c), state, (unsigned char *)bytes, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    REQUIRE(c, fmi2DeSerializeFMUstate);
    ARRAY(c, fmi2DeSerializeFMUstate, bytes, size);
    NOT_NULL(c, fmi2DeSerializeFMUstate, state);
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
    REQUIRE(c, fmi2DoStep);
    ModelStatus s = instance_do_step(INST(c), currentCommunicationPoint, communicationStepSize);
    /* FMI 2.0 (4.2.2): a slave that wants to end returns fmi2Discard, and says
       why in fmi2GetBooleanStatus(fmi2Terminated). */
    if (s < MODEL_DISCARD && INST(c)->ended) return fmi2Discard;
    return (fmi2Status)s;
}

fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED(c); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    UNSUPPORTED(c);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    REQUIRE(c, fmi2GetRealStatus);
    NOT_NULL(c, fmi2GetRealStatus, value);
    if (s != fmi2LastSuccessfulTime) UNSUPPORTED(c);
    *value = INST(c)->m.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    UNSUPPORTED(c);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    REQUIRE(c, fmi2GetBooleanStatus);
    NOT_NULL(c, fmi2GetBooleanStatus, value);
    if (s != fmi2Terminated) UNSUPPORTED(c);
    *value = INST(c)->ended ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    UNSUPPORTED(c);
}

/* ----------------------------------------------------------- model exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    REQUIRE(c, fmi2EnterEventMode);
    INST(c)->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    REQUIRE(c, fmi2NewDiscreteStates);
    NOT_NULL(c, fmi2NewDiscreteStates, info);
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
    REQUIRE(c, fmi2EnterContinuousTimeMode);
    INST(c)->mode = MODE_CONTINUOUS_TIME;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, fmi2CompletedIntegratorStep);
    NOT_NULL(c, fmi2CompletedIntegratorStep, enterEventMode);
    NOT_NULL(c, fmi2CompletedIntegratorStep, terminateSimulation);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    REQUIRE(c, fmi2SetTime);
    return (fmi2Status)instance_set_time(INST(c), time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    REQUIRE(c, fmi2SetContinuousStates);
    ARRAY(c, fmi2SetContinuousStates, x, nx);
    return (fmi2Status)instance_set_states(INST(c), x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    REQUIRE(c, fmi2GetDerivatives);
    ARRAY(c, fmi2GetDerivatives, dx, nx);
    return (fmi2Status)instance_get_derivatives(INST(c), dx, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    REQUIRE(c, fmi2GetEventIndicators);
    ARRAY(c, fmi2GetEventIndicators, z, nz);
    return (fmi2Status)instance_get_event_indicators(INST(c), nz);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    REQUIRE(c, fmi2GetContinuousStates);
    ARRAY(c, fmi2GetContinuousStates, x, nx);
    return (fmi2Status)instance_get_states(INST(c), x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    REQUIRE(c, fmi2GetNominalsOfContinuousStates);
    ARRAY(c, fmi2GetNominalsOfContinuousStates, x_nominal, nx);
    return (fmi2Status)instance_get_nominals(INST(c), x_nominal, nx);
}
