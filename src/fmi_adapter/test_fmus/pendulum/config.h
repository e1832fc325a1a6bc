/* DampedPendulum: a pendulum with viscous damping and an external torque. */
#ifndef DAMPED_PENDULUM_CONFIG_H
#define DAMPED_PENDULUM_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDENTIFIER "DampedPendulum"
#define INSTANTIATION_TOKEN "{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0002}"

enum {
    VR_THETA = 0, VR_OMEGA, VR_TAU, VR_L, VR_M, VR_G, VR_DAMPING,
    VR_THETA_START, VR_OMEGA_START, VR_H_INT, VR_DER_THETA, VR_DER_OMEGA,
    N_REALS
};
#define N_INTEGERS 0
#define N_BOOLEANS 0
#define N_STATES 2

typedef struct {
    double r[N_REALS];
    int32_t i[1];
    bool b[1];
} ModelData;

#endif
