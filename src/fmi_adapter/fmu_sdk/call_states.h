/*
 * call_states.h: in which modes each FMI function may be called, as ONE
 * table for both wrappers (the way the Modelica Reference FMUs keep theirs):
 * a bitmask of modes per function, checked by instance_require() at the top
 * of the function. A call outside its modes returns fmi2Error/fmi3Error and
 * logs "<function> must not be called in <mode>" through the logger.
 *
 * The modes are those of instance.h; the FMI 2.0 co-simulation states
 * stepComplete/stepFailed map onto MODE_STEP. Read from the standards'
 * state machines (FMI 2.0.4 section 4.2.4 and 3.2.3, FMI 3.0 section 4.2 and
 * 3.2). One deliberate leniency: terminate is accepted in the error mode too,
 * so that an importer can end an FMU whose step failed before freeing it.
 */
#ifndef FMU_SDK_CALL_STATES_H
#define FMU_SDK_CALL_STATES_H

#include "instance.h"

#define M_INST MODE_BIT(MODE_INSTANTIATED)
#define M_INIT MODE_BIT(MODE_INITIALIZATION)
#define M_STEP MODE_BIT(MODE_STEP)
#define M_EVNT MODE_BIT(MODE_EVENT)
#define M_CONT MODE_BIT(MODE_CONTINUOUS_TIME)
#define M_TERM MODE_BIT(MODE_TERMINATED)
#define M_ERR  MODE_BIT(MODE_ERROR)
#define M_ALL  (M_INST | M_INIT | M_STEP | M_EVNT | M_CONT | M_TERM | M_ERR)
/* where values may be read (not before initialisation: nothing is computed) */
#define M_GET  (M_INIT | M_STEP | M_EVNT | M_CONT | M_TERM | M_ERR)
/* where values may be written (after initialisation only inputs: instance.c) */
#define M_SET  (M_INST | M_INIT | M_STEP | M_EVNT | M_CONT)
/* model exchange: where states, derivatives and indicators may be read */
#define M_MEGET (M_INIT | M_EVNT | M_CONT | M_TERM | M_ERR)

/* ---------------------------------------------------------------- FMI 2.0 */
#define MASK_fmi2SetDebugLogging                 M_ALL
#define MASK_fmi2SetupExperiment                 M_INST
#define MASK_fmi2EnterInitializationMode         M_INST
#define MASK_fmi2ExitInitializationMode          M_INIT
#define MASK_fmi2Terminate                       (M_STEP | M_EVNT | M_CONT | M_ERR)
#define MASK_fmi2Reset                           M_ALL
#define MASK_fmi2GetReal                         M_GET
#define MASK_fmi2GetInteger                      M_GET
#define MASK_fmi2GetBoolean                      M_GET
#define MASK_fmi2GetString                       M_GET
#define MASK_fmi2SetReal                         M_SET
#define MASK_fmi2SetInteger                      M_SET
#define MASK_fmi2SetBoolean                      M_SET
#define MASK_fmi2SetString                       M_SET
#define MASK_fmi2GetFMUstate                     M_ALL
#define MASK_fmi2SetFMUstate                     M_ALL
#define MASK_fmi2FreeFMUstate                    M_ALL
#define MASK_fmi2SerializedFMUstateSize          M_ALL
#define MASK_fmi2SerializeFMUstate               M_ALL
#define MASK_fmi2DeSerializeFMUstate             M_ALL
#define MASK_fmi2DoStep                          M_STEP
#define MASK_fmi2GetRealStatus                   (M_STEP | M_TERM | M_ERR)
#define MASK_fmi2GetBooleanStatus                (M_STEP | M_TERM | M_ERR)
#define MASK_fmi2EnterEventMode                  (M_EVNT | M_CONT)
#define MASK_fmi2NewDiscreteStates               M_EVNT
#define MASK_fmi2EnterContinuousTimeMode         M_EVNT
#define MASK_fmi2CompletedIntegratorStep         M_CONT
#define MASK_fmi2SetTime                         (M_EVNT | M_CONT)
#define MASK_fmi2SetContinuousStates             (M_EVNT | M_CONT)
#define MASK_fmi2GetDerivatives                  M_MEGET
#define MASK_fmi2GetEventIndicators              M_MEGET
#define MASK_fmi2GetContinuousStates             M_MEGET
#define MASK_fmi2GetNominalsOfContinuousStates   (M_INST | M_MEGET)

/* ---------------------------------------------------------------- FMI 3.0 */
#define MASK_fmi3SetDebugLogging                 M_ALL
#define MASK_fmi3EnterInitializationMode         M_INST
#define MASK_fmi3ExitInitializationMode          M_INIT
#define MASK_fmi3EnterEventMode                  (M_EVNT | M_CONT)
#define MASK_fmi3Terminate                       (M_STEP | M_EVNT | M_CONT | M_ERR)
#define MASK_fmi3Reset                           M_ALL
#define MASK_fmi3GetFloat64                      M_GET
#define MASK_fmi3GetInt32                        M_GET
#define MASK_fmi3GetBoolean                      M_GET
#define MASK_fmi3SetFloat64                      M_SET
#define MASK_fmi3SetInt32                        M_SET
#define MASK_fmi3SetBoolean                      M_SET
/* the types the SDK's models have no variables of */
#define MASK_fmi3GetFloat32 M_GET
#define MASK_fmi3SetFloat32 M_SET
#define MASK_fmi3GetInt8    M_GET
#define MASK_fmi3SetInt8    M_SET
#define MASK_fmi3GetUInt8   M_GET
#define MASK_fmi3SetUInt8   M_SET
#define MASK_fmi3GetInt16   M_GET
#define MASK_fmi3SetInt16   M_SET
#define MASK_fmi3GetUInt16  M_GET
#define MASK_fmi3SetUInt16  M_SET
#define MASK_fmi3GetUInt32  M_GET
#define MASK_fmi3SetUInt32  M_SET
#define MASK_fmi3GetInt64   M_GET
#define MASK_fmi3SetInt64   M_SET
#define MASK_fmi3GetUInt64  M_GET
#define MASK_fmi3SetUInt64  M_SET
#define MASK_fmi3GetString  M_GET
#define MASK_fmi3SetString  M_SET
#define MASK_fmi3GetBinary  M_GET
#define MASK_fmi3SetBinary  M_SET
#define MASK_fmi3GetClock   M_GET
#define MASK_fmi3SetClock   M_SET
#define MASK_fmi3GetFMUState                     M_ALL
#define MASK_fmi3SetFMUState                     M_ALL
#define MASK_fmi3FreeFMUState                    M_ALL
#define MASK_fmi3SerializedFMUStateSize          M_ALL
#define MASK_fmi3SerializeFMUState               M_ALL
#define MASK_fmi3DeserializeFMUState             M_ALL
#define MASK_fmi3EvaluateDiscreteStates          (M_EVNT | M_CONT)
#define MASK_fmi3UpdateDiscreteStates            M_EVNT
#define MASK_fmi3EnterContinuousTimeMode         M_EVNT
#define MASK_fmi3CompletedIntegratorStep         M_CONT
#define MASK_fmi3SetTime                         (M_EVNT | M_CONT)
#define MASK_fmi3SetContinuousStates             (M_EVNT | M_CONT)
#define MASK_fmi3GetContinuousStateDerivatives   M_MEGET
#define MASK_fmi3GetEventIndicators              M_MEGET
#define MASK_fmi3GetContinuousStates             M_MEGET
#define MASK_fmi3GetNominalsOfContinuousStates   (M_INST | M_MEGET)
#define MASK_fmi3GetNumberOfEventIndicators      M_ALL
#define MASK_fmi3GetNumberOfContinuousStates     M_ALL
#define MASK_fmi3EnterStepMode                   (M_EVNT | M_STEP)
#define MASK_fmi3DoStep                          M_STEP

/* The check every wrapper function starts with: the instance exists and is in
   one of the function's modes; else the function returns `error` (logged,
   when there is an instance to log through). */
#define REQUIRE_STATE(c, fn, error) do { \
        if (!(c) || instance_require(INST(c), #fn, MASK_##fn) != MODEL_OK) return (error); \
    } while (0)

/* A pointer argument that must not be NULL (an array only when it has elements). */
#define REQUIRE_POINTER(c, fn, p, error) do { \
        if (!(p)) return (instance_null_argument(INST(c), #fn, #p), (error)); \
    } while (0)
#define REQUIRE_ARRAY(c, fn, p, n, error) do { \
        if ((n) > 0 && !(p)) return (instance_null_argument(INST(c), #fn, #p), (error)); \
    } while (0)

#endif
