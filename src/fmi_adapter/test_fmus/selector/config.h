/* Selector: a gear selector, an Enumeration input that sets the sign of a
   Real pass-through; and a model that fails on purpose at a given time. */
#ifndef SELECTOR_CONFIG_H
#define SELECTOR_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDENTIFIER "Selector"
#define INSTANTIATION_TOKEN "{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0003}"

/* Real value references. */
enum { VR_X = 0, VR_Y = 1, VR_FAIL_AT = 2, N_REALS = 3 };
/* Integer: the gear in and out, both Enumerations of the type Gear (the
   first N_ENUMERATIONS Integers are: FMI 3.0 reads them as Int64). */
#define N_INTEGERS 2
#define N_ENUMERATIONS 2
#define VR_GEAR (1000u + 0u)
#define VR_GEAR_OUT (1000u + 1u)
enum { GEAR_REVERSE = 1, GEAR_NEUTRAL = 2, GEAR_DRIVE = 3 };
/* Boolean: whether the gear is Drive. */
#define N_BOOLEANS 1
#define VR_IN_DRIVE (2000u + 0u)
#define N_STATES 0

typedef struct {
    double r[N_REALS];
    int32_t i[N_INTEGERS];
    bool b[N_BOOLEANS];
} ModelData;

#endif
