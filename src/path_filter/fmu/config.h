/* PathFilter: the caster-aware feed-forward filter of the paper, §3 (design note §7),
   and its feedback variant from the measured motion (estimator 1, paper §6). */
#ifndef PATH_FILTER_CONFIG_H
#define PATH_FILTER_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDENTIFIER "PathFilter"
#define INSTANTIATION_TOKEN "{0c7b5f0e-8a43-4a4f-b6a1-3d2f1e9c7a10}"

/* Real value references (the numbers of modelDescription.xml; the later
   additions come last, so that the paper's variables keep theirs). */
enum {
    VR_V_DES = 0, VR_W_DES,                       /* inputs */
    VR_V_FIL, VR_W_FIL, VR_PHI_HAT, VR_W_HAT,     /* outputs (the last two: estimator states) */
    VR_PHI_DES, VR_WC_DES, VR_DPHI, VR_K, VR_PHI_FIL, /* locals, for diagnostics */
    VR_X_C, VR_Y_C, VR_R_C, VR_TRAIL_C, VR_W_MAX, VR_T_PHI, VR_T_W,
    VR_PHI_HAT_INIT, VR_W_HAT_INIT, VR_H_INT, VR_V_EPS, /* parameters */
    VR_V_MEAS, VR_W_MEAS,                         /* inputs of estimator 1 */
    VR_V_TARGET, VR_W_TARGET, VR_YAW_DEBT,        /* locals (states) of estimator 1 */
    VR_MASS, VR_T_MAX, VR_TORQUE_SHARE, VR_R_W, VR_GAUGE, VR_K_Z,
    VR_LEAD_ANGLE, VR_FLIP_CURVATURE, VR_T_YAW,   /* parameters of estimator 1 */
    N_REALS
};
/* Integers, at INTEGER_VR_OFFSET + index. */
enum { IX_ESTIMATOR = 0, IX_REVERSAL, N_INTEGERS_ };
#define N_INTEGERS 2
#define N_BOOLEANS 0
#define N_STATES 0

typedef struct {
    double r[N_REALS];
    int32_t i[N_INTEGERS];
    bool b[1];
    int32_t reversal_state; /* the drive-through state; `reversal` (i[]) is the one eval()
                               found in force, which advance() commits */
} ModelData;

#endif
