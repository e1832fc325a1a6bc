/*
 * caster_kinematics.h: the kinematics of the ActiveShuttle (design note §2)
 * in C, for the Path Filter FMU (path_filter/fmu/model.c) and the vehicle
 * model (as_sim/csrc/plant.c): one copy for both.
 *
 * The Python twin is as_core.kinematics; every function here has its name
 * and the same order of floating-point operations, so the two agree to the
 * last bit, but for CPython's own hypot, within a few units in the last place
 * (tests/path_filter/test_caster_kinematics_c.py holds them so).
 * Build without contractions (-ffp-contract=off; ISO C modes do so by
 * default): a fused multiply-add would break that.
 *
 * Frames: AS frame at the midpoint of the driven wheels, x forward, y left;
 * v forward speed, w yaw rate (CCW positive). A caster's angle phi is its
 * wheel's rolling direction relative to x; wC its rolling rate.
 *
 * Header-only (static inline): the FMU carries it in its sources/ folder, so
 * an importer can rebuild the FMU from them alone.
 */
#ifndef AS_CORE_CASTER_KINEMATICS_H
#define AS_CORE_CASTER_KINEMATICS_H

#include <math.h>

#define AS_PI 3.14159265358979323846
#define AS_TWO_PI (2.0 * AS_PI)

/* a wrapped to [-pi, pi), floor-based (fmod truncates towards zero). */
static inline double wrap_angle(double a) { return a - AS_TWO_PI * floor((a + AS_PI) / AS_TWO_PI); }

/* Driven-wheel spin rates (Omega_L, Omega_R) for body motion (v, w) (§2.1). */
static inline void wheel_speeds(double v, double w, double gauge, double r_w,
                                double *omega_l, double *omega_r) {
    const double half = 0.5 * gauge;
    *omega_l = (v - w * half) / r_w;
    *omega_r = (v + w * half) / r_w;
}

/* Body motion (v, w) from the driven-wheel spin rates, as the engine driver
   reports it (§2.1, paper §5.1). */
static inline void body_motion_from_wheels(double omega_l, double omega_r, double gauge,
                                           double r_w, double *v, double *w) {
    *v = r_w * (omega_r + omega_l) / 2.0;
    *w = r_w * (omega_r - omega_l) / gauge;
}

/* Velocity of the swivel point (x, y) of a body moving with (v, v_y, w) (§2.2). */
static inline void swivel_velocity(double v, double w, double x, double y, double v_y,
                                   double *vsx, double *vsy) {
    *vsx = v - w * y;
    *vsy = v_y + w * x;
}

/* The caster state (phi, wC) that motion (v, w) settles a caster at (x, y)
   into (§2.4): trail 0 is the paper's trail-free map, trail > 0 the exact
   steady state. At a swivel-point speed <= v_eps the caster stands still:
   phi_hold, wC = 0. phi is not wrapped. */
static inline void caster_steady_state(double v, double w, double x, double y, double r_c,
                                       double trail, double v_eps, double phi_hold,
                                       double *phi, double *w_c) {
    double vsx, vsy;
    swivel_velocity(v, w, x, y, 0.0, &vsx, &vsy);
    const double speed = hypot(vsx, vsy);
    if (speed <= v_eps) {
        *phi = phi_hold;
        *w_c = 0.0;
    } else if (trail == 0.0) {
        *phi = atan2(vsy, vsx);
        *w_c = speed / r_c;
    } else {
        double q = trail * w / speed;
        q = q < -1.0 ? -1.0 : (q > 1.0 ? 1.0 : q);
        const double lateral = trail * w;
        *phi = atan2(vsy, vsx) - asin(q);
        *w_c = sqrt(fmax(0.0, speed * speed - lateral * lateral)) / r_c;
    }
}

/* The body motion (v, w) whose steady state is the caster state (phi, wC)
   (§2.5); unique whenever |x| > trail. */
static inline void body_motion_from_caster(double phi, double w_c, double x, double y,
                                           double r_c, double trail, double *v, double *w) {
    const double v_s = r_c * w_c;
    const double cos_phi = cos(phi);
    const double d = x - trail * cos_phi;
    const double w_body = v_s * sin(phi) / d;
    *v = v_s * (x * cos_phi - trail) / d + w_body * y;
    *w = w_body;
}

#endif
