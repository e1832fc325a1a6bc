/*
 * mil_loop.h: the model-in-the-loop co-simulation of as_mil.mil in one C
 * loop: the command, the Path Filter FMU (its own FMI 2.0 functions, called
 * through pointers the importer hands over), the engine driver and the
 * vehicle, step after step, recording every state.
 *
 * The per-step order is that of design note §7.5, and of as_mil.mil's Python
 * loop, which the tests hold this one equal to bit for bit:
 *   every `measured_every` steps: the filter gets the measured motion of the
 *   last sample (one sample late, as a DevKit's engine data arrive), and this
 *   step's measurement becomes the next sample (with `measured_now`: this
 *   step's, as the DevKit launch's lockstep hands its engine data over);
 *   every `hold_every` steps (each step for 0 or 1): filter inputs <-
 *   command(t_k); (v, w) <- filter outputs, held until the next command (the
 *   launch's filter answers each command of the 100 Hz commander once);
 *   plant step; filter doStep(t_k, h).
 * The vehicle steps as a PlantRun (plant_run.h), whose own generator draws
 * the micro-slip noise, as it does under as_sim.Plant.step and in
 * DevKitPlant.fmu. The Python side (as_mil.mil, as_mil.filters) loads and
 * initialises the FMU and reports what failed.
 */
#ifndef AS_SIM_MIL_LOOP_H
#define AS_SIM_MIL_LOOP_H

#include <stddef.h>

#include "plant_run.h"

/* fmi2SetReal, fmi2GetReal and fmi2DoStep as fmi2FunctionTypes.h types them
   (fmi2Component, fmi2ValueReference = unsigned int, fmi2Real = double,
   fmi2Boolean = int, fmi2Status = int). */
typedef int (*MilSetReal)(void *component, const unsigned int vr[], size_t nvr,
                          const double value[]);
typedef int (*MilGetReal)(void *component, const unsigned int vr[], size_t nvr, double value[]);
typedef int (*MilDoStep)(void *component, double t, double h, int no_set_prior_state);

typedef struct {
    void *component;
    MilSetReal set_real;
    MilGetReal get_real;
    MilDoStep do_step;
    unsigned int vr_command[2];   /* v_des, w_des */
    unsigned int vr_output[2];    /* v_fil, w_fil */
    unsigned int vr_measured[2];  /* v_meas, w_meas (used when measured_every > 0) */
    long measured_every;          /* steps between measured samples; 0: none fed */
    double start_time;            /* the FMU's time at step 0 */
    double pending[2];            /* the measured sample the filter gets next (in, out) */
    int status;                   /* out: the failing call's fmi2Status */
    int call;                     /* out: which call failed (MIL_CALL_...) */
    long hold_every;              /* steps between two commands to the filter, whose
                                     output is held in between (<= 1: every step) */
    int measured_now;             /* 1: the filter gets this step's measurement (as the
                                     launch's lockstep hands it over); 0: the last one */
    double held[2];               /* the filter's output held since the last command */
} MilFilter;

#define MIL_CALL_SET_MEASURED 1
#define MIL_CALL_SET_COMMAND 2
#define MIL_CALL_GET_OUTPUT 3
#define MIL_CALL_DO_STEP 4

/* What mil_run returns besides plant_step's codes. */
#define MIL_FILTER_FAILED 10  /* a call of the FMU returned fmi2Discard or worse */

/*
 * Runs the next n steps of `run` (global step numbers run->steps on: step k
 * ends at (k + 1) h). command: 2 n values, (v, w) of each step; filter: NULL
 * for none. After each step the state goes to record[k] and what reached the
 * engine driver to sent[2k], sent[2k + 1], and (when `reported` is not NULL)
 * the currents the engine driver reports (run->I_rep) to reported[2k],
 * reported[2k + 1]. *done is the number of steps
 * completed: all n, or those before the step that failed (its state left as
 * it was, but for the noise plant_run_step drew for it).
 */
int mil_run(const PlantParams *p, PlantRun *run, long n, const double *command,
            MilFilter *filter, PlantState *record, double *sent, double *reported,
            long *done);

#endif
