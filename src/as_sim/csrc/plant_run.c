/* plant_run.c: see plant_run.h. */
#include <math.h>
#include <string.h>

#include "caster_kinematics.h" /* as_core's: body_motion_from_wheels */
#include "plant_run.h"

static uint64_t splitmix64(uint64_t *x) {
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static uint64_t next_u64(uint64_t s[4]) {
    const uint64_t result = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

/* uniform in (-1, 1) on a grid of 2^-52, never exactly -1 */
static double next_symmetric(uint64_t s[4]) {
    return (double)(int64_t)(next_u64(s) >> 11) * 0x1.0p-52 - 1.0;
}

void plant_run_normal_pair(PlantRun *run, double *z0, double *z1) {
    for (;;) { /* Marsaglia's polar method: about 1.27 pairs of uniforms per pair */
        const double u = next_symmetric(run->rng), v = next_symmetric(run->rng);
        const double q = u * u + v * v;
        if (q > 0.0 && q < 1.0) {
            const double f = sqrt(-2.0 * log(q) / q);
            *z0 = u * f;
            *z1 = v * f;
            return;
        }
    }
}

int plant_run_init(PlantRun *run, const PlantParams *p, double sigma_rel, double tau_xi,
                   double tau_I, uint64_t seed, double caster_angle) {
    memset(run, 0, sizeof *run);
    uint64_t x = seed;
    for (int k = 0; k < 4; k++) run->rng[k] = splitmix64(&x);
    run->sigma_rel = sigma_rel;
    /* round half to even, as Python's round() */
    const double every = nearbyint(tau_xi / p->h);
    run->noise_every = every >= 1.0 ? (int64_t)every : 1;
    if (tau_I > 0.0) {
        run->rep_keep = exp(-p->h / tau_I);
        run->rep_gain = -expm1(-p->h / tau_I);
    } /* else 0, 0 (memset): plant_run_step copies I */
    for (int i = 0; i < N_CASTERS; i++) run->state.phi[i] = caster_angle;
    return plant_normal_forces(p, run->state.phi, run->state.F_N) ? PLANT_OK : PLANT_NO_SUPPORT;
}

int plant_run_step(const PlantParams *p, PlantRun *run, int command_mode, double a, double b) {
    if (run->steps % run->noise_every == 0) {
        double *xi = run->state.xi;
        if (run->sigma_rel > 0.0) {
            for (int i = 0; i < N_CASTERS; i += 2) {
                plant_run_normal_pair(run, &xi[i], &xi[i + 1]);
                xi[i] *= run->sigma_rel;
                xi[i + 1] *= run->sigma_rel;
            }
        } else {
            for (int i = 0; i < N_CASTERS; i++) xi[i] = 0.0;
        }
    }
    run->steps++;
    const int status = plant_step(p, &run->state, command_mode, a, b);
    if (status != PLANT_OK) return status;
    const double *I = run->state.I;
    for (int side = 0; side < 2; side++) {
        if (run->rep_keep == 0.0) run->I_rep[side] = I[side];
        else run->I_rep[side] = run->rep_keep * run->I_rep[side] + run->rep_gain * I[side];
    }
    return PLANT_OK;
}

void plant_motor_speeds(const PlantParams *p, const PlantState *s, double *left, double *right) {
    const double *speed = p->compliance ? s->Omega_m : s->Omega;
    *left = speed[0];
    *right = speed[1];
}

void plant_measured_motion(const PlantParams *p, const PlantState *s, double *v, double *w) {
    double left, right;
    plant_motor_speeds(p, s, &left, &right);
    body_motion_from_wheels(left, right, p->gauge, p->r_w, v, w);
}
