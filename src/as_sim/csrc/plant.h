/*
 * plant.h: one time step of the ActiveShuttle DevKit model (design note §3-4).
 *
 * Velocity-level implicit time stepping (Moreau-Jean) with projected
 * Gauss-Seidel over eight contact rows: four casters with bore friction and
 * a true stuck state, and the longitudinal and lateral rows of the two
 * driven wheels. PI engine driver with clamping anti-windup, torque limit at
 * the wheel, static normal forces of a plate on six springs.
 *
 * Called from Python (as_sim.plant) through ctypes: the structs below are
 * mirrored there field by field, in this order. Plain C99, no global state.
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
} PlantState;

/* Command modes of plant_step. */
#define PLANT_VELOCITY 0  /* a, b = v_cmd, w_cmd through the PI engine driver */
#define PLANT_TORQUE 1    /* a, b = T_L, T_R applied directly (no controller) */

/* What plant_step returns. On an error the state is left as it was. */
#define PLANT_OK 0
#define PLANT_BAD_COMMAND 1  /* a or b is NaN or infinite */
#define PLANT_NO_SUPPORT 2   /* the normal forces have no solution: the CoG (x_G, y_G)
                                is outside the polygon of the supports */

int plant_step(const PlantParams *p, PlantState *s, int command_mode, double a, double b);

/* Normal forces (L, R, LF, RF, LB, RB) for caster angles phi; returns the
   number of supports carrying load, or 0 when there is no solution with
   every force >= 0 (F_N is then all NaN: no number that looks valid). */
int plant_normal_forces(const PlantParams *p, const double phi[N_CASTERS],
                        double F_N[N_SUPPORTS]);

#endif
