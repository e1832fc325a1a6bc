/* TransportDelay as the C++ fmi_adapter's own tests know it
 * (FMIAdapterTest.cpp on its test/fmu/TransportDelay.fmu): the model of
 * ../transport_delay built with this configuration and a model description
 * of the variables x, y and d alone, a delay of 2 s by default, a fixed
 * communication step of 1 ms and no start or stop time. The Integer
 * (steps) and Boolean (bypass) the model keeps are in no model description,
 * so no importer sees them. */
#ifndef TRANSPORT_DELAY_CONFIG_H
#define TRANSPORT_DELAY_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDENTIFIER "TransportDelay"
#define INSTANTIATION_TOKEN "{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0c99}"
#define DELAY_START 2.0

/* Real value references. */
enum { VR_X = 0, VR_Y = 1, VR_D = 2, N_REALS = 3 };
#define N_INTEGERS 1
#define VR_STEPS (1000u + 0u)
#define N_BOOLEANS 1
#define VR_BYPASS (2000u + 0u)
#define N_STATES 0

/* Input history: one sample per communication point. 2^16 samples hold a
   65 s delay at a 1 ms step; older samples are overwritten. */
#define HISTORY_CAPACITY 65536

typedef struct {
    double r[N_REALS];
    int32_t i[N_INTEGERS];
    bool b[N_BOOLEANS];
    double history_t[HISTORY_CAPACITY];
    double history_x[HISTORY_CAPACITY];
    uint32_t head;   /* index of the newest sample */
    uint32_t count;  /* samples held */
    bool overflow_reported;
} ModelData;

#endif
