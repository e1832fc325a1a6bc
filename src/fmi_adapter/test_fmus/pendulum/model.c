/*
 * DampedPendulum: m l^2 theta'' = -m g l sin(theta) - c theta' + tau.
 * Model exchange exposes the two states to the importer's integrator; in
 * co-simulation the FMU integrates itself with classical Runge-Kutta at the
 * internal step h_int (the last sub-step shortened to land on the
 * communication point).
 */
#include <math.h>

#include "model.h"

void model_set_start_values(ModelInstance *m) {
    double *r = m->data.r;
    r[VR_THETA_START] = 0.5;
    r[VR_OMEGA_START] = 0.0;
    r[VR_THETA] = r[VR_THETA_START];
    r[VR_OMEGA] = r[VR_OMEGA_START];
    r[VR_TAU] = 0.0;
    r[VR_L] = 1.0;
    r[VR_M] = 1.0;
    r[VR_G] = 9.81;
    r[VR_DAMPING] = 0.5;
    r[VR_H_INT] = 1e-3;
    r[VR_DER_THETA] = 0.0;
    r[VR_DER_OMEGA] = 0.0;
}

bool model_is_input(unsigned int vr) { return vr == VR_TAU; }

static bool positive(ModelInstance *m, int vr, const char *name) {
    return model_check_parameter(m, m->data.r[vr] > 0.0, name, m->data.r[vr], "it must be > 0");
}

ModelStatus model_exit_initialization(ModelInstance *m) {
    if (!positive(m, VR_L, "l") || !positive(m, VR_M, "m") || !positive(m, VR_H_INT, "h_int"))
        return MODEL_ERROR;
    if (!model_check_parameter(m, m->data.r[VR_DAMPING] >= 0.0, "c", m->data.r[VR_DAMPING],
                               "it must be >= 0"))
        return MODEL_ERROR;
    m->data.r[VR_THETA] = m->data.r[VR_THETA_START];
    m->data.r[VR_OMEGA] = m->data.r[VR_OMEGA_START];
    return MODEL_OK;
}

static void derivatives(const double *r, double theta, double omega, double *dtheta,
                        double *domega) {
    double inertia = r[VR_M] * r[VR_L] * r[VR_L];
    *dtheta = omega;
    *domega = (-r[VR_M] * r[VR_G] * r[VR_L] * sin(theta) - r[VR_DAMPING] * omega + r[VR_TAU]) /
              inertia;
}

void model_calculate_values(ModelInstance *m) {
    double *r = m->data.r;
    derivatives(r, r[VR_THETA], r[VR_OMEGA], &r[VR_DER_THETA], &r[VR_DER_OMEGA]);
}

ModelStatus model_do_step(ModelInstance *m, double h) {
    double *r = m->data.r;
    double th = r[VR_THETA], om = r[VR_OMEGA];
    long n = (long)floor(h / r[VR_H_INT] + 1e-9);
    double rest = h - n * r[VR_H_INT];
    for (long k = 0; k <= n; k++) {
        double dt = k < n ? r[VR_H_INT] : rest;
        if (dt <= 1e-15) break;
        double k1t, k1o, k2t, k2o, k3t, k3o, k4t, k4o;
        derivatives(r, th, om, &k1t, &k1o);
        derivatives(r, th + 0.5 * dt * k1t, om + 0.5 * dt * k1o, &k2t, &k2o);
        derivatives(r, th + 0.5 * dt * k2t, om + 0.5 * dt * k2o, &k3t, &k3o);
        derivatives(r, th + dt * k3t, om + dt * k3o, &k4t, &k4o);
        th += dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
        om += dt / 6.0 * (k1o + 2.0 * k2o + 2.0 * k3o + k4o);
    }
    r[VR_THETA] = th;
    r[VR_OMEGA] = om;
    return MODEL_OK;
}

void model_get_states(const ModelInstance *m, double x[]) {
    x[0] = m->data.r[VR_THETA];
    x[1] = m->data.r[VR_OMEGA];
}

void model_set_states(ModelInstance *m, const double x[]) {
    m->data.r[VR_THETA] = x[0];
    m->data.r[VR_OMEGA] = x[1];
}

void model_get_derivatives(ModelInstance *m, double dx[]) {
    dx[0] = m->data.r[VR_DER_THETA];
    dx[1] = m->data.r[VR_DER_OMEGA];
}

void model_get_nominal_states(double x_nominal[]) {
    x_nominal[0] = 1.0;
    x_nominal[1] = 1.0;
}
