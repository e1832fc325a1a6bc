/*
 * model.h: the contract between one model file and the generic FMI wrappers
 * (fmi2_wrapper.c, fmi3_wrapper.c) of this small FMU SDK.
 *
 * A model is a C file plus a config.h that defines
 *   MODEL_IDENTIFIER, INSTANTIATION_TOKEN   names and GUID of modelDescription.xml
 *   N_REALS, N_INTEGERS, N_BOOLEANS         number of variables of each type
 *   N_STATES                                continuous states (0: co-simulation only)
 *   N_ENUMERATIONS (optional, default 0)    the first so many Integers are Enumerations,
 *                                           which the FMI 3.0 build reads and writes as
 *                                           Int64, as the standard says
 *   ModelData                               a flat struct (no pointers) with the
 *                                           arrays r[], i[], b[] and any extra state
 * Value references: Real k is k, Integer k is INTEGER_VR_OFFSET + k and Boolean k
 * is BOOLEAN_VR_OFFSET + k; TIME_VR reads the time. They are unique across types, as FMI 3.0 requires,
 * and the same numbers serve in the FMI 2.0 build.
 *
 * Because ModelData holds no pointers, an FMU state is a plain copy of it; the
 * wrappers get, set and serialise states without help from the model.
 */
#ifndef FMU_SDK_MODEL_H
#define FMU_SDK_MODEL_H

#include <stdbool.h>
#include <stdint.h>
#include <stddef.h>
#include "config.h"

#define INTEGER_VR_OFFSET 1000u
#define BOOLEAN_VR_OFFSET 2000u
/* The independent variable (time) that FMI 3.0 requires; read-only. */
#define TIME_VR 999u

typedef enum { MODEL_OK = 0, MODEL_WARNING = 1, MODEL_DISCARD = 2, MODEL_ERROR = 3 } ModelStatus;

typedef struct ModelInstance {
    double time;              /* current simulation time */
    double start_time;
    ModelData data;           /* everything a model keeps: copied as the FMU state */
    /* owned by the wrapper; never part of the FMU state */
    const void *wrapper;      /* the wrapper's own record of callbacks and modes */
} ModelInstance;

/* Implemented by the wrapper: log through the importer's callback. */
void model_log(const ModelInstance *m, ModelStatus status, const char *category,
               const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* Implemented by the SDK: a parameter rule for model_exit_initialization.
   Returns `ok`; when false, logs "parameter <name> = <value> is invalid: <allowed>". */
bool model_check_parameter(const ModelInstance *m, bool ok, const char *name, double value,
                           const char *allowed);

/* Implemented by the SDK: called from model_do_step, asks the importer to end
   the simulation at `time` (from the step's start to its end): the step ends
   there and the instance takes no more steps. FMI 2.0: fmi2DoStep returns
   fmi2Discard, fmi2GetBooleanStatus(fmi2Terminated) says true and
   fmi2GetRealStatus(fmi2LastSuccessfulTime) gives `time`; FMI 3.0: fmi3DoStep
   says terminateSimulation, with earlyReturn and lastSuccessfulTime = `time`
   when that is before the step's end. */
void model_end_simulation(ModelInstance *m, double time);

/* Implemented by each model. */
void        model_set_start_values(ModelInstance *m);   /* instantiate and reset */
ModelStatus model_exit_initialization(ModelInstance *m); /* check parameters, set states */
void        model_calculate_values(ModelInstance *m);    /* outputs from states and inputs */
ModelStatus model_do_step(ModelInstance *m, double h);   /* co-simulation: advance by h */
bool        model_is_input(unsigned int vr);             /* may an importer set it after init? */

#if N_STATES > 0
void model_get_states(const ModelInstance *m, double x[]);
void model_set_states(ModelInstance *m, const double x[]);
void model_get_derivatives(ModelInstance *m, double dx[]);
void model_get_nominal_states(double x_nominal[]);
#endif

#endif
