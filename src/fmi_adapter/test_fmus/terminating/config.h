/* Terminating: asks the importer to end the simulation at t_end. */
#ifndef TERMINATING_CONFIG_H
#define TERMINATING_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDENTIFIER "Terminating"
#define INSTANTIATION_TOKEN "{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0004}"

/* Real value references. */
enum { VR_U = 0, VR_Y = 1, VR_T_END = 2, VR_ELAPSED = 3, N_REALS = 4 };
/* Integer: the number of doStep calls. */
#define N_INTEGERS 1
#define VR_STEPS (1000u + 0u)
#define N_BOOLEANS 0
#define N_STATES 0

typedef struct {
    double r[N_REALS];
    int32_t i[N_INTEGERS];
    bool b[1]; /* none used: C has no arrays of zero length */
} ModelData;

#endif
