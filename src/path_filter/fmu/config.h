/* PathFilter: the caster-aware feed-forward filter of the paper, §3 (design note §7). */
#ifndef PATH_FILTER_CONFIG_H
#define PATH_FILTER_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDENTIFIER "PathFilter"
#define INSTANTIATION_TOKEN "{0c7b5f0e-8a43-4a4f-b6a1-3d2f1e9c7a10}"

/* Real value references, in modelDescription.xml order. */
enum {
    VR_V_DES = 0, VR_W_DES,                       /* inputs */
    VR_V_FIL, VR_W_FIL, VR_PHI_HAT, VR_W_HAT,     /* outputs (the last two: estimator states) */
    VR_PHI_DES, VR_WC_DES, VR_DPHI, VR_K, VR_PHI_FIL, /* locals, for diagnostics */
    VR_X_C, VR_Y_C, VR_R_C, VR_TRAIL_C, VR_W_MAX, VR_T_PHI, VR_T_W,
    VR_PHI_HAT_INIT, VR_W_HAT_INIT, VR_H_INT, VR_V_EPS, /* parameters */
    N_REALS
};
#define N_INTEGERS 0
#define N_BOOLEANS 0
#define N_STATES 0

typedef struct {
    double r[N_REALS];
    int32_t i[1];
    bool b[1];
} ModelData;

#endif
