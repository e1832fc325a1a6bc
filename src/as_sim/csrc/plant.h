/*
 * plant.h: one time step of the ActiveShuttle DevKit model (design note §3-4).
 *
 * Velocity-level implicit time stepping (Moreau-Jean) with projected
 * Gauss-Seidel over eight contact rows: four casters with bore friction and
 * a true stuck state, and the longitudinal and lateral rows of the two
 * driven wheels. PI engine driver with clamping anti-windup, torque limit at
 * the wheel, static normal forces of a plate on six springs.
 *
 * Two switches add what the rigid model leaves out (docs/compliance.md):
 * compliance = 1 puts an elastic drive train (twist spring-damper between
 * the motor's inertia and the wheel's) into every drive, condensed into the
 * wheel's row of the same implicit step; load_transfer = 1 shifts the
 * normal forces with the body's acceleration (CoG height z_G). Both 0 is
 * the rigid model of the design note, bit for bit.
 *
 * Called from Python (as_sim.plant) through ctypes: the structs below are
 * mirrored there field by field, in this order. Fields are only ever
 * appended, so that a library built from an older plant.h reads the same
 * prefix (tests/as_mil/test_compliance.py runs the rigid baseline so).
 * Plain C99, no global state.
 */
#ifndef AS_SIM_PLANT_H
#define AS_SIM_PLANT_H

#define N_CASTERS 4
#define N_ROWS 8        /* LF, RF, LB, RB, L-long, L-lat, R-long, R-lat */
#define N_SUPPORTS 6    /* L, R, LF, RF, LB, RB */

typedef struct {
    double m, k_z, x_G, y_G, f_D, g0;
    double gauge, r_w, J_w, b_w;
    double mu_A, mu_S, s_adh, v_adh_min, s_slide, v_slide_min;
    double T_max, K_p, K_i, N_g, k_t, I_0;
    double caster_x[N_CASTERS], caster_y[N_CASTERS];
    double r_c, trail, l_cp, w_cp, mu_bore, k_stic, lambda_lim;
    double h;
    int pgs_sweeps;
    double pgs_tolerance;
    /* appended: compliance (docs/compliance.md) */
    int compliance;                /* 0 rigid drive trains, 1 elastic */
    double J_motor;                /* reflected rotor inertia, part of J_w */
    double k_drive, c_drive;       /* drive-train twist stiffness, damping (at the wheel) */
    int load_transfer;             /* 0 static normal forces, 1 with inertial load transfer */
    double z_G;                    /* CoG height */
} PlantParams;

typedef struct {
    /* state */
    double t, X, Y, theta, Vx, Vy, omega;
    double Omega[2], iota[2], phi[N_CASTERS];
    int sliding[2];
    double p[N_ROWS];
    double xi[N_CASTERS];          /* held micro-slip noise, set by the caller */
    /* outputs of the last step */
    double u, v_y;                 /* body-frame velocity of the reference point */
    double T[2], I[2];             /* wheel torques and motor currents (L, R) */
    double w_c[N_CASTERS];         /* caster rolling rates */
    double T_bore[N_CASTERS];      /* bore torques (ground on caster, +z) */
    int mode[N_CASTERS];           /* -1, 0 (stuck), +1 */
    double F_N[N_SUPPORTS];        /* normal forces L, R, LF, RF, LB, RB */
    double slip[2];                /* driven-wheel combined slip speed */
    int sweeps;                    /* PGS sweeps used */
    /* appended: compliance (docs/compliance.md) */
    double Omega_m[2];             /* motor speeds, referred to the wheel (= Omega if rigid) */
    double twist[2];               /* drive-train twist motor - wheel, at the wheel */
    double T_drive[2];             /* torque the drive train passes to the wheel */
    double a_G[2];                 /* CoG acceleration of the last step, body frame */
} PlantState;

/* Command modes of plant_step. */
#define PLANT_VELOCITY 0  /* a, b = v_cmd, w_cmd through the PI engine driver */
#define PLANT_TORQUE 1    /* a, b = T_L, T_R applied directly (no controller); with
                             compliance = 1 to the motors */

/* What plant_step returns. On an error the state is left as it was. */
#define PLANT_OK 0
#define PLANT_BAD_COMMAND 1  /* a or b is NaN or infinite */
#define PLANT_NO_SUPPORT 2   /* the normal forces have no solution: the CoG (x_G, y_G)
                                is outside the polygon of the supports */
#define PLANT_TIPS 3         /* load_transfer: the last step's acceleration moves the
                                effective CoG outside the supports (the vehicle tips) */

int plant_step(const PlantParams *p, PlantState *s, int command_mode, double a, double b);

/* Normal forces (L, R, LF, RF, LB, RB) for caster angles phi; returns the
   number of supports carrying load, or 0 when there is no solution with
   every force >= 0 (F_N is then all NaN: no number that looks valid). */
int plant_normal_forces(const PlantParams *p, const double phi[N_CASTERS],
                        double F_N[N_SUPPORTS]);

/* The same under the body acceleration (a_x, a_y) (body frame, at the CoG):
   the inertial force -m a at the CoG height z_G moves the effective CoG by
   -a z_G / g0 (docs/compliance.md §3); the sum stays m g0. */
int plant_normal_forces_accelerated(const PlantParams *p, const double phi[N_CASTERS],
                                    double a_x, double a_y, double F_N[N_SUPPORTS]);

#endif
