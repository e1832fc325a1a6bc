/*
 * fmi3_wrapper.c: the FMI 3.0 API, co-simulation and model exchange, mapped
 * onto instance.h. The SDK's models use Float64, Int32 and Boolean only, and
 * Int64 for the Integers a model declares as Enumerations (N_ENUMERATIONS);
 * the other types and the clock and scheduled-execution functions exist (an
 * importer binds them all) and refuse with a logged error.
 */
#include <stdint.h>
#include <stdlib.h>

#include "fmi3Functions.h"
#include "instance.h"
#include "call_states.h"

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Logger;

/* What an fmi3Instance points to: the shared instance and the logger. */
typedef struct {
    Instance *inst;
    Logger logger;
} Component;

static void log_to_fmi3(const void *env, const char *name, int status, const char *category,
                        const char *message) {
    (void)name;
    const Logger *l = (const Logger *)env;
    if (l->log) l->log(l->env, (fmi3Status)status, category, message);
}

#define INST(c) (((Component *)(c))->inst)
/* Refuse the call unless the instance exists and is in one of the modes
   that call_states.h allows `fn`; refuse a NULL pointer argument. */
#define REQUIRE(c, fn) REQUIRE_STATE(c, fn, fmi3Error)
#define NOT_NULL(c, fn, p) REQUIRE_POINTER(c, fn, p, fmi3Error)
#define ARRAY(c, fn, p, n) REQUIRE_ARRAY(c, fn, p, n, fmi3Error)
#define UNSUPPORTED(c) do { if (!(c)) return fmi3Error; \
        return (fmi3Status)instance_unsupported(INST(c), __func__); } while (0)

static fmi3Instance instantiate(fmi3String name, fmi3String token, bool co_simulation,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logMessage) {
    Component *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->logger.env = env;
    c->logger.log = logMessage;
    c->inst = instance_new(name, token, co_simulation, loggingOn, log_to_fmi3, &c->logger);
    if (!c->inst) {
        free(c);
        return NULL;
    }
    return c;
}

/* ---------------------------------------------------------------- common */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    REQUIRE(c, fmi3SetDebugLogging);
    ARRAY(c, fmi3SetDebugLogging, categories, nCategories);
    INST(c)->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    return instantiate(instanceName, instantiationToken, false, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return instantiate(instanceName, instantiationToken, true, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   MODEL_IDENTIFIER " does not support scheduled execution");
    (void)instanceName;
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
    if (!c) return;
    instance_free(INST(c));
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    REQUIRE(c, fmi3EnterInitializationMode);
    instance_setup(INST(c), startTime);
    return (fmi3Status)instance_enter_initialization(INST(c));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    REQUIRE(c, fmi3ExitInitializationMode);
    return (fmi3Status)instance_exit_initialization(INST(c));
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    REQUIRE(c, fmi3EnterEventMode);
    INST(c)->mode = MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    REQUIRE(c, fmi3Terminate);
    return (fmi3Status)instance_terminate(INST(c));
}

fmi3Status fmi3Reset(fmi3Instance c) {
    REQUIRE(c, fmi3Reset);
    return (fmi3Status)instance_reset(INST(c));
}

/* ------------------------------------------------------- get and set values */

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    REQUIRE(c, fmi3GetFloat64);
    ARRAY(c, fmi3GetFloat64, vr, nvr);
    ARRAY(c, fmi3GetFloat64, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3GetFloat64");
    for (size_t k = 0; k < nvr; k++)
        if (instance_get_real(INST(c), vr[k], &values[k]) != MODEL_OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    REQUIRE(c, fmi3SetFloat64);
    ARRAY(c, fmi3SetFloat64, vr, nvr);
    ARRAY(c, fmi3SetFloat64, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3SetFloat64");
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_real(INST(c), vr[k], values[k]) != MODEL_OK) return fmi3Error;
    return fmi3OK;
}

/* The first N_ENUMERATIONS Integers of a model are Enumerations, which FMI 3.0
   reads and writes as Int64 (fmi3GetInt64/SetInt64) and never as Int32: a
   call of the other width is refused as an unknown reference, as the
   standard's Reference FMUs do. */
#ifndef N_ENUMERATIONS
#define N_ENUMERATIONS 0
#endif

static bool is_enumeration(fmi3ValueReference vr) {
    return vr >= INTEGER_VR_OFFSET && vr < INTEGER_VR_OFFSET + (unsigned)N_ENUMERATIONS;
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues) {
    REQUIRE(c, fmi3GetInt32);
    ARRAY(c, fmi3GetInt32, vr, nvr);
    ARRAY(c, fmi3GetInt32, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3GetInt32");
    for (size_t k = 0; k < nvr; k++) {
        if (is_enumeration(vr[k])) return (fmi3Status)instance_no_such_variable(INST(c), "Int32", vr[k]);
        if (instance_get_integer(INST(c), vr[k], &values[k]) != MODEL_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues) {
    REQUIRE(c, fmi3SetInt32);
    ARRAY(c, fmi3SetInt32, vr, nvr);
    ARRAY(c, fmi3SetInt32, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3SetInt32");
    for (size_t k = 0; k < nvr; k++) {
        if (is_enumeration(vr[k])) return (fmi3Status)instance_no_such_variable(INST(c), "Int32", vr[k]);
        if (instance_set_integer(INST(c), vr[k], values[k]) != MODEL_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int64 values[], size_t nValues) {
    REQUIRE(c, fmi3GetInt64);
    ARRAY(c, fmi3GetInt64, vr, nvr);
    ARRAY(c, fmi3GetInt64, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3GetInt64");
    for (size_t k = 0; k < nvr; k++) {
        int32_t value;
        if (!is_enumeration(vr[k])) return (fmi3Status)instance_no_such_variable(INST(c), "Int64", vr[k]);
        if (instance_get_integer(INST(c), vr[k], &value) != MODEL_OK) return fmi3Error;
        values[k] = value;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int64 values[], size_t nValues) {
    REQUIRE(c, fmi3SetInt64);
    ARRAY(c, fmi3SetInt64, vr, nvr);
    ARRAY(c, fmi3SetInt64, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3SetInt64");
    for (size_t k = 0; k < nvr; k++) {
        if (!is_enumeration(vr[k])) return (fmi3Status)instance_no_such_variable(INST(c), "Int64", vr[k]);
        /* the model keeps its Enumerations as int32_t: a wider value is refused, never cut */
        if (values[k] < INT32_MIN || values[k] > INT32_MAX)
            return (fmi3Status)instance_unsupported(INST(c), "an Enumeration value beyond Int32");
        if (instance_set_integer(INST(c), vr[k], (int32_t)values[k]) != MODEL_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues) {
    REQUIRE(c, fmi3GetBoolean);
    ARRAY(c, fmi3GetBoolean, vr, nvr);
    ARRAY(c, fmi3GetBoolean, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3GetBoolean");
    for (size_t k = 0; k < nvr; k++)
        if (instance_get_boolean(INST(c), vr[k], &values[k]) != MODEL_OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    REQUIRE(c, fmi3SetBoolean);
    ARRAY(c, fmi3SetBoolean, vr, nvr);
    ARRAY(c, fmi3SetBoolean, values, nvr);
    if (nValues < nvr) return (fmi3Status)instance_unsupported(INST(c), "arrays in fmi3SetBoolean");
    for (size_t k = 0; k < nvr; k++)
        if (instance_set_boolean(INST(c), vr[k], values[k]) != MODEL_OK) return fmi3Error;
    return fmi3OK;
}

/* Types the SDK's models have no variables of: any reference is unknown. */
#define NO_VARIABLES_OF(get, set, type, name)                                                 \
    fmi3Status get(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, type values[], \
                   size_t nValues) {                                                          \
        (void)nValues;                                                                        \
        REQUIRE(c, get);                                                                      \
        ARRAY(c, get, vr, nvr);                                                               \
        ARRAY(c, get, values, nvr);                                                           \
        return nvr ? (fmi3Status)instance_no_such_variable(INST(c), name, vr[0]) : fmi3OK;   \
    }                                                                                         \
    fmi3Status set(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,                 \
                   const type values[], size_t nValues) {                                     \
        (void)nValues;                                                                        \
        REQUIRE(c, set);                                                                      \
        ARRAY(c, set, vr, nvr);                                                               \
        ARRAY(c, set, values, nvr);                                                           \
        return nvr ? (fmi3Status)instance_no_such_variable(INST(c), name, vr[0]) : fmi3OK;   \
    }

NO_VARIABLES_OF(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32")
NO_VARIABLES_OF(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8")
NO_VARIABLES_OF(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8")
NO_VARIABLES_OF(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16")
NO_VARIABLES_OF(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16")
NO_VARIABLES_OF(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32")
NO_VARIABLES_OF(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64")
NO_VARIABLES_OF(fmi3GetString, fmi3SetString, fmi3String, "String")

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)nValues;
    REQUIRE(c, fmi3GetBinary);
    ARRAY(c, fmi3GetBinary, vr, nvr);
    ARRAY(c, fmi3GetBinary, values, nvr);
    ARRAY(c, fmi3GetBinary, valueSizes, nvr);
    return nvr ? (fmi3Status)instance_no_such_variable(INST(c), "Binary", vr[0]) : fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)nValues;
    REQUIRE(c, fmi3SetBinary);
    ARRAY(c, fmi3SetBinary, vr, nvr);
    ARRAY(c, fmi3SetBinary, values, nvr);
    ARRAY(c, fmi3SetBinary, valueSizes, nvr);
    return nvr ? (fmi3Status)instance_no_such_variable(INST(c), "Binary", vr[0]) : fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    REQUIRE(c, fmi3GetClock);
    ARRAY(c, fmi3GetClock, vr, nvr);
    ARRAY(c, fmi3GetClock, values, nvr);
    return nvr ? (fmi3Status)instance_no_such_variable(INST(c), "Clock", vr[0]) : fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    REQUIRE(c, fmi3SetClock);
    ARRAY(c, fmi3SetClock, vr, nvr);
    ARRAY(c, fmi3SetClock, values, nvr);
    return nvr ? (fmi3Status)instance_no_such_variable(INST(c), "Clock", vr[0]) : fmi3OK;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr,
                                               size_t *nDependencies) {
    (void)vr; (void)nDependencies;
    UNSUPPORTED(c);
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    UNSUPPORTED(c);
}

/* ------------------------------------------------------------- FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    REQUIRE(c, fmi3GetFMUState);
    NOT_NULL(c, fmi3GetFMUState, state);
    return (fmi3Status)instance_get_state(INST(c), state);
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    REQUIRE(c, fmi3SetFMUState);
    NOT_NULL(c, fmi3SetFMUState, state);
    return (fmi3Status)instance_set_state(INST(c), state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    REQUIRE(c, fmi3FreeFMUState);
    instance_free_state(state); /* NULL or *state NULL: nothing to free */
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) {
    REQUIRE(c, fmi3SerializedFMUStateSize);
    NOT_NULL(c, fmi3SerializedFMUStateSize, state);
    NOT_NULL(c, fmi3SerializedFMUStateSize, size);
    *size = instance_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size) {
    REQUIRE(c, fmi3SerializeFMUState);
    NOT_NULL(c, fmi3SerializeFMUState, state);
    ARRAY(c, fmi3SerializeFMUState, bytes, size);
    return (fmi3Status)instance_serialize_state(INST(c), state, bytes, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state) {
    REQUIRE(c, fmi3DeserializeFMUState);
    ARRAY(c, fmi3DeserializeFMUState, bytes, size);
    NOT_NULL(c, fmi3DeserializeFMUState, state);
    return (fmi3Status)instance_deserialize_state(INST(c), bytes, size, state);
}

/* ----------------------------------------------- derivatives, clocks: none */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    UNSUPPORTED(c);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    UNSUPPORTED(c);
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { UNSUPPORTED(c); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { UNSUPPORTED(c); }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    UNSUPPORTED(c);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    UNSUPPORTED(c);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED(c);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    UNSUPPORTED(c);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED(c);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    REQUIRE(c, fmi3EvaluateDiscreteStates);
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    REQUIRE(c, fmi3UpdateDiscreteStates);
    NOT_NULL(c, fmi3UpdateDiscreteStates, discreteStatesNeedUpdate);
    NOT_NULL(c, fmi3UpdateDiscreteStates, terminateSimulation);
    NOT_NULL(c, fmi3UpdateDiscreteStates, nominalsOfContinuousStatesChanged);
    NOT_NULL(c, fmi3UpdateDiscreteStates, valuesOfContinuousStatesChanged);
    NOT_NULL(c, fmi3UpdateDiscreteStates, nextEventTimeDefined);
    NOT_NULL(c, fmi3UpdateDiscreteStates, nextEventTime);
    /* The SDK's models are free of events: one pass settles everything. */
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

/* ----------------------------------------------------------- model exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    REQUIRE(c, fmi3EnterContinuousTimeMode);
    INST(c)->mode = MODE_CONTINUOUS_TIME;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, fmi3CompletedIntegratorStep);
    NOT_NULL(c, fmi3CompletedIntegratorStep, enterEventMode);
    NOT_NULL(c, fmi3CompletedIntegratorStep, terminateSimulation);
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    REQUIRE(c, fmi3SetTime);
    return (fmi3Status)instance_set_time(INST(c), time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    REQUIRE(c, fmi3SetContinuousStates);
    ARRAY(c, fmi3SetContinuousStates, x, nx);
    return (fmi3Status)instance_set_states(INST(c), x, nx);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    REQUIRE(c, fmi3GetContinuousStateDerivatives);
    ARRAY(c, fmi3GetContinuousStateDerivatives, dx, nx);
    return (fmi3Status)instance_get_derivatives(INST(c), dx, nx);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    REQUIRE(c, fmi3GetEventIndicators);
    ARRAY(c, fmi3GetEventIndicators, z, nz);
    return (fmi3Status)instance_get_event_indicators(INST(c), nz);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    REQUIRE(c, fmi3GetContinuousStates);
    ARRAY(c, fmi3GetContinuousStates, x, nx);
    return (fmi3Status)instance_get_states(INST(c), x, nx);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nx) {
    REQUIRE(c, fmi3GetNominalsOfContinuousStates);
    ARRAY(c, fmi3GetNominalsOfContinuousStates, nominals, nx);
    return (fmi3Status)instance_get_nominals(INST(c), nominals, nx);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *nEventIndicators) {
    REQUIRE(c, fmi3GetNumberOfEventIndicators);
    NOT_NULL(c, fmi3GetNumberOfEventIndicators, nEventIndicators);
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *nContinuousStates) {
    REQUIRE(c, fmi3GetNumberOfContinuousStates);
    NOT_NULL(c, fmi3GetNumberOfContinuousStates, nContinuousStates);
    *nContinuousStates = N_STATES;
    return fmi3OK;
}

/* ------------------------------------------------------------ co-simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    REQUIRE(c, fmi3EnterStepMode);
    INST(c)->mode = MODE_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    UNSUPPORTED(c);
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, fmi3DoStep);
    NOT_NULL(c, fmi3DoStep, eventHandlingNeeded);
    NOT_NULL(c, fmi3DoStep, terminateSimulation);
    NOT_NULL(c, fmi3DoStep, earlyReturn);
    NOT_NULL(c, fmi3DoStep, lastSuccessfulTime);
    fmi3Status s = (fmi3Status)instance_do_step(INST(c), currentCommunicationPoint,
                                                communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = INST(c)->ended && s < fmi3Discard;
    /* the step ended where the model ended the simulation, before its end */
    *earlyReturn = *terminateSimulation &&
                   INST(c)->m.time < currentCommunicationPoint + communicationStepSize;
    *lastSuccessfulTime = INST(c)->m.time;
    return s;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    UNSUPPORTED(c);
}
