/*
 * PathFilter (design note §7): keeps the vehicle moving the way the
 * representative caster points, then blends into the commanded motion, so
 * that the casters never have to break free from standstill.
 *
 *   eval():     desired caster state of the command (trail-free or exact),
 *               dphi = wrapped angle error (eq. 10), k = min(1, |w_hat/w_max|)
 *               (eq. 12), phi_fil = phi_hat + k dphi (eq. 11), and back to
 *               body motion with the inverse caster map.
 *   advance():  the two first-order estimators, discretised exactly
 *               (a = -expm1(-dt/T)), phi_hat towards phi_fil, w_hat towards wC_des.
 *
 * The order of operations is that of the Python reference
 * (path_filter.reference and as_core.kinematics): the two agree to 1e-12.
 */
#include <math.h>

#include "caster_kinematics.h" /* as_core's: the plant's kinematics too */
#include "model.h"

#define TIE_TOLERANCE 1e-9

void model_set_start_values(ModelInstance *m) {
    double *r = m->data.r;
    for (int k = 0; k < N_REALS; k++) r[k] = 0.0;
    r[VR_X_C] = 0.40;
    r[VR_Y_C] = -0.25;
    r[VR_R_C] = 0.05;
    r[VR_TRAIL_C] = 0.0;
    r[VR_W_MAX] = 100.0;
    r[VR_T_PHI] = 0.01;
    r[VR_T_W] = 0.01;
    r[VR_PHI_HAT_INIT] = 0.0;
    r[VR_W_HAT_INIT] = 0.0;
    r[VR_H_INT] = 0.001;
    r[VR_V_EPS] = 1e-6;
}

bool model_is_input(unsigned int vr) { return vr == VR_V_DES || vr == VR_W_DES; }

/* One parameter rule: the parameter, its value and the allowed range are logged. */
static bool require(ModelInstance *m, bool ok, int vr, const char *name, const char *range) {
    return model_check_parameter(m, ok, name, m->data.r[vr], range);
}

ModelStatus model_exit_initialization(ModelInstance *m) {
    const double *r = m->data.r;
    bool ok = require(m, r[VR_TRAIL_C] >= 0.0, VR_TRAIL_C, "trail_c", "it must be >= 0 m");
    ok = require(m, fabs(r[VR_X_C]) > r[VR_TRAIL_C], VR_X_C, "x_c",
                 "|x_c| must exceed trail_c (a caster on the driven axle cannot represent w)") && ok;
    ok = require(m, r[VR_R_C] > 0.0, VR_R_C, "r_c", "it must be > 0 m") && ok;
    ok = require(m, r[VR_W_MAX] > 0.0, VR_W_MAX, "w_max", "it must be > 0 rad/s") && ok;
    ok = require(m, r[VR_T_PHI] > 0.0, VR_T_PHI, "T_phi", "it must be > 0 s") && ok;
    ok = require(m, r[VR_T_W] > 0.0, VR_T_W, "T_w", "it must be > 0 s") && ok;
    ok = require(m, r[VR_H_INT] > 0.0, VR_H_INT, "h_int", "it must be > 0 s") && ok;
    ok = require(m, r[VR_V_EPS] >= 0.0, VR_V_EPS, "v_eps", "it must be >= 0 m/s") && ok;
    if (!ok) return MODEL_ERROR;
    m->data.r[VR_PHI_HAT] = wrap_angle(r[VR_PHI_HAT_INIT]);
    m->data.r[VR_W_HAT] = r[VR_W_HAT_INIT];
    return MODEL_OK;
}

/* Outputs from the estimator states and the inputs; no state changes. */
void model_calculate_values(ModelInstance *m) {
    double *r = m->data.r;
    const double x_c = r[VR_X_C], y_c = r[VR_Y_C], r_c = r[VR_R_C], trail = r[VR_TRAIL_C];
    const double v_des = r[VR_V_DES], w_des = r[VR_W_DES], phi_hat = r[VR_PHI_HAT];

    /* "Get desired caster wheel state"; at standstill the last orientation holds. */
    double phi_des, wc_des;
    caster_steady_state(v_des, w_des, x_c, y_c, r_c, trail, r[VR_V_EPS], phi_hat, &phi_des, &wc_des);

    /* Eq. (10): the angle error wrapped to [-pi, pi), the +-pi tie to -pi. */
    const double delta = phi_des - phi_hat + AS_PI;
    double dphi = delta - AS_TWO_PI * floor(delta / AS_TWO_PI) - AS_PI;
    if (dphi >= AS_PI - TIE_TOLERANCE) dphi = -AS_PI;
    /* Eq. (12) and (11). */
    const double k = fmin(1.0, fabs(r[VR_W_HAT] / r[VR_W_MAX]));
    const double phi_fil = phi_hat + k * dphi;

    /* "Get filtered AS state": the inverse caster map. */
    body_motion_from_caster(phi_fil, wc_des, x_c, y_c, r_c, trail, &r[VR_V_FIL], &r[VR_W_FIL]);
    r[VR_PHI_DES] = phi_des;
    r[VR_WC_DES] = wc_des;
    r[VR_DPHI] = dphi;
    r[VR_K] = k;
    r[VR_PHI_FIL] = phi_fil;
}

/* The estimators over dt with the inputs held. */
static void advance(ModelInstance *m, double dt) {
    double *r = m->data.r;
    model_calculate_values(m);
    const double a_phi = -expm1(-dt / r[VR_T_PHI]);
    const double a_w = -expm1(-dt / r[VR_T_W]);
    /* phi_fil - phi_hat = k dphi, formed unwrapped: no 2 pi glitch. */
    r[VR_PHI_HAT] = wrap_angle(r[VR_PHI_HAT] + a_phi * (r[VR_K] * r[VR_DPHI]));
    r[VR_W_HAT] = r[VR_W_HAT] + a_w * (r[VR_WC_DES] - r[VR_W_HAT]);
}

/* Any communication step, in internal steps of h_int and a shorter rest:
   one step of 10 ms equals ten of 1 ms bit for bit. */
ModelStatus model_do_step(ModelInstance *m, double h) {
    const double h_int = m->data.r[VR_H_INT];
    const long n = (long)floor(h / h_int + 1e-9);
    for (long k = 0; k < n; k++) advance(m, h_int);
    const double rest = h - (double)n * h_int;
    if (rest > 1e-12) advance(m, rest);
    return MODEL_OK;
}
