/*
 * PathFilter (design note §7): keeps the vehicle moving the way the
 * representative caster points, then blends into the commanded motion, so
 * that the casters never have to break free from standstill.
 *
 * estimator 0, the paper's filter (bit for bit as before the option came):
 *   eval():     desired caster state of the command (trail-free or exact),
 *               dphi = wrapped angle error (eq. 10), k = min(1, |w_hat/w_max|)
 *               (eq. 12), phi_fil = phi_hat + k dphi (eq. 11), and back to
 *               body motion with the inverse caster map.
 *   advance():  the two first-order estimators, discretised exactly
 *               (a = -expm1(-dt/T)), phi_hat towards phi_fil, w_hat towards wC_des.
 *
 * estimator 1, the feedback filter (paper §6: "an estimator based on the
 * measured velocities of the driven wheels"):
 *   eval():     w_hat is the representative caster's rolling rate in the
 *               measured motion; the same blend gives the target, except
 *               when the command points within lead_angle of a half turn
 *               from the caster: then the command is driven through (the
 *               caster leads and flips by itself, which rolling makes cheap),
 *               with a small curvature that decides which way it flips.
 *               The yaw held back so far is caught up in T_yaw, as fast
 *               as the caster rolls (k).
 *   advance():  the output moves towards the target no faster than the
 *               acceleration budget allows (the wheel torques of that
 *               acceleration at `mass` within torque_share of T_max), and
 *               phi_hat follows the caster kinematics (design note §2.3)
 *               driven by the measured motion: phi' = w_lat/trail_c - w.
 *
 * The order of operations is that of the Python reference
 * (path_filter.reference and as_core.kinematics): the two agree to 1e-12.
 */
#include <math.h>

#include "caster_kinematics.h" /* as_core's: the plant's kinematics too */
#include "model.h"

#define TIE_TOLERANCE 1e-9
/* Within this of a half turn the drive-through flips the caster the way
   the tie rule turns it (phi_hat decreasing), whatever a small residual of
   the estimate says. */
#define FLIP_TIE 0.1
/* The estimator's Euler sub-steps: each moves the swivel point at most this
   share of the trail; at most MAX_SUBSTEPS of them per internal step. */
#define SUBSTEP_TRAVEL 0.1
#define MAX_SUBSTEPS 1000

enum { PAPER = 0, MEASURED = 1 };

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
    r[VR_MASS] = 250.0;
    r[VR_T_MAX] = 8.0;
    r[VR_TORQUE_SHARE] = 0.4;
    r[VR_R_W] = 0.1;
    r[VR_GAUGE] = 0.4;
    r[VR_K_Z] = 0.3;
    r[VR_LEAD_ANGLE] = 0.5;
    r[VR_FLIP_CURVATURE] = 0.04;
    r[VR_T_YAW] = 0.5;
    m->data.i[IX_ESTIMATOR] = PAPER;
    m->data.i[IX_REVERSAL] = 0;
    m->data.reversal_state = 0;
}

bool model_is_input(unsigned int vr) {
    return vr == VR_V_DES || vr == VR_W_DES || vr == VR_V_MEAS || vr == VR_W_MEAS;
}

/* One parameter rule: the parameter, its value and the allowed range are logged. */
static bool require(ModelInstance *m, bool ok, int vr, const char *name, const char *range) {
    return model_check_parameter(m, ok, name, m->data.r[vr], range);
}

ModelStatus model_exit_initialization(ModelInstance *m) {
    const double *r = m->data.r;
    const int32_t estimator = m->data.i[IX_ESTIMATOR];
    bool ok = require(m, r[VR_TRAIL_C] >= 0.0, VR_TRAIL_C, "trail_c", "it must be >= 0 m");
    ok = require(m, fabs(r[VR_X_C]) > r[VR_TRAIL_C], VR_X_C, "x_c",
                 "|x_c| must exceed trail_c (a caster on the driven axle cannot represent w)") && ok;
    ok = require(m, r[VR_R_C] > 0.0, VR_R_C, "r_c", "it must be > 0 m") && ok;
    ok = require(m, r[VR_W_MAX] > 0.0, VR_W_MAX, "w_max", "it must be > 0 rad/s") && ok;
    ok = require(m, r[VR_T_PHI] > 0.0, VR_T_PHI, "T_phi", "it must be > 0 s") && ok;
    ok = require(m, r[VR_T_W] > 0.0, VR_T_W, "T_w", "it must be > 0 s") && ok;
    ok = require(m, r[VR_H_INT] > 0.0, VR_H_INT, "h_int", "it must be > 0 s") && ok;
    ok = require(m, r[VR_V_EPS] >= 0.0, VR_V_EPS, "v_eps", "it must be >= 0 m/s") && ok;
    ok = model_check_parameter(m, estimator == PAPER || estimator == MEASURED, "estimator",
                               (double)estimator,
                               "it must be 0 (the paper's first-order lags) or 1 (the caster "
                               "kinematics driven by v_meas, w_meas)") && ok;
    ok = require(m, r[VR_MASS] > 0.0, VR_MASS, "mass", "it must be > 0 kg") && ok;
    ok = require(m, r[VR_T_MAX] > 0.0, VR_T_MAX, "T_max", "it must be > 0 N m") && ok;
    ok = require(m, r[VR_TORQUE_SHARE] > 0.0 && r[VR_TORQUE_SHARE] <= 1.0, VR_TORQUE_SHARE,
                 "torque_share", "it must be in (0, 1]") && ok;
    ok = require(m, r[VR_R_W] > 0.0, VR_R_W, "r_w", "it must be > 0 m") && ok;
    ok = require(m, r[VR_GAUGE] > 0.0, VR_GAUGE, "gauge", "it must be > 0 m") && ok;
    ok = require(m, r[VR_K_Z] >= 0.0, VR_K_Z, "k_z", "it must be >= 0 m") && ok;
    ok = require(m, r[VR_LEAD_ANGLE] > 0.0 && r[VR_LEAD_ANGLE] < AS_PI / 2.0, VR_LEAD_ANGLE,
                 "lead_angle", "it must be in (0, 1.5708) rad") && ok;
    ok = require(m, r[VR_FLIP_CURVATURE] >= 0.0, VR_FLIP_CURVATURE, "flip_curvature",
                 "it must be >= 0 rad/m") && ok;
    ok = require(m, r[VR_T_YAW] >= 0.0, VR_T_YAW, "T_yaw", "it must be >= 0 s") && ok;
    if (ok && estimator == MEASURED)
        ok = require(m, r[VR_TRAIL_C] > 0.0, VR_TRAIL_C, "trail_c",
                     "estimator 1 needs trail_c > 0 m (the caster kinematics divide by the trail)");
    if (!ok) return MODEL_ERROR;
    double *s = m->data.r;
    s[VR_PHI_HAT] = wrap_angle(r[VR_PHI_HAT_INIT]);
    s[VR_W_HAT] = r[VR_W_HAT_INIT];
    s[VR_V_FIL] = s[VR_W_FIL] = 0.0;
    s[VR_YAW_DEBT] = 0.0;
    m->data.i[IX_REVERSAL] = 0;
    m->data.reversal_state = 0;
    return MODEL_OK;
}

/* The drive-through state after `current` for this command (estimator 1):
   entered when the command points within lead_angle of a half turn from the
   caster, left when the caster is within lead_angle of it or the command stops. */
static int32_t next_reversal(int32_t current, double dphi, bool moving, double lead) {
    if (!moving) return 0;
    if (current == 0) {
        if (fabs(dphi) >= AS_PI - lead)
            return (dphi > 0.0 && fabs(dphi) < AS_PI - FLIP_TIE) ? 1 : -1;
        return 0;
    }
    if (fabs(dphi) <= lead) return 0;
    return current;
}

/* Estimator 1's target and diagnostics; the outputs are its shaped state. */
static void calculate_measured(ModelInstance *m, double phi_hat, double dphi) {
    double *r = m->data.r;
    const double x_c = r[VR_X_C], y_c = r[VR_Y_C], r_c = r[VR_R_C], trail = r[VR_TRAIL_C];
    double vsx, vsy;
    swivel_velocity(r[VR_V_MEAS], r[VR_W_MEAS], x_c, y_c, 0.0, &vsx, &vsy);
    const double cos_phi = cos(phi_hat), sin_phi = sin(phi_hat);
    r[VR_W_HAT] = (vsx * cos_phi + vsy * sin_phi) / r_c;
    const double k = fmin(1.0, fabs(r[VR_W_HAT] / r[VR_W_MAX]));
    const double phi_fil = phi_hat + k * dphi;
    const bool moving = r[VR_WC_DES] > 0.0;
    const int32_t reversal = next_reversal(m->data.reversal_state, dphi, moving,
                                           r[VR_LEAD_ANGLE]);
    double v_t, w_t;
    if (reversal != 0) {
        /* d(phi')/dw of a rolling caster at phi_hat: the seed's sign */
        const double lever = (x_c * cos_phi + y_c * sin_phi) / trail - 1.0;
        v_t = r[VR_V_DES];
        w_t = r[VR_W_DES] + (double)reversal * copysign(1.0, lever) * r[VR_FLIP_CURVATURE]
              * fabs(r[VR_V_DES]);
    } else {
        body_motion_from_caster(phi_fil, r[VR_WC_DES], x_c, y_c, r_c, trail, &v_t, &w_t);
    }
    /* paid back as fast as the caster rolls: a vehicle that does not move owes on */
    if (moving && r[VR_T_YAW] > 0.0) w_t = w_t + k * r[VR_YAW_DEBT] / r[VR_T_YAW];
    r[VR_K] = k;
    r[VR_PHI_FIL] = phi_fil;
    r[VR_V_TARGET] = v_t;
    r[VR_W_TARGET] = w_t;
    m->data.i[IX_REVERSAL] = reversal;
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
    r[VR_PHI_DES] = phi_des;
    r[VR_WC_DES] = wc_des;
    r[VR_DPHI] = dphi;
    if (m->data.i[IX_ESTIMATOR] == MEASURED) {
        calculate_measured(m, phi_hat, dphi);
        return;
    }
    /* Eq. (12) and (11). */
    const double k = fmin(1.0, fabs(r[VR_W_HAT] / r[VR_W_MAX]));
    const double phi_fil = phi_hat + k * dphi;

    /* "Get filtered AS state": the inverse caster map. */
    body_motion_from_caster(phi_fil, wc_des, x_c, y_c, r_c, trail, &r[VR_V_FIL], &r[VR_W_FIL]);
    r[VR_K] = k;
    r[VR_PHI_FIL] = phi_fil;
}

/* Estimator 1 over dt with the inputs held: the output within the
   acceleration budget, the yaw debt, the caster kinematics. */
static void advance_measured(ModelInstance *m, double dt) {
    double *r = m->data.r;
    m->data.reversal_state = m->data.i[IX_REVERSAL];
    /* The wheel torques an acceleration (a, alpha) needs at `mass`, the
       wheels' own inertia left out: T = A |a| + B |alpha| at the busier wheel. */
    const double a_coef = r[VR_R_W] * r[VR_MASS] / 2.0;
    const double b_coef = r[VR_R_W] * r[VR_MASS] * r[VR_K_Z] * r[VR_K_Z] / r[VR_GAUGE];
    const double dv = r[VR_V_TARGET] - r[VR_V_FIL];
    const double dw = r[VR_W_TARGET] - r[VR_W_FIL];
    const double need = a_coef * fabs(dv) + b_coef * fabs(dw);
    const double allowed = r[VR_TORQUE_SHARE] * r[VR_T_MAX] * dt;
    if (need > allowed) {
        const double scale = allowed / need;
        r[VR_V_FIL] = r[VR_V_FIL] + scale * dv;
        r[VR_W_FIL] = r[VR_W_FIL] + scale * dw;
    } else {
        r[VR_V_FIL] = r[VR_V_TARGET];
        r[VR_W_FIL] = r[VR_W_TARGET];
    }
    r[VR_YAW_DEBT] = r[VR_WC_DES] > 0.0 ? r[VR_YAW_DEBT] + dt * (r[VR_W_DES] - r[VR_W_FIL]) : 0.0;

    /* phi' = w_lat / trail - w of the measured motion (§2.3), in sub-steps
       short against the caster's own time constant trail / |v_S|. */
    const double trail = r[VR_TRAIL_C], w_meas = r[VR_W_MEAS];
    double vsx, vsy;
    swivel_velocity(r[VR_V_MEAS], w_meas, r[VR_X_C], r[VR_Y_C], 0.0, &vsx, &vsy);
    const double travel = (fabs(vsx) + fabs(vsy)) * dt / (SUBSTEP_TRAVEL * trail);
    const long n = travel >= (double)(MAX_SUBSTEPS - 1) ? MAX_SUBSTEPS : 1 + (long)floor(travel);
    const double h = dt / (double)n;
    double phi = r[VR_PHI_HAT];
    for (long j = 0; j < n; j++) {
        const double lateral = -vsx * sin(phi) + vsy * cos(phi);
        phi = phi + h * (lateral / trail - w_meas);
    }
    r[VR_PHI_HAT] = wrap_angle(phi);
}

/* The estimators over dt with the inputs held. */
static void advance(ModelInstance *m, double dt) {
    double *r = m->data.r;
    model_calculate_values(m);
    if (m->data.i[IX_ESTIMATOR] == MEASURED) {
        advance_measured(m, dt);
        return;
    }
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
