/*
 * plant_run.h: a run of the vehicle model, the one way both of its faces step
 * it: as_sim.Plant (through ctypes) and DevKitPlant.fmu (fmu/model.c).
 *
 * plant_step (plant.h) is one step with the micro-slip noise xi given by the
 * caller. A run adds what a caller would otherwise have to repeat: the seeded
 * noise of design note §3.5 (i.i.d. N(0, sigma_rel^2) per caster, LF, RF, LB,
 * RB in that order, held for tau_xi), the step count that times it, and the
 * start state (at rest, every caster at one angle, the normal forces of it).
 * Being one C source, the two faces give the same numbers bit for bit.
 *
 * The run also holds what the engine driver reports of the motor current:
 * I_rep, a first-order low-pass (time constant tau_I) of the controller's
 * current I = T/K_I (plant.h's PlantState.I, which the model's physics and
 * its acceptance figures are about). A real driver filters the current it
 * samples for its reports so that a report rate of 100 Hz does not alias the
 * current's content above 50 Hz (a torque-limit plateau of a few ms between
 * two reports). The discretisation is the exact one for the current held over
 * each step (zero-order hold, which is how the step applies its torque):
 *   I_rep(t + h) = e^(-h/tau_I) I_rep(t) + (1 - e^(-h/tau_I)) I(step),
 * so that a step of I reaches I_rep = I (1 - e^(-t/tau_I)) at every step time
 * t whatever h is: the filter adds no dependence on h of its own. tau_I = 0
 * copies I, bit for bit.
 *
 * The generator: xoshiro256** (Blackman and Vigna), its state filled from
 * the seed by SplitMix64; normals by Marsaglia's polar method, two per pair
 * of uniforms in (-1, 1) with 53-bit resolution. No global state, no
 * pointers: a PlantRun is copied as a whole (the FMU's saved state).
 */
#ifndef AS_SIM_PLANT_RUN_H
#define AS_SIM_PLANT_RUN_H

#include <stdint.h>

#include "plant.h"

typedef struct {
    PlantState state;
    uint64_t rng[4];         /* xoshiro256** state */
    double sigma_rel;        /* relative micro-slip noise; 0: none */
    int64_t noise_every;     /* steps between two draws: max(1, round(tau_xi / h)) */
    int64_t steps;           /* steps taken (a draw is due at every multiple of noise_every) */
    /* appended: the engine driver's reported current (see above) */
    double I_rep[2];         /* reported motor currents L, R, A */
    double rep_keep;         /* e^(-h/tau_I): 0 for tau_I = 0 (I_rep = I) */
    double rep_gain;         /* 1 - e^(-h/tau_I), from expm1 (exact for small h/tau_I) */
} PlantRun;

/* A run at rest at time 0 with every caster at `caster_angle` (I_rep = 0),
   its reported current filtered with time constant tau_I (s, >= 0): PLANT_OK,
   or PLANT_NO_SUPPORT when the supports cannot carry the centre of gravity
   (the run is still initialised; its normal forces are NaN). */
int plant_run_init(PlantRun *run, const PlantParams *p, double sigma_rel, double tau_xi,
                   double tau_I, uint64_t seed, double caster_angle);

/* One step h (plant_step's command modes and return codes), with the noise
   drawn first when it is due and the reported current updated after a step
   that succeeded (on an error it is left as it was, as the state is). */
int plant_run_step(const PlantParams *p, PlantRun *run, int command_mode, double a, double b);

/* What the engine driver's encoders measure: the motor speeds (L, R)
   referred to the wheel (the wheel speeds with rigid drive trains), and the
   body motion (v, w) they give (§2.1, paper §5.1). One home for the C faces
   (mil_loop.c, fmu/model.c); as_sim.Plant.motor_speeds is its Python face. */
void plant_motor_speeds(const PlantParams *p, const PlantState *s, double *left, double *right);
void plant_measured_motion(const PlantParams *p, const PlantState *s, double *v, double *w);

/* The next two standard normal deviates of the run's generator (for tests:
   the draws of a step are sigma_rel times two such pairs, LF RF then LB RB). */
void plant_run_normal_pair(PlantRun *run, double *z0, double *z1);

#endif
